#pragma once
// Greedy depth-wise tree growth.

#include "gbrl/learners/detail/node_partition.hpp"
#include "gbrl/learners/tree_learner.hpp"
#include "gbrl/split/histogram_pool.hpp"
#include "gbrl/tree/greedy_forest.hpp"

#include <string_view>
#include <utility>
#include <vector>

namespace gbrl {

/// Models tree_learner. Each node takes its own best split (GBRL's depth-wise trees, after the
/// classic CART growth): the gain of a candidate is w_f * score - parent_term (0 at the root), and a
/// node becomes a leaf when no candidate has gain >= 0, when no candidate leaves both sides non-empty
/// (and at least min_data_in_leaf), or at max_depth. The smaller child's histogram is built from its
/// samples, the larger one's by subtraction from the parent.
/// \tparam Criterion models split_criterion.
template <split_criterion Criterion> struct greedy {
    using criterion = Criterion;
    using tree_type = greedy_tree;
    using forest_type = greedy_forest;
    static constexpr std::string_view name = "greedy";

    template <backend Backend, leaf_rule Leaf> static greedy_tree grow(const growth_input& input) {
        const binned_matrix& binned = input.binned;
        const index_t n_outputs = input.raw_gradients.cols();
        detail::node_partition partition(binned.rows);

        struct open_node {
            std::int32_t id;
            detail::sample_range range;
            pooled_histogram hist;
        };
        greedy_tree tree;
        tree.nodes.emplace_back();
        tree.covers.push_back(static_cast<float>(binned.rows));
        tree.gains.push_back(0.0f);
        std::vector<open_node> level;
        level.push_back({0, {0, binned.rows}, pooled_histogram(binned.total_bins(), n_outputs)});
        Backend::build_histogram(binned, input.split_gradients, partition.samples(level[0].range), *level[0].hist,
                                 input.n_threads);

        auto close_as_leaf = [&](const open_node& node) {
            greedy_node& leaf = tree.nodes[static_cast<std::size_t>(node.id)];
            leaf.leaf = static_cast<std::int32_t>(tree.leaf_values.size() / static_cast<std::size_t>(n_outputs));
            tree.leaf_values.resize(tree.leaf_values.size() + static_cast<std::size_t>(n_outputs));
            Leaf::leaf_values(input.raw_gradients, partition.samples(node.range),
                              tree.leaf_values.data() + tree.leaf_values.size() - n_outputs);
        };

        for (int depth = 0; !level.empty(); ++depth) {
            std::vector<open_node> next;
            for (open_node& node : level) {
                if (depth == input.max_depth) {
                    close_as_leaf(node);
                    continue;
                }
                const std::vector<double> total = node_total(*node.hist, binned);
                const double parent_term = depth == 0 ? 0.0 : Criterion::parent_term(total.data(), n_outputs);
                const split_choice choice = best_node_split<Criterion>(*node.hist, binned, total, parent_term,
                                                                       input.constraints, input.n_threads);
                if (!choice.found() || choice.gain < 0) {
                    close_as_leaf(node);
                    continue;
                }
                const index_t middle = partition.split(node.range, choice, binned);
                const auto left_id = static_cast<std::int32_t>(tree.nodes.size());
                greedy_node& inner = tree.nodes[static_cast<std::size_t>(node.id)];
                inner.condition = condition_of(choice, binned);
                inner.left = left_id;
                tree.nodes.resize(tree.nodes.size() + 2);
                tree.gains[static_cast<std::size_t>(node.id)] = recorded_gain(choice.gain);

                open_node left{left_id, {node.range.begin, middle}, {}};
                open_node right{left_id + 1, {middle, node.range.end}, {}};
                tree.covers.push_back(static_cast<float>(left.range.size()));
                tree.covers.push_back(static_cast<float>(right.range.size()));
                tree.gains.resize(tree.gains.size() + 2, 0.0f);
                if (depth + 1 == input.max_depth) { // the children will be leaves: no histograms
                    next.push_back(std::move(left));
                    next.push_back(std::move(right));
                    continue;
                }
                open_node& smaller = left.range.size() <= right.range.size() ? left : right;
                open_node& larger = &smaller == &left ? right : left;
                smaller.hist = pooled_histogram(binned.total_bins(), n_outputs);
                Backend::build_histogram(binned, input.split_gradients, partition.samples(smaller.range), *smaller.hist,
                                         input.n_threads);
                larger.hist = std::move(node.hist);
                larger.hist->assign_difference(*larger.hist, *smaller.hist);
                next.push_back(std::move(left));
                next.push_back(std::move(right));
            }
            level = std::move(next);
        }
        return tree;
    }
};

} // namespace gbrl
