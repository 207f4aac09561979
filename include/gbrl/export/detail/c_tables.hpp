#pragma once
// A forest flattened into the arrays the exported C walks: one condition slot per oblivious level or
// greedy node, leaf rows in tree order, and what each kind of tree needs to find its slots.

#include "gbrl/core/error.hpp"
#include "gbrl/tree/greedy_forest.hpp"
#include "gbrl/tree/oblivious_forest.hpp"

#include <cstdint>
#include <limits>
#include <type_traits>
#include <vector>

namespace gbrl::detail {

struct c_tables {
    bool greedy = false;
    index_t n_trees = 0;
    index_t n_outputs = 0;
    /// Per condition slot: the feature in the model's unified index (numeric first), the threshold of a
    /// numeric split and the category of a categorical one. Greedy leaves have slots too (feature 0),
    /// so that a node's index is its slot's.
    std::vector<std::uint32_t> feature;
    std::vector<float> threshold;
    std::vector<std::int32_t> category;
    /// Oblivious: levels of each tree, and the one depth they all share (-1 where they differ).
    std::vector<std::uint32_t> depth;
    int uniform_depth = -1;
    /// Greedy: each tree's root slot; per slot, the left child's slot (> 0; the right child follows it)
    /// or, for a leaf, -(its leaf row + 1).
    std::vector<std::int32_t> root;
    std::vector<std::int32_t> next;
    /// Leaf rows of n_outputs values, row-major, tree after tree.
    std::vector<float> leaf_values;
    int max_depth = 0;

    [[nodiscard]] std::int64_t n_leaf_rows() const {
        return static_cast<std::int64_t>(leaf_values.size()) / std::max<index_t>(n_outputs, 1);
    }
};

/// Throws shape_error where the export's 32-bit indices cannot address the model.
inline void require_32_bit_indices(std::size_t count, const char* what) {
    require<shape_error>(count < static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()),
                         "C export: the model has ", count, " ", what,
                         "; the exported C addresses at most 2^31 - 1 of them");
}

inline void append_condition(c_tables& tables, const split_condition& condition) {
    tables.feature.push_back(static_cast<std::uint32_t>(condition.feature));
    tables.threshold.push_back(condition.threshold);
    tables.category.push_back(condition.category);
}

inline c_tables tables_of(const oblivious_forest& forest) {
    c_tables tables;
    tables.n_trees = forest.n_trees();
    tables.n_outputs = forest.n_outputs();
    for (const split_condition& condition : forest.conditions()) append_condition(tables, condition);
    for (index_t t = 0; t < forest.n_trees(); ++t) {
        const auto depth = static_cast<int>(forest.depth(t));
        tables.depth.push_back(static_cast<std::uint32_t>(depth));
        tables.max_depth = std::max(tables.max_depth, depth);
        tables.uniform_depth = t == 0 ? depth : (tables.uniform_depth == depth ? depth : -1);
    }
    if (forest.n_trees() == 0) tables.uniform_depth = 0;
    tables.leaf_values = forest.leaf_values();
    require_32_bit_indices(tables.feature.size(), "split conditions");
    require_32_bit_indices(tables.leaf_values.size(), "leaf values");
    return tables;
}

inline c_tables tables_of(const greedy_forest& forest) {
    c_tables tables;
    tables.greedy = true;
    tables.n_trees = forest.n_trees();
    tables.n_outputs = forest.n_outputs();
    require_32_bit_indices(forest.nodes().size(), "nodes");
    require_32_bit_indices(forest.leaf_values().size(), "leaf values");
    const std::vector<greedy_node>& nodes = forest.nodes();
    std::vector<int> depth_of(nodes.size(), 0);
    for (index_t t = 0; t < forest.n_trees(); ++t) {
        const auto root = static_cast<std::size_t>(forest.node_begin()[static_cast<std::size_t>(t)]);
        const auto end = static_cast<std::size_t>(forest.node_begin()[static_cast<std::size_t>(t + 1)]);
        const index_t first_row = forest.leaf_begin()[static_cast<std::size_t>(t)] / forest.n_outputs();
        tables.root.push_back(static_cast<std::int32_t>(root));
        for (std::size_t k = root; k < end; ++k) {
            const greedy_node& node = nodes[k];
            if (node.is_leaf()) {
                split_condition none;
                none.feature = 0;
                append_condition(tables, none);
                tables.next.push_back(static_cast<std::int32_t>(-(first_row + node.leaf) - 1));
                continue;
            }
            append_condition(tables, node.condition);
            const std::size_t left = root + static_cast<std::size_t>(node.left);
            tables.next.push_back(static_cast<std::int32_t>(left));
            // Breadth-first storage: a child always follows its parent, so its depth is known here.
            depth_of[left] = depth_of[left + 1] = depth_of[k] + 1;
            tables.max_depth = std::max(tables.max_depth, depth_of[k] + 1);
        }
    }
    tables.leaf_values = forest.leaf_values();
    return tables;
}

} // namespace gbrl::detail
