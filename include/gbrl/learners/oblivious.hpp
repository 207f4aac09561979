#pragma once
// Oblivious (symmetric) tree growth: one condition per level.

#include "gbrl/learners/detail/node_partition.hpp"
#include "gbrl/learners/tree_learner.hpp"
#include "gbrl/split/histogram_pool.hpp"
#include "gbrl/tree/oblivious_forest.hpp"

#include <string_view>
#include <utility>
#include <vector>

namespace gbrl {

/// Models tree_learner. Every level takes the one (feature, threshold) that maximises the sum over
/// the level's non-empty nodes of w_f * score (GBRL's oblivious trees, as in CatBoost). A candidate
/// is invalid when a side of a non-empty node has fewer than min_data_in_leaf samples, and is
/// skipped when it separates no node's samples (a condition already on the path is such a
/// candidate). Growth stops at max_depth or when no candidate is left, so a tree may have fewer
/// levels. Leaf k is the node whose decisions, root first, spell k in binary.
/// \tparam Criterion models split_criterion.
template <split_criterion Criterion> struct oblivious {
    using criterion = Criterion;
    using tree_type = oblivious_tree;
    using forest_type = oblivious_forest;
    static constexpr std::string_view name = "oblivious";

    template <backend Backend, leaf_rule Leaf> static oblivious_tree grow(const growth_input& input) {
        const binned_matrix& binned = input.binned;
        const index_t n_outputs = input.raw_gradients.cols();
        const auto total_bins = static_cast<std::size_t>(binned.total_bins());
        detail::node_partition partition(binned.rows);

        struct level_node {
            detail::sample_range range;
            pooled_histogram hist; // none for nodes without samples
        };
        std::vector<level_node> level(1);
        level[0].range = {0, binned.rows};
        level[0].hist = pooled_histogram(binned.total_bins(), n_outputs);
        Backend::build_histogram(binned, input.split_gradients, partition.samples(level[0].range), *level[0].hist,
                                 input.n_threads);

        oblivious_tree tree;
        std::vector<double> level_score(total_bins);
        std::vector<unsigned char> invalid(total_bins);
        std::vector<unsigned char> useful(total_bins);
        for (int depth = 0; depth < input.max_depth; ++depth) {
            std::fill(level_score.begin(), level_score.end(), 0.0);
            std::fill(invalid.begin(), invalid.end(), 0);
            std::fill(useful.begin(), useful.end(), 0);
            for (const level_node& node : level)
                if (node.range.size() > 0)
                    add_node_to_level<Criterion>(*node.hist, binned, input.constraints, level_score, invalid, useful,
                                                 input.n_threads);
            const split_choice choice = best_level_split(binned, level_score, invalid, useful);
            if (!choice.found()) break;
            tree.levels.push_back(condition_of(choice, binned));
            tree.level_gains.push_back(recorded_gain(choice.gain));

            const bool last_level = depth + 1 == input.max_depth;
            std::vector<level_node> next(level.size() * 2);
            for (std::size_t k = 0; k < level.size(); ++k) {
                level_node& node = level[k];
                const index_t middle = partition.split(node.range, choice, binned);
                level_node& left = next[2 * k];
                level_node& right = next[2 * k + 1];
                left.range = {node.range.begin, middle};
                right.range = {middle, node.range.end};
                if (last_level || node.range.size() == 0) continue; // no split follows: no histograms
                level_node& smaller = left.range.size() <= right.range.size() ? left : right;
                level_node& larger = &smaller == &left ? right : left;
                if (smaller.range.size() > 0) {
                    smaller.hist = pooled_histogram(binned.total_bins(), n_outputs);
                    Backend::build_histogram(binned, input.split_gradients, partition.samples(smaller.range),
                                             *smaller.hist, input.n_threads);
                    larger.hist = std::move(node.hist);
                    larger.hist->assign_difference(*larger.hist, *smaller.hist);
                } else {
                    larger.hist = std::move(node.hist);
                }
            }
            level = std::move(next);
        }

        tree.leaf_values.resize(level.size() * static_cast<std::size_t>(n_outputs));
        for (const level_node& leaf : level) tree.leaf_covers.push_back(static_cast<float>(leaf.range.size()));
        for (std::size_t k = 0; k < level.size(); ++k)
            Leaf::leaf_values(input.raw_gradients, partition.samples(level[k].range),
                              tree.leaf_values.data() + k * static_cast<std::size_t>(n_outputs));
        return tree;
    }
};

} // namespace gbrl
