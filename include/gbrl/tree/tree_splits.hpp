#pragma once
// The splits of one tree with their recorded gains, the same way for both kinds of forest, for code
// that looks at what a tree tests rather than at how it routes samples (importances, drawings).

#include "gbrl/tree/greedy_forest.hpp"
#include "gbrl/tree/oblivious_forest.hpp"

namespace gbrl {

/// Calls visit(condition, gain) for each inner node of greedy tree t, in node order.
template <class Visit> void for_each_split(const greedy_forest& forest, index_t tree, Visit&& visit) {
    const auto t = static_cast<std::size_t>(tree);
    for (index_t k = forest.node_begin()[t]; k < forest.node_begin()[t + 1]; ++k) {
        const greedy_node& node = forest.nodes()[static_cast<std::size_t>(k)];
        if (!node.is_leaf()) visit(node.condition, forest.gains()[static_cast<std::size_t>(k)]);
    }
}

/// Calls visit(condition, gain) for each level of oblivious tree t, root first: a level is one split
/// (one condition, one gain summed over the level's nodes), however many nodes it divides.
template <class Visit> void for_each_split(const oblivious_forest& forest, index_t tree, Visit&& visit) {
    const auto t = static_cast<std::size_t>(tree);
    for (index_t l = forest.level_begin()[t]; l < forest.level_begin()[t + 1]; ++l)
        visit(forest.conditions()[static_cast<std::size_t>(l)], forest.level_gains()[static_cast<std::size_t>(l)]);
}

} // namespace gbrl
