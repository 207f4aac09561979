#pragma once
// Path-dependent TreeSHAP: exact Shapley values of the game v(S) = E[f(x) | x_S], where the
// expectation is the tree's own: a split on a feature in S follows the sample, any other split
// averages its children weighted by the training rows (covers) that reached them when the tree was
// grown. Lundberg, Erion and Lee 2018, "Consistent individualized feature attribution for tree
// ensembles", Algorithm 2: one walk of each tree per sample, O(leaves x depth^2), carrying the
// unique path of detail/shap_path.hpp; every output is computed in the same walk, since the path's
// weights do not depend on the output.
//
// Covers of zero. A node whose children both have cover 0 (an oblivious tree's node that no training
// row reached) weighs each child 1/2, so v(S) stays an average of leaf values. A branch that the walk
// would enter with zero fraction 0 and one fraction 0 (a cold child of cover 0) contributes exactly 0
// to every feature and is skipped, which is also what keeps UNWIND's divisions away from zero. The
// expected value uses the same fractions, so local accuracy holds in every case.

#include "gbrl/boosting/ensemble.hpp"
#include "gbrl/core/error.hpp"
#include "gbrl/data/feature_view.hpp"
#include "gbrl/data/string_matrix.hpp"
#include "gbrl/explain/detail/shap_batch.hpp"
#include "gbrl/explain/detail/shap_path.hpp"
#include "gbrl/explain/detail/shap_trees.hpp"
#include "gbrl/explain/shap_values.hpp"

#include <cstdint>
#include <utility>
#include <vector>

namespace gbrl {

/// Path-dependent SHAP was asked of a tree grown (or loaded) without covers.
class missing_covers_error : public value_error {
  public:
    using value_error::value_error;
};

namespace detail {

/// The fractions of a node's training rows that went left and right; 1/2 each where none reached it.
template <class Tree> std::pair<double, double> child_fractions(const Tree& tree, typename Tree::node_id node) {
    const double left = tree.cover(tree.child(node, false));
    const double right = tree.cover(tree.child(node, true));
    const double total = left + right;
    if (!(total > 0)) return {0.5, 0.5};
    return {left / total, right / total};
}

/// Adds weight x each leaf's values x the product of the fractions on its path into sums
/// (n_outputs doubles): the tree's expected value where no feature is known.
template <class Tree>
void add_tree_expectation(const Tree& tree, typename Tree::node_id node, double weight, index_t n_outputs,
                          double* sums) {
    if (tree.is_leaf(node)) {
        const float* values = tree.values(node);
        for (index_t d = 0; d < n_outputs; ++d) sums[d] += weight * values[d];
        return;
    }
    const auto [left, right] = child_fractions(tree, node);
    if (left > 0) add_tree_expectation(tree, tree.child(node, false), weight * left, n_outputs, sums);
    if (right > 0) add_tree_expectation(tree, tree.child(node, true), weight * right, n_outputs, sums);
}

/// Algorithm 2's RECURSE for one sample and one tree, adding into phi (n_features x n_outputs).
template <class Tree> class path_dependent_walk {
  public:
    using node_id = typename Tree::node_id;

    /// paths holds (max_depth + 2)^2 elements: each level of the recursion its own copy of the path.
    path_dependent_walk(const Tree& tree, const float* numeric_row, const std::int32_t* code_row,
                        std::int32_t n_numeric, index_t n_outputs, int max_depth, path_element* paths, double* phi)
        : tree_(tree), numeric_row_(numeric_row), code_row_(code_row), n_numeric_(n_numeric), n_outputs_(n_outputs),
          stride_(max_depth + 2), paths_(paths), phi_(phi) {}

    void run() { recurse(tree_.root(), paths_, 0, 1.0, 1.0, -1); }

  private:
    /// Enters node with the path of its parent (parent_length elements at parent), extended here by
    /// the feature of the parent's split with the fractions given.
    void recurse(node_id node, path_element* parent, int parent_length, double zero, double one, std::int32_t feature) {
        path_element* path = parent + stride_;
        for (int k = 0; k < parent_length; ++k) path[k] = parent[k];
        extend_path(path, parent_length, zero, one, feature);
        int length = parent_length + 1;

        if (tree_.is_leaf(node)) {
            const float* values = tree_.values(node);
            for (int i = 1; i < length; ++i) {
                const double scale = unwound_sum(path, length, i) * (path[i].one - path[i].zero);
                double* out = phi_ + static_cast<index_t>(path[i].feature) * n_outputs_;
                for (index_t d = 0; d < n_outputs_; ++d) out[d] += scale * values[d];
            }
            return;
        }

        const split_condition& condition = tree_.condition(node);
        const bool right = condition.goes_right(numeric_row_, code_row_, n_numeric_);
        // A feature split on again above: its earlier splits' fractions carry into this one's, and
        // it leaves the path so that it appears once (the paper's FINDFIRST and UNWIND).
        double incoming_zero = 1;
        double incoming_one = 1;
        for (int k = 1; k < length; ++k)
            if (path[k].feature == condition.feature) {
                incoming_zero = path[k].zero;
                incoming_one = path[k].one;
                unwind_path(path, length, k);
                --length;
                break;
            }
        const auto [left_fraction, right_fraction] = child_fractions(tree_, node);
        const double hot_zero = incoming_zero * (right ? right_fraction : left_fraction);
        const double cold_zero = incoming_zero * (right ? left_fraction : right_fraction);
        if (hot_zero != 0 || incoming_one != 0)
            recurse(tree_.child(node, right), path, length, hot_zero, incoming_one, condition.feature);
        if (cold_zero != 0) recurse(tree_.child(node, !right), path, length, cold_zero, 0.0, condition.feature);
    }

    const Tree& tree_;
    const float* numeric_row_;
    const std::int32_t* code_row_;
    std::int32_t n_numeric_;
    index_t n_outputs_;
    int stride_;
    path_element* paths_;
    double* phi_;
};

} // namespace detail

/// Path-dependent TreeSHAP of trees [range.first, range.last) of a forest, with bias added to the
/// expected value. Throws missing_covers_error naming the first tree of the range without covers.
/// The rows of features are not checked here (the model overloads below do).
/// \tparam Forest greedy_forest or oblivious_forest.
template <class Forest>
shap_values path_dependent_shap(const Forest& forest, const output_vector& bias, const feature_view& features,
                                tree_range range, int n_threads) {
    detail::check_tree_range(range, forest.n_trees(), "path_dependent_shap");
    detail::require<shape_error>(bias.size() == forest.n_outputs(), "path_dependent_shap: bias has ", bias.size(),
                                 " values, the forest has ", forest.n_outputs(), " outputs");
    for (index_t t = range.first; t < range.last; ++t)
        detail::require<missing_covers_error>(forest.has_statistics(t),
                                              "path-dependent SHAP needs a model saved with covers; tree ", t,
                                              " has none; use interventional SHAP with a background set");
    using tree_type = detail::shap_tree_t<Forest>;
    const index_t n_outputs = forest.n_outputs();
    shap_values out(features.rows(), features.n_features(), n_outputs);

    std::vector<double> expected(static_cast<std::size_t>(n_outputs), 0.0);
    std::vector<double> scratch;
    for (index_t t = range.first; t < range.last; ++t) {
        const tree_type tree(forest, t, scratch);
        detail::add_tree_expectation(tree, tree.root(), 1.0, n_outputs, expected.data());
    }
    for (index_t d = 0; d < n_outputs; ++d)
        out.expected_value()[d] = static_cast<float>(bias[d] + expected[static_cast<std::size_t>(d)]);

    const int max_depth = detail::max_depth(forest, range.first, range.last);
    const index_t per_row = features.n_features() * n_outputs;
    const index_t leaves = index_t{1} << max_depth;
    const auto n_numeric = static_cast<std::int32_t>(features.n_numeric());
    detail::shap_in_blocks(
        out, n_threads, (range.last - range.first) * leaves * (max_depth + 1) * (max_depth + 1),
        [&](index_t first, index_t last, double* sums) {
            std::vector<detail::path_element> paths(static_cast<std::size_t>((max_depth + 2) * (max_depth + 3)));
            std::vector<double> covers;
            for (index_t t = range.first; t < range.last; ++t) {
                const tree_type tree(forest, t, covers);
                for (index_t i = first; i < last; ++i)
                    detail::path_dependent_walk<tree_type>(tree, features.numeric_row(i), features.code_row(i),
                                                           n_numeric, n_outputs, max_depth, paths.data(),
                                                           sums + (i - first) * per_row)
                        .run();
            }
        });
    return out;
}

/// Path-dependent TreeSHAP of the model's trees in range, for rows given as a view whose storage the
/// caller keeps alive. Unseen categories take the "not equal" branch, as in predict.
/// \tparam Model an ensemble (any learner, generator, leaf rule, backend).
template <class Model>
shap_values path_dependent_shap(const Model& model, const feature_view& features, tree_range range) {
    detail::check_model_input(model, features, "path_dependent_shap");
    return path_dependent_shap(model.forest(), model.bias(), features, range, model.settings().n_threads);
}
/// Over every tree, numeric features only.
template <class Model> shap_values path_dependent_shap(const Model& model, const matrix_cref& numeric) {
    return path_dependent_shap(model, feature_view::of(numeric), tree_range{0, model.n_trees()});
}
template <class Model>
shap_values path_dependent_shap(const Model& model, const matrix_cref& numeric, tree_range range) {
    return path_dependent_shap(model, feature_view::of(numeric), range);
}
/// Numeric features and categorical codes from model.categories().
template <class Model>
shap_values path_dependent_shap(const Model& model, const matrix_cref& numeric, const code_cref& codes) {
    return path_dependent_shap(model, feature_view::of(numeric, codes), tree_range{0, model.n_trees()});
}
template <class Model>
shap_values path_dependent_shap(const Model& model, const matrix_cref& numeric, const code_cref& codes,
                                tree_range range) {
    return path_dependent_shap(model, feature_view::of(numeric, codes), range);
}
/// Numeric features and categorical strings.
template <class Model>
shap_values path_dependent_shap(const Model& model, const matrix_cref& numeric, const string_matrix& strings) {
    return path_dependent_shap(model, numeric, strings, tree_range{0, model.n_trees()});
}
template <class Model>
shap_values path_dependent_shap(const Model& model, const matrix_cref& numeric, const string_matrix& strings,
                                tree_range range) {
    const code_matrix codes = model.categories().lookup(strings);
    return path_dependent_shap(model, feature_view::of(numeric, codes), range);
}

} // namespace gbrl
