#pragma once
// Brute-force SHAP values for the explain tests: the value of every feature subset, then the
// Shapley formula over all of them. Slow (2^M subsets per sample) and written from the definitions
// alone, to check the polynomial-time algorithms against.

#include <gbrl/boosting/ensemble.hpp>
#include <gbrl/core/rng.hpp>
#include <gbrl/data/feature_view.hpp>
#include <gbrl/tree/greedy_forest.hpp>
#include <gbrl/tree/oblivious_forest.hpp>

#include <cstdint>
#include <vector>

namespace shap_reference {

using gbrl::index_t;

/// One sample's numeric values and codes, to build hybrid points from.
struct point {
    std::vector<float> numeric;
    std::vector<std::int32_t> codes;
};

inline point point_of(const gbrl::feature_view& view, index_t row) {
    point p;
    for (index_t f = 0; f < view.n_numeric(); ++f) p.numeric.push_back(view.numeric(row, f));
    for (index_t c = 0; c < view.n_categorical(); ++c) p.codes.push_back(view.code(row, c));
    return p;
}

inline bool in_subset(std::uint32_t subset, std::int32_t feature) { return ((subset >> feature) & 1u) != 0; }

/// The share of a node's training rows that went to one child; 1/2 each where none reached the node.
inline double fraction(double child, double other) { return child + other > 0 ? child / (child + other) : 0.5; }

/// E[f_t(x) | x_S] of a greedy tree by the tree's own covers (the paper's Algorithm 1), added with
/// weight into out.
inline void add_conditional(const gbrl::greedy_forest& forest, index_t tree, std::size_t node, const point& x,
                            std::uint32_t subset, double weight, std::vector<double>& out) {
    const std::size_t root = static_cast<std::size_t>(forest.node_begin()[static_cast<std::size_t>(tree)]);
    const gbrl::greedy_node& n = forest.nodes()[root + node];
    if (n.is_leaf()) {
        const index_t d_count = forest.n_outputs();
        const float* values =
            forest.leaf_values().data() + forest.leaf_begin()[static_cast<std::size_t>(tree)] + n.leaf * d_count;
        for (index_t d = 0; d < d_count; ++d) out[static_cast<std::size_t>(d)] += weight * values[d];
        return;
    }
    const auto left = static_cast<std::size_t>(n.left);
    if (in_subset(subset, n.condition.feature)) {
        const bool right =
            n.condition.goes_right(x.numeric.data(), x.codes.data(), static_cast<std::int32_t>(forest.n_numeric()));
        add_conditional(forest, tree, left + (right ? 1 : 0), x, subset, weight, out);
        return;
    }
    const double cl = forest.covers()[root + left];
    const double cr = forest.covers()[root + left + 1];
    add_conditional(forest, tree, left, x, subset, weight * fraction(cl, cr), out);
    add_conditional(forest, tree, left + 1, x, subset, weight * fraction(cr, cl), out);
}

/// The same for an oblivious tree: the node at `level` whose leaves are [first, first + 2^(depth-level)).
inline double leaf_cover_sum(const gbrl::oblivious_forest& forest, index_t tree, index_t first, index_t count) {
    const index_t base = forest.leaf_begin()[static_cast<std::size_t>(tree)] / forest.n_outputs();
    double sum = 0;
    for (index_t k = 0; k < count; ++k) sum += forest.leaf_covers()[static_cast<std::size_t>(base + first + k)];
    return sum;
}
inline void add_conditional(const gbrl::oblivious_forest& forest, index_t tree, index_t level, index_t first,
                            const point& x, std::uint32_t subset, double weight, std::vector<double>& out) {
    const index_t depth = forest.depth(tree);
    if (level == depth) {
        const index_t d_count = forest.n_outputs();
        const float* values =
            forest.leaf_values().data() + forest.leaf_begin()[static_cast<std::size_t>(tree)] + first * d_count;
        for (index_t d = 0; d < d_count; ++d) out[static_cast<std::size_t>(d)] += weight * values[d];
        return;
    }
    const gbrl::split_condition& c =
        forest.conditions()[static_cast<std::size_t>(forest.level_begin()[static_cast<std::size_t>(tree)] + level)];
    const index_t half = index_t{1} << (depth - level - 1);
    if (in_subset(subset, c.feature)) {
        const bool right =
            c.goes_right(x.numeric.data(), x.codes.data(), static_cast<std::int32_t>(forest.n_numeric()));
        add_conditional(forest, tree, level + 1, first + (right ? half : 0), x, subset, weight, out);
        return;
    }
    const double cl = leaf_cover_sum(forest, tree, first, half);
    const double cr = leaf_cover_sum(forest, tree, first + half, half);
    add_conditional(forest, tree, level + 1, first, x, subset, weight * fraction(cl, cr), out);
    add_conditional(forest, tree, level + 1, first + half, x, subset, weight * fraction(cr, cl), out);
}

inline void add_conditional(const gbrl::greedy_forest& forest, index_t tree, const point& x, std::uint32_t subset,
                            std::vector<double>& out) {
    add_conditional(forest, tree, 0, x, subset, 1.0, out);
}
inline void add_conditional(const gbrl::oblivious_forest& forest, index_t tree, const point& x, std::uint32_t subset,
                            std::vector<double>& out) {
    add_conditional(forest, tree, 0, 0, x, subset, 1.0, out);
}

/// Shapley values from the game's value of every subset: values[S * n_outputs + d]; result
/// [f * n_outputs + d].
inline std::vector<double> shapley(const std::vector<double>& values, int n_features, index_t n_outputs) {
    std::vector<double> factorial(static_cast<std::size_t>(n_features) + 1, 1.0);
    for (std::size_t n = 1; n < factorial.size(); ++n) factorial[n] = factorial[n - 1] * static_cast<double>(n);
    std::vector<double> phi(static_cast<std::size_t>(n_features * n_outputs), 0.0);
    for (int f = 0; f < n_features; ++f)
        for (std::uint32_t s = 0; s < (1u << n_features); ++s) {
            if (in_subset(s, f)) continue;
            const int size = __builtin_popcount(s);
            const double w = factorial[static_cast<std::size_t>(size)] *
                             factorial[static_cast<std::size_t>(n_features - size - 1)] /
                             factorial[static_cast<std::size_t>(n_features)];
            const std::uint32_t with = s | (1u << f);
            for (index_t d = 0; d < n_outputs; ++d)
                phi[static_cast<std::size_t>(f * n_outputs + d)] +=
                    w * (values[static_cast<std::size_t>(with * n_outputs + d)] -
                         values[static_cast<std::size_t>(s * n_outputs + d)]);
        }
    return phi;
}

/// Path-dependent SHAP of one sample over trees [first, last), and v(empty set) (no bias).
template <class Forest>
std::vector<double> path_dependent(const Forest& forest, index_t first, index_t last, const point& x, int n_features,
                                   std::vector<double>* expected = nullptr) {
    const index_t n_outputs = forest.n_outputs();
    std::vector<double> values((std::size_t{1} << n_features) * static_cast<std::size_t>(n_outputs), 0.0);
    for (std::uint32_t s = 0; s < (1u << n_features); ++s) {
        std::vector<double> v(static_cast<std::size_t>(n_outputs), 0.0);
        for (index_t t = first; t < last; ++t) add_conditional(forest, t, x, s, v);
        for (index_t d = 0; d < n_outputs; ++d)
            values[s * static_cast<std::size_t>(n_outputs) + static_cast<std::size_t>(d)] =
                v[static_cast<std::size_t>(d)];
    }
    if (expected != nullptr) expected->assign(values.begin(), values.begin() + n_outputs);
    return shapley(values, n_features, n_outputs);
}

/// Interventional SHAP of one sample over trees [first, last) against background rows: v(S) is the
/// mean over them of the trees' sum at the point with x's values on S and the row's elsewhere.
template <class Forest>
std::vector<double> interventional(const Forest& forest, index_t first, index_t last, const point& x,
                                   const std::vector<point>& background, int n_features) {
    const index_t n_outputs = forest.n_outputs();
    const auto n_numeric = static_cast<int>(forest.n_numeric());
    std::vector<double> values((std::size_t{1} << n_features) * static_cast<std::size_t>(n_outputs), 0.0);
    for (std::uint32_t s = 0; s < (1u << n_features); ++s)
        for (const point& b : background) {
            point hybrid = b;
            for (int f = 0; f < n_features; ++f) {
                if (!in_subset(s, f)) continue;
                if (f < n_numeric)
                    hybrid.numeric[static_cast<std::size_t>(f)] = x.numeric[static_cast<std::size_t>(f)];
                else
                    hybrid.codes[static_cast<std::size_t>(f - n_numeric)] =
                        x.codes[static_cast<std::size_t>(f - n_numeric)];
            }
            for (index_t t = first; t < last; ++t) {
                const float* leaf = forest.leaf(t, hybrid.numeric.data(), hybrid.codes.data());
                for (index_t d = 0; d < n_outputs; ++d)
                    values[s * static_cast<std::size_t>(n_outputs) + static_cast<std::size_t>(d)] +=
                        leaf[d] / static_cast<double>(background.size());
            }
        }
    return shapley(values, n_features, n_outputs);
}

} // namespace shap_reference
