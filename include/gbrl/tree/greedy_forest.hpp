#pragma once
// Storage of greedy (depth-wise) trees: every tree's nodes in one flat array, in breadth-first order,
// so children always follow their parent and prediction walks at most depth nodes.

#include "gbrl/core/error.hpp"
#include "gbrl/tree/detail/forest_checks.hpp"
#include "gbrl/tree/growth_statistics.hpp"
#include "gbrl/tree/packed_trees.hpp"
#include "gbrl/tree/split_condition.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace gbrl {

/// A node: an inner node routes to children left and left + 1; a leaf (leaf >= 0) holds a leaf index.
struct greedy_node {
    split_condition condition;
    std::int32_t left = -1; ///< index of the left child within the tree; the right child is left + 1
    std::int32_t leaf = -1; ///< leaf index within the tree, or -1 for an inner node

    [[nodiscard]] bool is_leaf() const { return leaf >= 0; }
    friend bool operator==(const greedy_node&, const greedy_node&) = default;
};

/// One greedy tree as a learner returns it: nodes, n_leaves x n_outputs leaf values (row-major), and
/// per node its cover and split gain (growth_statistics.hpp; empty when not recorded).
struct greedy_tree {
    std::vector<greedy_node> nodes;
    std::vector<float> leaf_values;
    std::vector<float> covers; ///< training rows that reached each node
    std::vector<float> gains;  ///< each inner node's split gain; 0 for leaves
};

/// All trees of a greedy ensemble.
class greedy_forest {
  public:
    greedy_forest() = default;
    greedy_forest(index_t n_outputs, index_t n_numeric) : n_outputs_(n_outputs), n_numeric_(n_numeric) {}

    [[nodiscard]] index_t n_trees() const { return static_cast<index_t>(node_begin_.size()) - 1; }
    [[nodiscard]] index_t n_outputs() const { return n_outputs_; }
    [[nodiscard]] index_t n_numeric() const { return n_numeric_; }
    [[nodiscard]] const std::vector<greedy_node>& nodes() const { return nodes_; }
    [[nodiscard]] const std::vector<float>& leaf_values() const { return leaf_values_; }
    [[nodiscard]] const std::vector<index_t>& node_begin() const { return node_begin_; }
    [[nodiscard]] const std::vector<index_t>& leaf_begin() const { return leaf_begin_; }
    /// Per node, aligned with nodes(): the training rows that reached it when its tree was grown
    /// (k_unrecorded_cover for every node of a tree without statistics).
    [[nodiscard]] const std::vector<float>& covers() const { return covers_; }
    /// Per node, aligned with nodes(): the split's gain (0 for leaves and for unrecorded trees).
    [[nodiscard]] const std::vector<float>& gains() const { return gains_; }
    /// Whether the tree's covers and gains were recorded when it was grown.
    [[nodiscard]] bool has_statistics(index_t tree) const {
        return covers_[static_cast<std::size_t>(node_begin_[static_cast<std::size_t>(tree)])] != k_unrecorded_cover;
    }
    /// The same trees in the vectorised predictor's layout.
    [[nodiscard]] const packed_trees& packed() const { return packed_; }

    /// Appends a tree whose leaf values are already the final contributions; all or nothing if an
    /// allocation throws.
    void append(const greedy_tree& tree) {
        const std::size_t trees = node_begin_.size();
        const std::size_t nodes = nodes_.size();
        const std::size_t values = leaf_values_.size();
        try {
            detail::append_statistics(covers_, tree.covers, tree.nodes.size(), k_unrecorded_cover, "covers");
            detail::append_statistics(gains_, tree.gains, tree.nodes.size(), 0.0f, "gains");
            nodes_.insert(nodes_.end(), tree.nodes.begin(), tree.nodes.end());
            leaf_values_.insert(leaf_values_.end(), tree.leaf_values.begin(), tree.leaf_values.end());
            node_begin_.push_back(static_cast<index_t>(nodes_.size()));
            leaf_begin_.push_back(static_cast<index_t>(leaf_values_.size()));
            packed_.append_greedy(std::span(tree.nodes), std::span(tree.leaf_values), n_outputs_);
        } catch (...) {
            detail::shrink_to(nodes_, nodes);
            detail::shrink_to(covers_, nodes);
            detail::shrink_to(gains_, nodes);
            detail::shrink_to(leaf_values_, values);
            detail::shrink_to(node_begin_, trees);
            detail::shrink_to(leaf_begin_, trees);
            throw;
        }
    }

    /// The tree's leaf values (n_outputs floats) for one sample.
    [[nodiscard]] const float* leaf(index_t tree, const float* numeric_row, const std::int32_t* code_row) const {
        const greedy_node* root = nodes_.data() + node_begin_[static_cast<std::size_t>(tree)];
        const auto n_numeric = static_cast<std::int32_t>(n_numeric_);
        const greedy_node* node = root;
        while (node->leaf < 0)
            node = root + node->left + (node->condition.goes_right(numeric_row, code_row, n_numeric) ? 1 : 0);
        return leaf_values_.data() + leaf_begin_[static_cast<std::size_t>(tree)] + node->leaf * n_outputs_;
    }

    /// Rebuilds a forest from saved arrays, checking that every tree is well formed: children after
    /// their parent and inside the tree, leaf indices dense, features inside the model, categories
    /// known, thresholds and leaf values finite, no path deeper than k_max_tree_depth, and covers and
    /// gains (empty: not recorded, as in files of version 1) well formed, an inner node's cover the sum
    /// of its children's.
    static greedy_forest from_arrays(index_t n_outputs, index_t n_numeric,
                                     const std::vector<std::int32_t>& category_counts, std::vector<greedy_node> nodes,
                                     std::vector<float> leaf_values, std::vector<index_t> node_begin,
                                     std::vector<index_t> leaf_begin, std::vector<float> covers = {},
                                     std::vector<float> gains = {});

  private:
    index_t n_outputs_ = 0;
    index_t n_numeric_ = 0;
    std::vector<greedy_node> nodes_;
    std::vector<float> leaf_values_;
    std::vector<float> covers_;
    std::vector<float> gains_;
    std::vector<index_t> node_begin_{0};
    std::vector<index_t> leaf_begin_{0};
    packed_trees packed_;
};

inline greedy_forest greedy_forest::from_arrays(index_t n_outputs, index_t n_numeric,
                                                const std::vector<std::int32_t>& category_counts,
                                                std::vector<greedy_node> nodes, std::vector<float> leaf_values,
                                                std::vector<index_t> node_begin, std::vector<index_t> leaf_begin,
                                                std::vector<float> covers, std::vector<float> gains) {
    detail::require<model_file_error>(node_begin.size() == leaf_begin.size(), "the forest has ", node_begin.size(),
                                      " node offsets but ", leaf_begin.size(), " leaf offsets");
    detail::check_offsets(node_begin, nodes.size(), "node");
    detail::check_offsets(leaf_begin, leaf_values.size(), "leaf");
    detail::check_leaf_values(leaf_values);
    detail::require<model_file_error>(covers.size() == gains.size(), "the forest has ", covers.size(), " covers but ",
                                      gains.size(), " gains");
    if (covers.empty()) {
        covers.assign(nodes.size(), k_unrecorded_cover);
        gains.assign(nodes.size(), 0.0f);
    }
    detail::require<model_file_error>(covers.size() == nodes.size(), "the forest has ", covers.size(), " covers for ",
                                      nodes.size(), " nodes");
    for (std::size_t t = 0; t + 1 < node_begin.size(); ++t) {
        const auto tree = static_cast<index_t>(t);
        const index_t n_nodes = node_begin[t + 1] - node_begin[t];
        detail::require<model_file_error>(n_nodes > 0, "tree ", tree, " has no nodes");
        // A tree no deeper than k_max_tree_depth has fewer than 2^(depth + 1) nodes; checked before the
        // per-tree tables below are allocated for it.
        detail::require<model_file_error>(n_nodes < (index_t{2} << k_max_tree_depth), "tree ", tree, " has ", n_nodes,
                                          " nodes, more than a tree of depth ", k_max_tree_depth, " can have");
        std::vector<int> depth(static_cast<std::size_t>(n_nodes), 0);
        std::vector<bool> reached(static_cast<std::size_t>(n_nodes), false);
        reached[0] = true;
        std::int32_t n_leaves = 0;
        for (index_t k = 0; k < n_nodes; ++k) {
            const greedy_node& node = nodes[static_cast<std::size_t>(node_begin[t] + k)];
            detail::require<model_file_error>(reached[static_cast<std::size_t>(k)], "tree ", tree, " node ", k,
                                              " is not reached from the root");
            if (node.is_leaf()) {
                detail::require<model_file_error>(node.leaf == n_leaves, "tree ", tree, " node ", k, " has leaf index ",
                                                  node.leaf, ", expected ", n_leaves);
                ++n_leaves;
                continue;
            }
            detail::require<model_file_error>(node.leaf == -1, "tree ", tree, " node ", k, " has leaf index ",
                                              node.leaf);
            detail::check_condition(node.condition, n_numeric, category_counts, tree);
            detail::require<model_file_error>(node.left > k && index_t{node.left} + 1 < n_nodes, "tree ", tree,
                                              " node ", k, " has children ", node.left, " and ", index_t{node.left} + 1,
                                              " outside (", k, ", ", n_nodes, ")");
            for (const std::int32_t child : {node.left, node.left + 1}) {
                detail::require<model_file_error>(!reached[static_cast<std::size_t>(child)], "tree ", tree, " node ",
                                                  child, " has two parents");
                reached[static_cast<std::size_t>(child)] = true;
                depth[static_cast<std::size_t>(child)] = depth[static_cast<std::size_t>(k)] + 1;
                detail::require<model_file_error>(depth[static_cast<std::size_t>(child)] <= k_max_tree_depth, "tree ",
                                                  tree, " is deeper than ", k_max_tree_depth);
            }
        }
        detail::require<model_file_error>(leaf_begin[t + 1] - leaf_begin[t] == n_leaves * n_outputs, "tree ", tree,
                                          " has ", n_leaves, " leaves but ", leaf_begin[t + 1] - leaf_begin[t],
                                          " leaf values for ", n_outputs, " outputs");
        const auto first = static_cast<std::size_t>(node_begin[t]);
        const std::span<const float> tree_covers(covers.data() + first, static_cast<std::size_t>(n_nodes));
        detail::check_tree_statistics(tree_covers, {gains.data() + first, static_cast<std::size_t>(n_nodes)}, tree);
        for (index_t k = 0; k < n_nodes && tree_covers[0] != k_unrecorded_cover; ++k) {
            const greedy_node& node = nodes[first + static_cast<std::size_t>(k)];
            if (node.is_leaf()) continue;
            const double children = double{tree_covers[static_cast<std::size_t>(node.left)]} +
                                    tree_covers[static_cast<std::size_t>(node.left) + 1];
            const double parent = tree_covers[static_cast<std::size_t>(k)];
            detail::require<model_file_error>(std::abs(children - parent) <= 1e-5 * std::max(1.0, parent), "tree ",
                                              tree, " node ", k, " has cover ", parent, " but its children ", children);
        }
    }
    greedy_forest forest(n_outputs, n_numeric);
    forest.nodes_ = std::move(nodes);
    forest.leaf_values_ = std::move(leaf_values);
    forest.node_begin_ = std::move(node_begin);
    forest.leaf_begin_ = std::move(leaf_begin);
    forest.covers_ = std::move(covers);
    forest.gains_ = std::move(gains);
    for (std::size_t t = 0; t + 1 < forest.node_begin_.size(); ++t) {
        const auto nodes_of = [](const auto& all, const std::vector<index_t>& begin, std::size_t tree) {
            return std::span(all).subspan(static_cast<std::size_t>(begin[tree]),
                                          static_cast<std::size_t>(begin[tree + 1] - begin[tree]));
        };
        forest.packed_.append_greedy(nodes_of(forest.nodes_, forest.node_begin_, t),
                                     nodes_of(forest.leaf_values_, forest.leaf_begin_, t), n_outputs);
    }
    return forest;
}

} // namespace gbrl
