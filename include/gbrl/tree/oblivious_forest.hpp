#pragma once
// Storage of oblivious (symmetric) trees: one condition per level and 2^depth leaves per tree. The
// leaf index is the bit string of the decisions, root as the most significant bit, built without
// branches.

#include "gbrl/core/error.hpp"
#include "gbrl/tree/detail/forest_checks.hpp"
#include "gbrl/tree/growth_statistics.hpp"
#include "gbrl/tree/packed_trees.hpp"
#include "gbrl/tree/split_condition.hpp"
#include "gbrl/tree/tree_lanes.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace gbrl {

/// One oblivious tree as a learner returns it: its level conditions, 2^levels x n_outputs leaf values
/// (row-major), and its growth statistics (growth_statistics.hpp; empty when not recorded). An inner
/// node's cover is the sum of the leaf covers below it.
struct oblivious_tree {
    std::vector<split_condition> levels;
    std::vector<float> leaf_values;
    std::vector<float> leaf_covers; ///< training rows that reached each leaf
    std::vector<float> level_gains; ///< each level's split gain (summed over the level's nodes)
};

/// All trees of an oblivious ensemble.
class oblivious_forest {
  public:
    oblivious_forest() = default;
    oblivious_forest(index_t n_outputs, index_t n_numeric) : n_outputs_(n_outputs), n_numeric_(n_numeric) {}

    [[nodiscard]] index_t n_trees() const { return static_cast<index_t>(level_begin_.size()) - 1; }
    [[nodiscard]] index_t n_outputs() const { return n_outputs_; }
    [[nodiscard]] index_t n_numeric() const { return n_numeric_; }
    [[nodiscard]] const std::vector<split_condition>& conditions() const { return conditions_; }
    [[nodiscard]] const std::vector<float>& leaf_values() const { return leaf_values_; }
    [[nodiscard]] const std::vector<index_t>& level_begin() const { return level_begin_; }
    [[nodiscard]] index_t depth(index_t tree) const {
        return level_begin_[static_cast<std::size_t>(tree + 1)] - level_begin_[static_cast<std::size_t>(tree)];
    }
    [[nodiscard]] const std::vector<index_t>& leaf_begin() const { return leaf_begin_; }
    /// Per leaf: the training rows that reached it when its tree was grown (k_unrecorded_cover for every
    /// leaf of a tree without statistics); tree t's leaves start at leaf_begin()[t] / n_outputs().
    [[nodiscard]] const std::vector<float>& leaf_covers() const { return leaf_covers_; }
    /// Per level, aligned with conditions(): the split's gain (0 for unrecorded trees).
    [[nodiscard]] const std::vector<float>& level_gains() const { return level_gains_; }
    /// Whether the tree's covers and gains were recorded when it was grown.
    [[nodiscard]] bool has_statistics(index_t tree) const {
        return leaf_covers_[static_cast<std::size_t>(leaf_begin_[static_cast<std::size_t>(tree)] / n_outputs_)] !=
               k_unrecorded_cover;
    }
    /// The same trees in the vectorised predictor's layout.
    [[nodiscard]] const packed_trees& packed() const { return packed_; }
    /// The same trees sixteen to a register's lanes, for the one-sample predictor.
    [[nodiscard]] const tree_lanes& lanes() const { return lanes_; }

    /// Appends a tree; all or nothing if an allocation throws.
    void append(const oblivious_tree& tree) {
        const std::size_t trees = level_begin_.size();
        const std::size_t conditions = conditions_.size();
        const std::size_t values = leaf_values_.size();
        const std::size_t leaves = leaf_covers_.size();
        try {
            const std::size_t tree_leaves =
                n_outputs_ > 0 ? tree.leaf_values.size() / static_cast<std::size_t>(n_outputs_) : 0;
            detail::append_statistics(leaf_covers_, tree.leaf_covers, tree_leaves, k_unrecorded_cover, "leaf covers");
            detail::append_statistics(level_gains_, tree.level_gains, tree.levels.size(), 0.0f, "level gains");
            conditions_.insert(conditions_.end(), tree.levels.begin(), tree.levels.end());
            leaf_values_.insert(leaf_values_.end(), tree.leaf_values.begin(), tree.leaf_values.end());
            level_begin_.push_back(static_cast<index_t>(conditions_.size()));
            leaf_begin_.push_back(static_cast<index_t>(leaf_values_.size()));
            // If packing throws after this, the lanes hold one tree more than the forest, and the
            // predictor never takes them again (it checks the counts).
            lanes_.append(tree.levels, static_cast<std::int64_t>(values), static_cast<std::int32_t>(n_numeric_));
            packed_.append_oblivious(tree.levels, tree.leaf_values, n_outputs_);
        } catch (...) {
            detail::shrink_to(conditions_, conditions);
            detail::shrink_to(level_gains_, conditions);
            detail::shrink_to(leaf_values_, values);
            detail::shrink_to(leaf_covers_, leaves);
            detail::shrink_to(level_begin_, trees);
            detail::shrink_to(leaf_begin_, trees);
            throw;
        }
    }

    [[nodiscard]] const float* leaf(index_t tree, const float* numeric_row, const std::int32_t* code_row) const {
        const auto t = static_cast<std::size_t>(tree);
        const split_condition* level = conditions_.data() + level_begin_[t];
        const index_t depth = level_begin_[t + 1] - level_begin_[t];
        const auto n_numeric = static_cast<std::int32_t>(n_numeric_);
        index_t index = 0;
        for (index_t l = 0; l < depth; ++l)
            index = (index << 1) | static_cast<index_t>(level[l].goes_right(numeric_row, code_row, n_numeric));
        return leaf_values_.data() + leaf_begin_[t] + index * n_outputs_;
    }

    /// Rebuilds a forest from saved arrays, checking every condition, that each tree of depth d has
    /// 2^d leaves, and the covers and gains (empty: not recorded, as in files of version 1).
    static oblivious_forest from_arrays(index_t n_outputs, index_t n_numeric,
                                        const std::vector<std::int32_t>& category_counts,
                                        std::vector<split_condition> conditions, std::vector<float> leaf_values,
                                        std::vector<index_t> level_begin, std::vector<index_t> leaf_begin,
                                        std::vector<float> leaf_covers = {}, std::vector<float> level_gains = {}) {
        detail::require<model_file_error>(level_begin.size() == leaf_begin.size(), "the forest has ",
                                          level_begin.size(), " level offsets but ", leaf_begin.size(),
                                          " leaf offsets");
        detail::check_offsets(level_begin, conditions.size(), "level");
        detail::check_offsets(leaf_begin, leaf_values.size(), "leaf");
        detail::check_leaf_values(leaf_values);
        detail::require<model_file_error>(n_outputs > 0, "the forest has ", n_outputs, " outputs");
        const std::size_t n_leaves = leaf_values.size() / static_cast<std::size_t>(n_outputs);
        if (leaf_covers.empty() && level_gains.empty()) {
            leaf_covers.assign(n_leaves, k_unrecorded_cover);
            level_gains.assign(conditions.size(), 0.0f);
        }
        detail::require<model_file_error>(leaf_covers.size() == n_leaves && level_gains.size() == conditions.size(),
                                          "the forest has ", leaf_covers.size(), " leaf covers for ", n_leaves,
                                          " leaves and ", level_gains.size(), " level gains for ", conditions.size(),
                                          " levels");
        for (std::size_t t = 0; t + 1 < level_begin.size(); ++t) {
            const auto tree = static_cast<index_t>(t);
            const index_t depth = level_begin[t + 1] - level_begin[t];
            detail::require<model_file_error>(depth <= k_max_tree_depth, "tree ", tree, " has ", depth, " levels");
            for (index_t l = level_begin[t]; l < level_begin[t + 1]; ++l)
                detail::check_condition(conditions[static_cast<std::size_t>(l)], n_numeric, category_counts, tree);
            detail::require<model_file_error>(leaf_begin[t + 1] - leaf_begin[t] == (index_t{1} << depth) * n_outputs,
                                              "tree ", tree, " of depth ", depth, " has ",
                                              leaf_begin[t + 1] - leaf_begin[t], " leaf values, expected ",
                                              (index_t{1} << depth) * n_outputs);
            const auto first_leaf = static_cast<std::size_t>(leaf_begin[t] / n_outputs);
            detail::check_tree_statistics(
                std::span<const float>(leaf_covers).subspan(first_leaf, std::size_t{1} << depth),
                std::span<const float>(level_gains)
                    .subspan(static_cast<std::size_t>(level_begin[t]), static_cast<std::size_t>(depth)),
                tree);
        }
        oblivious_forest forest(n_outputs, n_numeric);
        forest.conditions_ = std::move(conditions);
        forest.leaf_values_ = std::move(leaf_values);
        forest.level_begin_ = std::move(level_begin);
        forest.leaf_begin_ = std::move(leaf_begin);
        forest.leaf_covers_ = std::move(leaf_covers);
        forest.level_gains_ = std::move(level_gains);
        for (index_t t = 0; t < forest.n_trees(); ++t) {
            const auto first = static_cast<std::size_t>(t);
            forest.lanes_.append(std::span(forest.conditions_)
                                     .subspan(static_cast<std::size_t>(forest.level_begin_[first]),
                                              static_cast<std::size_t>(forest.depth(t))),
                                 forest.leaf_begin_[first], static_cast<std::int32_t>(n_numeric));
            forest.packed_.append_oblivious(
                std::span(forest.conditions_)
                    .subspan(static_cast<std::size_t>(forest.level_begin_[first]),
                             static_cast<std::size_t>(forest.depth(t))),
                std::span(forest.leaf_values_)
                    .subspan(static_cast<std::size_t>(forest.leaf_begin_[first]),
                             static_cast<std::size_t>(forest.leaf_begin_[first + 1] - forest.leaf_begin_[first])),
                n_outputs);
        }
        return forest;
    }

  private:
    index_t n_outputs_ = 0;
    index_t n_numeric_ = 0;
    std::vector<split_condition> conditions_;
    std::vector<float> leaf_values_;
    std::vector<float> leaf_covers_;
    std::vector<float> level_gains_;
    std::vector<index_t> level_begin_{0};
    std::vector<index_t> leaf_begin_{0};
    packed_trees packed_;
    tree_lanes lanes_;
};

} // namespace gbrl
