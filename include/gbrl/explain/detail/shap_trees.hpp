#pragma once
// One tree of either forest kind seen as a binary tree of nodes with covers, so that each SHAP
// algorithm is written once. A greedy tree is its node array; an oblivious tree is walked as the
// complete binary tree it is, with heap numbering (root 1, children 2k and 2k + 1) and each node's
// cover the sum of the leaf covers below it, so no node array is ever built for it.

#include "gbrl/tree/greedy_forest.hpp"
#include "gbrl/tree/oblivious_forest.hpp"
#include "gbrl/tree/split_condition.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <vector>

namespace gbrl::detail {

/// Tree t of a greedy forest. Node ids are indices into the tree's node array.
class greedy_shap_tree {
  public:
    using node_id = std::int32_t;

    /// scratch is unused: a greedy tree stores its covers per node already.
    greedy_shap_tree(const greedy_forest& forest, index_t tree, std::vector<double>& /*scratch*/)
        : nodes_(forest.nodes().data() + forest.node_begin()[static_cast<std::size_t>(tree)]),
          covers_(forest.covers().data() + forest.node_begin()[static_cast<std::size_t>(tree)]),
          leaf_values_(forest.leaf_values().data() + forest.leaf_begin()[static_cast<std::size_t>(tree)]),
          n_outputs_(forest.n_outputs()),
          n_nodes_(static_cast<int>(forest.node_begin()[static_cast<std::size_t>(tree) + 1] -
                                    forest.node_begin()[static_cast<std::size_t>(tree)])) {}

    [[nodiscard]] static node_id root() { return 0; }
    [[nodiscard]] bool is_leaf(node_id node) const { return nodes_[node].leaf >= 0; }
    [[nodiscard]] const split_condition& condition(node_id node) const { return nodes_[node].condition; }
    [[nodiscard]] node_id child(node_id node, bool right) const { return nodes_[node].left + (right ? 1 : 0); }
    [[nodiscard]] double cover(node_id node) const { return covers_[node]; }
    /// The leaf's n_outputs values.
    [[nodiscard]] const float* values(node_id leaf) const { return leaf_values_ + nodes_[leaf].leaf * n_outputs_; }

    /// Every split's decision for one row as a bit word (bit k: node k goes right), where the tree
    /// has at most 64 nodes (fits_decisions), so that a walk that meets a row many times tests each
    /// split once.
    [[nodiscard]] bool fits_decisions() const { return n_nodes_ <= 64; }
    [[nodiscard]] std::uint64_t decisions(const float* numeric_row, const std::int32_t* code_row,
                                          std::int32_t n_numeric) const {
        std::uint64_t bits = 0;
        for (int k = 0; k < n_nodes_; ++k)
            if (nodes_[k].leaf < 0 && nodes_[k].condition.goes_right(numeric_row, code_row, n_numeric))
                bits |= std::uint64_t{1} << k;
        return bits;
    }
    [[nodiscard]] static bool decided_right(std::uint64_t bits, node_id node) { return ((bits >> node) & 1u) != 0; }

  private:
    const greedy_node* nodes_;
    const float* covers_;
    const float* leaf_values_;
    index_t n_outputs_;
    int n_nodes_;
};

/// Tree t of an oblivious forest. Node k (heap numbering) is at level bit_width(k) - 1; the leaves
/// are k = 2^depth + leaf index, since the bits after k's leading one are the decisions root first.
class oblivious_shap_tree {
  public:
    using node_id = std::uint32_t;

    /// scratch receives the prefix sums of the leaf covers (2^depth + 1 values), which give any
    /// node's cover as one difference; only the path-dependent algorithm asks for covers.
    oblivious_shap_tree(const oblivious_forest& forest, index_t tree, std::vector<double>& scratch)
        : levels_(forest.conditions().data() + forest.level_begin()[static_cast<std::size_t>(tree)]),
          leaf_values_(forest.leaf_values().data() + forest.leaf_begin()[static_cast<std::size_t>(tree)]),
          n_outputs_(forest.n_outputs()), depth_(static_cast<int>(forest.depth(tree))) {
        const std::size_t n_leaves = std::size_t{1} << depth_;
        const float* covers =
            forest.leaf_covers().data() + forest.leaf_begin()[static_cast<std::size_t>(tree)] / forest.n_outputs();
        scratch.resize(n_leaves + 1);
        scratch[0] = 0;
        for (std::size_t leaf = 0; leaf < n_leaves; ++leaf) scratch[leaf + 1] = scratch[leaf] + covers[leaf];
        prefix_ = scratch.data();
    }

    [[nodiscard]] static node_id root() { return 1; }
    [[nodiscard]] bool is_leaf(node_id node) const { return node >> depth_ != 0; }
    [[nodiscard]] const split_condition& condition(node_id node) const { return levels_[level(node)]; }
    [[nodiscard]] static node_id child(node_id node, bool right) { return 2 * node + (right ? 1 : 0); }
    [[nodiscard]] double cover(node_id node) const {
        const int below = depth_ - level(node); // levels between the node and its leaves
        const node_id first = (node - (node_id{1} << level(node))) << below;
        return prefix_[first + (node_id{1} << below)] - prefix_[first];
    }
    [[nodiscard]] const float* values(node_id leaf) const {
        return leaf_values_ + static_cast<index_t>(leaf - (node_id{1} << depth_)) * n_outputs_;
    }

    /// Every level's decision for one row as a bit word (bit l: level l goes right).
    [[nodiscard]] static bool fits_decisions() { return true; }
    [[nodiscard]] std::uint64_t decisions(const float* numeric_row, const std::int32_t* code_row,
                                          std::int32_t n_numeric) const {
        std::uint64_t bits = 0;
        for (int l = 0; l < depth_; ++l)
            if (levels_[l].goes_right(numeric_row, code_row, n_numeric)) bits |= std::uint64_t{1} << l;
        return bits;
    }
    [[nodiscard]] static bool decided_right(std::uint64_t bits, node_id node) {
        return ((bits >> level(node)) & 1u) != 0;
    }

  private:
    [[nodiscard]] static int level(node_id node) { return std::bit_width(node) - 1; }

    const split_condition* levels_;
    const float* leaf_values_;
    index_t n_outputs_;
    int depth_;
    const double* prefix_ = nullptr;
};

/// The view type of a forest's trees.
template <class Forest> struct shap_tree_of;
template <> struct shap_tree_of<greedy_forest> { using type = greedy_shap_tree; };
template <> struct shap_tree_of<oblivious_forest> { using type = oblivious_shap_tree; };
template <class Forest> using shap_tree_t = typename shap_tree_of<Forest>::type;

/// Deepest path of the forest's trees [first, last), which sizes the algorithms' path buffers.
inline int max_depth(const greedy_forest& forest, index_t first, index_t last) {
    int deepest = 0;
    std::vector<int> depth;
    for (index_t t = first; t < last; ++t) {
        const auto begin = static_cast<std::size_t>(forest.node_begin()[static_cast<std::size_t>(t)]);
        const auto end = static_cast<std::size_t>(forest.node_begin()[static_cast<std::size_t>(t) + 1]);
        depth.assign(end - begin, 0);
        for (std::size_t k = 0; k < end - begin; ++k) {
            const greedy_node& node = forest.nodes()[begin + k];
            if (node.is_leaf()) {
                deepest = std::max(deepest, depth[k]);
                continue;
            }
            depth[static_cast<std::size_t>(node.left)] = depth[k] + 1;
            depth[static_cast<std::size_t>(node.left) + 1] = depth[k] + 1;
        }
    }
    return deepest;
}
inline int max_depth(const oblivious_forest& forest, index_t first, index_t last) {
    index_t deepest = 0;
    for (index_t t = first; t < last; ++t) deepest = std::max(deepest, forest.depth(t));
    return static_cast<int>(deepest);
}

} // namespace gbrl::detail
