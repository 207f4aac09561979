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

/// The two candidate bins of a categorical feature that split a node the same way (lower, upper),
/// or (-1, -1): where its bin 0 (the categories that are not candidates) is empty and exactly two
/// candidate bins hold samples.
struct mirrored_pair {
    index_t lower = -1;
    index_t upper = -1;
};
inline mirrored_pair mirrored_candidates(const histogram& hist, index_t first, index_t n_bins) {
    if (n_bins < 3 || hist.row(first)[0] != 0) return {};
    mirrored_pair held;
    for (index_t b = 1; b < n_bins; ++b) {
        if (hist.row(first + b)[0] == 0) continue;
        if (held.upper >= 0) return {}; // a third
        (held.lower < 0 ? held.lower : held.upper) = b;
    }
    return held.upper >= 0 ? held : mirrored_pair{};
}

/// Calls visit(candidate, left, right) for every candidate of one feature, with left and right the
/// [count, sums...] statistics of the two sides, except that a numeric candidate after an empty bin
/// has the sides of the candidate before it, and gets repeat(candidate) instead: with many bins and
/// few samples in a node most bins are empty, and scoring them again is most of the scan. An empty
/// bin adds nothing to the prefix sums, not even the rounding residue a histogram made by
/// subtraction can leave in it. A categorical candidate that splits the node as a lower one does
/// (mirrored_candidates) has that one's sides. total is the node's [count, sums...] (node_total);
/// scratch must hold 2 (D + 1) doubles.
template <class Visit, class Repeat>
void scan_feature(const histogram& hist, const binned_matrix& binned, index_t feature, const double* total,
                  double* scratch, Visit&& visit, Repeat&& repeat) {
    const index_t stride = hist.stride();
    double* left = scratch;
    double* right = scratch + stride;
    const index_t first = binned.bin_offset[feature];
    const index_t n_bins = binned.n_bins(feature);
    if (!binned.is_categorical(feature)) {
        std::fill(left, left + stride, 0.0);
        for (index_t j = 0; j + 1 < n_bins; ++j) {
            const double* row = hist.row(first + j);
            if (row[0] == 0 && j > 0) {
                repeat(j);
                continue;
            }
            for (index_t k = 0; k < stride; ++k) {
                left[k] += row[k];
                right[k] = total[k] - left[k];
            }
            visit(j, static_cast<const double*>(left), static_cast<const double*>(right));
        }
    } else {
        // Where bin 0 is empty and exactly two candidate bins hold the node's samples, the two
        // candidates are one split with its sides swapped: the upper one takes the lower one's
        // sides, so the two tie exactly (not up to the subtraction's rounding) and the lower one
        // wins wherever ties are broken, on every backend.
        const mirrored_pair mirror = mirrored_candidates(hist, first, n_bins);
        for (index_t b = 1; b < n_bins; ++b) {
            const double* row = hist.row(first + (b == mirror.upper ? mirror.lower : b));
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

/// A node's [count, sums...]: the sum of its histogram's rows of feature 0 (every feature's rows sum
/// to the node's statistics, up to rounding).
inline std::vector<double> node_total(const histogram& hist, const binned_matrix& binned) {
    std::vector<double> total(static_cast<std::size_t>(hist.stride()));
    feature_total(hist, binned, 0, total.data());
    return total;
}

/// The best split of one node for a greedy learner: maximises w_f * score - parent_term, ties to the
/// lower feature and then the lower candidate. total is node_total(hist, binned).
template <split_criterion Criterion>
split_choice best_node_split(const histogram& hist, const binned_matrix& binned, std::span<const double> total,
                             double parent_term, const split_constraints& constraints, int n_threads) {
    const index_t n_features = binned.n_features();
    const index_t n_outputs = hist.n_outputs();
    const double min_side = static_cast<double>(std::max<index_t>(1, constraints.min_data_in_leaf));
    std::vector<split_choice> per_feature(static_cast<std::size_t>(n_features));
    std::vector<double> scratch_of_features(static_cast<std::size_t>(2 * hist.stride() * n_features));
    parallel_for(0, n_features, n_threads, binned.total_bins() * hist.stride(), [&](index_t f) {
        double* scratch = scratch_of_features.data() + 2 * hist.stride() * f;
        const double weight = constraints.feature_weights[static_cast<std::size_t>(f)];
        split_choice& best = per_feature[static_cast<std::size_t>(f)];
        // A repeated candidate ties with the one before it, and ties go to the lower candidate.
        scan_feature(
            hist, binned, f, total.data(), scratch,
            [&](index_t candidate, const double* left, const double* right) {
                if (left[0] < min_side || right[0] < min_side) return;
                const double gain = weight * Criterion::score(left, right, n_outputs) - parent_term;
                if (gain > best.gain) best = {f, candidate, gain};
            },
            [](index_t) {});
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
    const std::vector<double> total = node_total(hist, binned);
    std::vector<double> scratch_of_features(static_cast<std::size_t>(2 * hist.stride() * binned.n_features()));
    parallel_for(0, binned.n_features(), n_threads, binned.total_bins() * hist.stride(), [&](index_t f) {
        double* scratch = scratch_of_features.data() + 2 * hist.stride() * f;
        const double weight = constraints.feature_weights[static_cast<std::size_t>(f)];
        const index_t first = binned.bin_offset[f];
        // What the last scored candidate added, for the candidates that repeat it.
        double score = 0;
        bool breaks_min = false;
        bool separates = false;
        const auto add = [&](std::size_t c) {
            level_score[c] += score;
            if (breaks_min) invalid[c] = 1;
            if (separates) useful[c] = 1;
        };
        scan_feature(
            hist, binned, f, total.data(), scratch,
            [&](index_t candidate, const double* left, const double* right) {
                score = weight * Criterion::score(left, right, n_outputs);
                breaks_min = left[0] < min_side || right[0] < min_side;
                separates = left[0] > 0 && right[0] > 0;
                add(static_cast<std::size_t>(first + candidate));
            },
            [&](index_t candidate) { add(static_cast<std::size_t>(first + candidate)); });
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
