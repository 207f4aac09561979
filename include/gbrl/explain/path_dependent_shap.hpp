#pragma once
// Path-dependent TreeSHAP: exact Shapley values of the game v(S) = E[f(x) | x_S], where the
// expectation is the tree's own: a split on a feature in S follows the sample, any other split
// averages its children weighted by the training rows (covers) that reached them when the tree was
// grown. Lundberg, Erion and Lee 2018, "Consistent individualized feature attribution for tree
// ensembles", Algorithm 2: one walk of each tree per sample, O(leaves x depth^2), carrying the
// unique path of detail/shap_path.hpp; every output is computed in the same walk, since the path's
// weights do not depend on the output. Eight samples walk a tree together (the walk's shape does
// not depend on the sample; see shap_path.hpp), in AVX-512 registers where the processor has them.
//
// Covers of zero. A node whose children both have cover 0 (an oblivious tree's node that no training
// row reached) weighs each child 1/2, so v(S) stays an average of leaf values. A child entered with
// zero fraction 0 by a sample whose one fraction is 0 (a cold child of cover 0) contributes exactly
// 0 to every feature of that sample: the walk leaves it out where that holds for all the samples
// walking together, and otherwise carries zero weights for those samples, which UNWIND keeps at 0
// instead of dividing by the zero fraction. No NaN arises. The expected value uses the same
// fractions, so local accuracy holds in every case.

#include "gbrl/boosting/ensemble.hpp"
#include "gbrl/core/error.hpp"
#include "gbrl/data/feature_view.hpp"
#include "gbrl/data/string_matrix.hpp"
#include "gbrl/explain/detail/shap_batch.hpp"
#include "gbrl/explain/detail/shap_isa.hpp"
#include "gbrl/explain/detail/shap_path.hpp"
#include "gbrl/explain/detail/shap_trees.hpp"
#include "gbrl/explain/shap_values.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory> // for std::align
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
template <class Tree>
GBRL_SHAP_INLINE std::pair<double, double> child_fractions(const Tree& tree, typename Tree::node_id node) {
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

/// A child of a node waiting to be entered: the node, where its path lies (length positions, its
/// parent's), and the fractions that extend the path by the parent's split feature.
template <class NodeId, class Lanes> struct pending_child {
    NodeId node;
    path_position<Lanes>* path;
    int length;
    std::int32_t feature;
    double zero;
    Lanes one;
};

/// Algorithm 2's RECURSE for up to k_shap_lanes samples and one tree, adding into phi, lane-major:
/// (feature * n_outputs + output) * k_shap_lanes + lane, so that adding a leaf's value to every lane
/// is one vector operation. Lanes past the batch repeat its last sample and are discarded later.
/// The recursion is a loop over a stack of pending children, so that the whole walk inlines into the
/// instruction-set variants of walk_block below.
/// \tparam Lanes a lane_doubles.
template <class Tree, class Lanes> class path_dependent_walk {
  public:
    using node_id = typename Tree::node_id;
    using position = path_position<Lanes>;
    using pending = pending_child<node_id, Lanes>;

    /// paths holds (max_depth + 2)^2 positions: a copy of the path for each level that needs one;
    /// pending holds max_depth + 2 entries.
    GBRL_SHAP_INLINE path_dependent_walk(const Tree& tree, const float* const* numeric_rows,
                                         const std::int32_t* const* code_rows, std::int32_t n_numeric,
                                         index_t n_outputs, int max_depth, position* paths, pending* pending_children,
                                         double* phi)
        : tree_(tree), numeric_rows_(numeric_rows), code_rows_(code_rows), n_numeric_(n_numeric), n_outputs_(n_outputs),
          stride_(max_depth + 2), paths_(paths), pending_(pending_children), phi_(phi) {}

    GBRL_SHAP_INLINE void run() {
        int n_pending = 1;
        pending& root = pending_[0];
        root.node = tree_.root();
        root.path = paths_;
        root.length = 0;
        root.feature = -1;
        root.zero = 1;
        root.one.fill(1.0);
        while (n_pending > 0) {
            const pending& child = pending_[--n_pending];
            position* path = child.path;
            extend_path(path, child.length, child.zero, child.one, child.feature);
            const int length = child.length + 1;
            if (tree_.is_leaf(child.node))
                add_leaf(tree_.values(child.node), path, length);
            else
                n_pending = split(child.node, path, length, n_pending);
        }
    }

  private:
    /// At an inner node whose path is extended: pushes the children to enter (none of whom adds
    /// anything is left out) and returns the new stack size.
    GBRL_SHAP_INLINE int split(node_id node, position* path, int length, int n_pending) {
        const split_condition& condition = tree_.condition(node);
        // A feature split on again above: its earlier splits' fractions carry into this one's, and
        // it leaves the path so that it appears once (the paper's FINDFIRST and UNWIND).
        double incoming_zero = 1;
        Lanes incoming_one;
        incoming_one.fill(1.0);
        for (int k = 1; k < length; ++k)
            if (path[k].feature == condition.feature) {
                incoming_zero = path[k].zero;
                incoming_one = path[k].one;
                unwind_path(path, length, k);
                --length;
                break;
            }
        const auto [left_fraction, right_fraction] = child_fractions(tree_, node);
        pending& right = pending_[n_pending];
        pending& left = pending_[n_pending + 1];
        bool any_left = false;
        bool any_right = false;
        double lanes[k_shap_lanes];
        for (int s = 0; s < k_shap_lanes; ++s)
            lanes[s] = condition.goes_right(numeric_rows_[s], code_rows_[s], n_numeric_) ? 1.0 : 0.0;
        Lanes goes_right;
        goes_right.load(lanes);
        const Lanes none{};
        left.one.select_nonzero(goes_right, none, incoming_one);
        right.one.select_nonzero(goes_right, incoming_one, none);
        left.one.store(lanes);
        for (const double one : lanes) any_left = any_left || one != 0;
        right.one.store(lanes);
        for (const double one : lanes) any_right = any_right || one != 0;
        left.zero = incoming_zero * left_fraction;
        right.zero = incoming_zero * right_fraction;
        // A child entered with zero fraction 0 by a lane whose one fraction is 0 adds nothing to that
        // lane; where that holds for every lane the child is left out.
        const bool enter_left = left.zero != 0 || any_left;
        const bool enter_right = right.zero != 0 || any_right;
        left.node = tree_.child(node, false);
        right.node = tree_.child(node, true);
        left.feature = right.feature = condition.feature;
        left.length = right.length = length;
        // The right child, entered last, takes this node's path; the left one (its whole subtree is
        // walked first) works on a copy one level up.
        right.path = path;
        if (!enter_right) {
            if (!enter_left) return n_pending;
            left.path = path;
            pending_[n_pending] = left;
            return n_pending + 1;
        }
        if (!enter_left) return n_pending + 1;
        left.path = path + stride_;
        for (int k = 0; k < length; ++k) left.path[k] = path[k];
        return n_pending + 2;
    }

    /// The leaf's value times each path feature's weight, into the lanes' phi.
    GBRL_SHAP_INLINE void add_leaf(const float* values, const position* path, int length) {
        Lanes not_followed;
        Lanes followed;
        Lanes scale;
        unwound_weight_not_followed(path, length, not_followed);
        for (int i = 1; i < length; ++i) {
            unwound_weight_followed(path, length, i, followed);
            scale.select_nonzero(path[i].one, followed, not_followed);
            auto* out = reinterpret_cast<Lanes*>(phi_) + static_cast<index_t>(path[i].feature) * n_outputs_;
            for (index_t d = 0; d < n_outputs_; ++d) out[d] += scale * static_cast<double>(values[d]);
        }
    }

    const Tree& tree_;
    const float* const* numeric_rows_;
    const std::int32_t* const* code_rows_;
    std::int32_t n_numeric_;
    index_t n_outputs_;
    int stride_;
    position* paths_;
    pending* pending_;
    double* phi_;
};

/// Rows [first, last) of features through trees [first_tree, last_tree), into sums in shap_values'
/// layout (rows x n_features x n_outputs), lanes of k_shap_lanes rows at a time.
/// \tparam Width the lane_doubles width of the instruction set the block is compiled for.
template <int Width, class Forest>
GBRL_SHAP_INLINE void path_dependent_block(const Forest& forest, const feature_view& features, index_t first_tree,
                                           index_t last_tree, int max_depth, index_t first, index_t last,
                                           double* sums) {
    using tree_type = shap_tree_t<Forest>;
    using node_id = typename tree_type::node_id;
    const index_t n_outputs = forest.n_outputs();
    const index_t per_row = features.n_features() * n_outputs;
    const index_t groups = (last - first + k_shap_lanes - 1) / k_shap_lanes;
    using lanes_type = lane_doubles<Width>;
    std::vector<path_position<lanes_type>> paths(static_cast<std::size_t>((max_depth + 2) * (max_depth + 2)));
    std::vector<pending_child<node_id, lanes_type>> pending(static_cast<std::size_t>(max_depth + 2));
    // The walks use these doubles as lanes_type, aligned to alignof(lanes_type) (64 bytes for
    // AVX-512); a vector of doubles is aligned to 16 only (UBSan: misaligned lane access).
    const auto n_lane_values = static_cast<std::size_t>(groups * per_row * k_shap_lanes);
    std::vector<double> lane_storage(n_lane_values + alignof(lanes_type) / sizeof(double), 0.0);
    void* lane_start = lane_storage.data();
    std::size_t lane_space = lane_storage.size() * sizeof(double);
    double* const lanes =
        static_cast<double*>(std::align(alignof(lanes_type), n_lane_values * sizeof(double), lane_start, lane_space));
    std::vector<const float*> numeric_rows(static_cast<std::size_t>(groups * k_shap_lanes));
    std::vector<const std::int32_t*> code_rows(numeric_rows.size());
    for (index_t k = 0; k < groups * k_shap_lanes; ++k) {
        const index_t row = std::min(first + k, last - 1);
        numeric_rows[static_cast<std::size_t>(k)] = features.numeric_row(row);
        code_rows[static_cast<std::size_t>(k)] = features.code_row(row);
    }
    std::vector<double> covers;
    const auto n_numeric = static_cast<std::int32_t>(features.n_numeric());
    for (index_t t = first_tree; t < last_tree; ++t) {
        const tree_type tree(forest, t, covers);
        for (index_t g = 0; g < groups; ++g)
            path_dependent_walk<tree_type, lanes_type>(
                tree, numeric_rows.data() + g * k_shap_lanes, code_rows.data() + g * k_shap_lanes, n_numeric, n_outputs,
                max_depth, paths.data(), pending.data(), lanes + g * per_row * k_shap_lanes)
                .run();
    }
    for (index_t i = first; i < last; ++i) {
        const index_t g = (i - first) / k_shap_lanes;
        const index_t lane = (i - first) % k_shap_lanes;
        for (index_t k = 0; k < per_row; ++k)
            sums[(i - first) * per_row + k] = lanes[(g * per_row + k) * k_shap_lanes + lane];
    }
}

/// path_dependent_block compiled for AVX2 and AVX-512, where the compiler can target them.
#if GBRL_SHAP_HAS_TARGETS
template <class Forest>
GBRL_SHAP_TARGET_AVX2 void path_dependent_block_avx2(const Forest& forest, const feature_view& features,
                                                     index_t first_tree, index_t last_tree, int max_depth,
                                                     index_t first, index_t last, double* sums) {
    path_dependent_block<k_avx2_lane_width>(forest, features, first_tree, last_tree, max_depth, first, last, sums);
}
template <class Forest>
GBRL_SHAP_TARGET_AVX512 void path_dependent_block_avx512(const Forest& forest, const feature_view& features,
                                                         index_t first_tree, index_t last_tree, int max_depth,
                                                         index_t first, index_t last, double* sums) {
    path_dependent_block<k_avx512_lane_width>(forest, features, first_tree, last_tree, max_depth, first, last, sums);
}
#endif

/// path_dependent_block in the widest variant the processor runs.
template <class Forest>
void path_dependent_block_dispatch(shap_isa isa, const Forest& forest, const feature_view& features, index_t first_tree,
                                   index_t last_tree, int max_depth, index_t first, index_t last, double* sums) {
#if GBRL_SHAP_HAS_TARGETS
    if (isa == shap_isa::avx512)
        return path_dependent_block_avx512(forest, features, first_tree, last_tree, max_depth, first, last, sums);
    if (isa == shap_isa::avx2)
        return path_dependent_block_avx2(forest, features, first_tree, last_tree, max_depth, first, last, sums);
#else
    (void)isa;
#endif
    path_dependent_block<k_baseline_lane_width>(forest, features, first_tree, last_tree, max_depth, first, last, sums);
}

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
    const index_t leaves = index_t{1} << max_depth;
    const detail::shap_isa isa = detail::shap_isa_available();
    detail::shap_in_blocks(out, n_threads, (range.last - range.first) * leaves * (max_depth + 1) * (max_depth + 1),
                           [&](index_t first, index_t last, double* sums) {
                               detail::path_dependent_block_dispatch(isa, forest, features, range.first, range.last,
                                                                     max_depth, first, last, sums);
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

// The helper macros of detail/shap_isa.hpp end here (GBRL_SHAP_HAS_TARGETS, a setting a user may
// define, stays).
#undef GBRL_SHAP_INLINE
#undef GBRL_SHAP_TARGET_AVX2
#undef GBRL_SHAP_TARGET_AVX512
