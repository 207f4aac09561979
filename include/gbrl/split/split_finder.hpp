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
/// scratch must hold 2 (D + 1) doubles. The learners' searches scan categorical features with
/// scan_categorical_node and add_categorical_to_level instead, which skip or reuse the work of empty
/// bins and give exactly what visiting every candidate here would.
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

namespace detail {

/// Whether a histogram row is all zeros (either sign): its bin holds no sample of the node and no
/// rounding residue of a subtraction.
inline bool zero_row(const double* row, index_t stride) {
    for (index_t k = 0; k < stride; ++k)
        if (row[k] != 0) return false;
    return true;
}

} // namespace detail

/// The greedy scan of one categorical feature: scan_feature's categorical branch, with
/// best_node_split's rule (both sides at least min_side >= 1 samples, gain = w_f * score -
/// parent_term, ties to the lower candidate) folded in. It tests the sides' counts before forming the
/// left sums instead of after, and so skips a candidate whose bin holds no sample of the node
/// (right count 0 < min_side) or all of them (left count 0) without scoring it: those were never
/// scored by best_node_split either, so the choice, its gain and its ties are unchanged.
template <split_criterion Criterion>
void scan_categorical_node(const histogram& hist, const binned_matrix& binned, index_t feature, const double* total,
                           double* left, double weight, double parent_term, double min_side, split_choice& best) {
    const index_t stride = hist.stride();
    const index_t n_outputs = hist.n_outputs();
    const index_t first = binned.bin_offset[feature];
    const index_t n_bins = binned.n_bins(feature);
    const mirrored_pair mirror = mirrored_candidates(hist, first, n_bins);
    for (index_t b = 1; b < n_bins; ++b) {
        const double* right = hist.row(first + (b == mirror.upper ? mirror.lower : b));
        // The counts as scan_feature forms them: right[0] and total[0] - right[0].
        if (right[0] < min_side || total[0] - right[0] < min_side) continue;
        for (index_t k = 0; k < stride; ++k) left[k] = total[k] - right[k];
        const double gain = weight * Criterion::score(left, right, n_outputs) - parent_term;
        if (gain > best.gain) best = {feature, b, gain};
    }
}

/// What add_node_to_level adds for a categorical candidate whose bin row is all zeros (detail::
/// zero_row), computed once per node instead of once per such candidate. scan_feature gives that
/// candidate left = total - row and right = row. Subtracting a zero leaves every total[k] as it is,
/// but for the sign of a zero (-0 - -0 = +0), which no score sees: criteria read sums only squared
/// (detail::squared_mean_mass) and right's count 0 makes its term exactly 0. So score(total, zeros)
/// is bit for bit the candidate's score, and the sides' counts are total[0] and 0.
struct empty_bin_term {
    double score = 0;        ///< Criterion::score of the node against an empty side, unweighted
    bool breaks_min = false; ///< total[0] < min_side or 0 < min_side
};
template <split_criterion Criterion>
empty_bin_term empty_bin_term_of(const double* total, index_t stride, double min_side) {
    std::vector<double> left(static_cast<std::size_t>(stride));
    const std::vector<double> zeros(static_cast<std::size_t>(stride), 0.0);
    for (index_t k = 0; k < stride; ++k) left[static_cast<std::size_t>(k)] = total[k] - 0.0;
    empty_bin_term term;
    term.score = Criterion::score(left.data(), zeros.data(), stride - 1);
    term.breaks_min = left[0] < min_side || 0.0 < min_side;
    return term;
}

/// add_node_to_level's work for one categorical feature: scan_feature's categorical branch with its
/// visit inlined, except that a candidate whose (mirror-substituted) row is all zeros adds the node's
/// empty_bin_term instead of scoring the same sides again. Such a candidate separates nothing (its
/// right side is empty), so it never sets useful; it adds w_f * empty.score, the product the full
/// scoring forms, and is invalid exactly when the full scoring would mark it. level_score, invalid
/// and useful come out bit for bit as scan_feature leaves them. A row of count 0 with a residue in
/// its sums is scored in full, as before.
template <split_criterion Criterion>
void add_categorical_to_level(const histogram& hist, const binned_matrix& binned, index_t feature, const double* total,
                              double* left, double weight, double min_side, const empty_bin_term& empty,
                              std::span<double> level_score, std::span<unsigned char> invalid,
                              std::span<unsigned char> useful) {
    const index_t stride = hist.stride();
    const index_t n_outputs = hist.n_outputs();
    const index_t first = binned.bin_offset[feature];
    const index_t n_bins = binned.n_bins(feature);
    const double empty_score = weight * empty.score;
    const mirrored_pair mirror = mirrored_candidates(hist, first, n_bins);
    for (index_t b = 1; b < n_bins; ++b) {
        const auto c = static_cast<std::size_t>(first + b);
        const double* right = hist.row(first + (b == mirror.upper ? mirror.lower : b));
        if (right[0] == 0 && detail::zero_row(right, stride)) {
            level_score[c] += empty_score;
            if (empty.breaks_min) invalid[c] = 1;
            continue;
        }
        for (index_t k = 0; k < stride; ++k) left[k] = total[k] - right[k];
        level_score[c] += weight * Criterion::score(left, right, n_outputs);
        if (left[0] < min_side || right[0] < min_side) invalid[c] = 1;
        if (left[0] > 0 && right[0] > 0) useful[c] = 1;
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
        if (binned.is_categorical(f)) {
            scan_categorical_node<Criterion>(hist, binned, f, total.data(), scratch, weight, parent_term, min_side,
                                             best);
            return;
        }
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
    const empty_bin_term empty = empty_bin_term_of<Criterion>(total.data(), hist.stride(), min_side);
    std::vector<double> scratch_of_features(static_cast<std::size_t>(2 * hist.stride() * binned.n_features()));
    parallel_for(0, binned.n_features(), n_threads, binned.total_bins() * hist.stride(), [&](index_t f) {
        double* scratch = scratch_of_features.data() + 2 * hist.stride() * f;
        const double weight = constraints.feature_weights[static_cast<std::size_t>(f)];
        const index_t first = binned.bin_offset[f];
        if (binned.is_categorical(f)) {
            add_categorical_to_level<Criterion>(hist, binned, f, total.data(), scratch, weight, min_side, empty,
                                                level_score, invalid, useful);
            return;
        }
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
