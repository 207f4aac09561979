#pragma once
// Finding splits from histograms: a prefix-sum scan per numeric feature, one-vs-rest per categorical
// feature, scored by a split_criterion.

#include "gbrl/core/threading.hpp"
#include "gbrl/split/criterion.hpp"
#include "gbrl/split/histogram.hpp"

#include <limits>
#include <span>
#include <vector>

namespace gbrl {

/// A candidate chosen for a node or level: feature index and the candidate's bin (numeric: threshold
/// index j, "bin > j goes right"; categorical: bin b, "bin == b goes right").
struct split_choice {
    index_t feature = -1;
    index_t bin = -1;
    double gain = -std::numeric_limits<double>::infinity();
    [[nodiscard]] bool found() const { return feature >= 0; }
};

/// Calls visit(candidate, left, right) for every candidate of one feature, with left and right the
/// [count, sums...] statistics of the two sides. scratch must hold 3 (D + 1) doubles.
template <class Visit>
void scan_feature(const histogram& hist, const binned_matrix& binned, index_t feature, double* scratch, Visit&& visit) {
    const index_t stride = hist.stride();
    double* total = scratch;
    double* left = scratch + stride;
    double* right = scratch + 2 * stride;
    feature_total(hist, binned, feature, total);
    const index_t first = binned.bin_offset[feature];
    const index_t n_bins = binned.n_bins(feature);
    if (!binned.is_categorical(feature)) {
        std::fill(left, left + stride, 0.0);
        for (index_t j = 0; j + 1 < n_bins; ++j) {
            const double* row = hist.row(first + j);
            for (index_t k = 0; k < stride; ++k) {
                left[k] += row[k];
                right[k] = total[k] - left[k];
            }
            visit(j, static_cast<const double*>(left), static_cast<const double*>(right));
        }
    } else {
        for (index_t b = 1; b < n_bins; ++b) {
            const double* row = hist.row(first + b);
            for (index_t k = 0; k < stride; ++k) left[k] = total[k] - row[k];
            visit(b, static_cast<const double*>(left), row);
        }
    }
}

/// Settings shared by the split searches.
struct split_constraints {
    /// Each side of a split needs at least this many samples; an empty side is never a split.
    index_t min_data_in_leaf = 0;
    /// One weight per feature (numeric then categorical), multiplying its candidates' scores.
    std::span<const double> feature_weights;
};

/// The best split of one node for a greedy learner: maximises w_f * score - parent_term, ties to the
/// lower feature and then the lower candidate.
template <split_criterion Criterion>
split_choice best_node_split(const histogram& hist, const binned_matrix& binned, double parent_term,
                             const split_constraints& constraints, int n_threads) {
    const index_t n_features = binned.n_features();
    const index_t n_outputs = hist.n_outputs();
    const double min_side = static_cast<double>(std::max<index_t>(1, constraints.min_data_in_leaf));
    std::vector<split_choice> per_feature(static_cast<std::size_t>(n_features));
    parallel_for(0, n_features, n_threads, binned.total_bins() * hist.stride(), [&](index_t f) {
        std::vector<double> scratch(static_cast<std::size_t>(3 * hist.stride()));
        const double weight = constraints.feature_weights[static_cast<std::size_t>(f)];
        split_choice& best = per_feature[static_cast<std::size_t>(f)];
        scan_feature(hist, binned, f, scratch.data(), [&](index_t candidate, const double* left, const double* right) {
            if (left[0] < min_side || right[0] < min_side) return;
            const double gain = weight * Criterion::score(left, right, n_outputs) - parent_term;
            if (gain > best.gain) best = {f, candidate, gain};
        });
    });
    split_choice best;
    for (const auto& choice : per_feature)
        if (choice.found() && choice.gain > best.gain) best = choice;
    return best;
}

/// Accumulates one node's contribution to a level's candidate scores for an oblivious learner:
/// level_score[c] += w_f * score, and marks candidates that break min_data_in_leaf in this node
/// (invalid) or that separate this node's samples (useful). Candidates are indexed by histogram row
/// (bin_offset[f] + candidate). Nodes without samples must not be passed.
template <split_criterion Criterion>
void add_node_to_level(const histogram& hist, const binned_matrix& binned, const split_constraints& constraints,
                       std::span<double> level_score, std::span<unsigned char> invalid, std::span<unsigned char> useful,
                       int n_threads) {
    const index_t n_outputs = hist.n_outputs();
    const auto min_side = static_cast<double>(constraints.min_data_in_leaf);
    parallel_for(0, binned.n_features(), n_threads, binned.total_bins() * hist.stride(), [&](index_t f) {
        std::vector<double> scratch(static_cast<std::size_t>(3 * hist.stride()));
        const double weight = constraints.feature_weights[static_cast<std::size_t>(f)];
        const index_t first = binned.bin_offset[f];
        scan_feature(hist, binned, f, scratch.data(), [&](index_t candidate, const double* left, const double* right) {
            const auto c = static_cast<std::size_t>(first + candidate);
            level_score[c] += weight * Criterion::score(left, right, n_outputs);
            if (left[0] < min_side || right[0] < min_side) invalid[c] = 1;
            if (left[0] > 0 && right[0] > 0) useful[c] = 1;
        });
    });
}

/// The best level split from accumulated scores: valid, useful in some node, maximal; ties to the
/// lower feature and candidate.
inline split_choice best_level_split(const binned_matrix& binned, std::span<const double> level_score,
                                     std::span<const unsigned char> invalid, std::span<const unsigned char> useful) {
    split_choice best;
    for (index_t f = 0; f < binned.n_features(); ++f) {
        const index_t first = binned.bin_offset[f];
        for (index_t b = first; b < binned.bin_offset[f + 1]; ++b) {
            const auto c = static_cast<std::size_t>(b);
            if (invalid[c] || !useful[c]) continue;
            if (level_score[c] > best.gain) best = {f, b - first, level_score[c]};
        }
    }
    return best;
}

} // namespace gbrl
