#pragma once
// Oblivious trees sixteen to a group, level by level, for predicting one sample at a time (an agent
// acting on one observation): the one-sample predictor evaluates the sixteen trees of a group in the
// sixteen lanes of a vector register, where the block predictor (packed_trees.hpp) puts sixteen
// samples in the lanes and leaves fifteen of them empty for one sample.
//
// Group g holds trees 16g .. 16g + 15. For each of the group's levels (its deepest tree's depth) and
// each lane: the feature, the threshold (numeric) or category code (categorical; as the same 32 bits),
// and which of the two it is. A shallower tree's levels are preceded by levels that send everything
// left, so its leaf index is its own. Lanes past the last tree test nothing. Each lane also holds its
// tree's first leaf value in the forest's row-major leaves, so that a leaf's outputs are gathered from
// the forest's own array and nothing is stored twice.

#include "gbrl/core/aligned_allocator.hpp"
#include "gbrl/tree/split_condition.hpp"

#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <vector>

namespace gbrl {

inline constexpr int k_tree_lanes = 16;

class tree_lanes {
  public:
    /// One group's arrays, each level's 16 lanes contiguous.
    struct group_view {
        int depth;
        const std::int32_t* feature;   ///< depth x 16
        const std::int32_t* value;     ///< depth x 16: the threshold's bits, or the category
        const std::uint16_t* category; ///< depth: bit k set where lane k tests a category
        const std::int32_t* leaf_base; ///< 16: the tree's first leaf value in the forest's leaf array
    };

    [[nodiscard]] std::int64_t n_trees() const { return n_trees_; }
    /// False once a tree's leaves start past what a 32-bit gather offset can reach (the predictor
    /// then takes the block path).
    [[nodiscard]] bool addressable() const { return addressable_; }
    [[nodiscard]] group_view group(std::int64_t g) const {
        const auto k = static_cast<std::size_t>(g);
        const std::size_t begin = level_begin_[k];
        return {static_cast<int>(level_begin_[k + 1] - begin), feature_.data() + begin * k_tree_lanes,
                value_.data() + begin * k_tree_lanes, category_.data() + begin, leaf_base_.data() + k * k_tree_lanes};
    }
    [[nodiscard]] std::size_t bytes() const {
        return (feature_.size() + value_.size() + leaf_base_.size()) * sizeof(std::int32_t) +
               category_.size() * sizeof(std::uint16_t) + level_begin_.size() * sizeof(std::size_t);
    }

    /// Appends a tree of these levels whose leaf values start at leaf_begin of the forest's leaf array.
    /// All or nothing if an allocation throws.
    void append(std::span<const split_condition> levels, std::int64_t leaf_begin, std::int32_t n_numeric) {
        const std::size_t sizes[] = {feature_.size(), value_.size(), category_.size(), leaf_base_.size(),
                                     level_begin_.size()};
        try {
            const int lane = static_cast<int>(n_trees_ % k_tree_lanes);
            if (lane == 0) start_group();
            const int depth = static_cast<int>(levels.size());
            if (depth > group_depth()) deepen_group(depth);
            const int pad = group_depth() - depth;
            const std::size_t first = level_begin_[level_begin_.size() - 2];
            for (int l = 0; l < depth; ++l) {
                const split_condition& c = levels[static_cast<std::size_t>(l)];
                const std::size_t slot =
                    (first + static_cast<std::size_t>(pad + l)) * k_tree_lanes + static_cast<std::size_t>(lane);
                feature_[slot] = c.feature;
                if (c.feature < n_numeric) {
                    std::memcpy(&value_[slot], &c.threshold, sizeof(float));
                } else {
                    value_[slot] = c.category;
                    category_[first + static_cast<std::size_t>(pad + l)] |= static_cast<std::uint16_t>(1u << lane);
                }
            }
            addressable_ = addressable_ && leaf_begin <= std::numeric_limits<std::int32_t>::max();
            leaf_base_[leaf_base_.size() - k_tree_lanes + static_cast<std::size_t>(lane)] =
                static_cast<std::int32_t>(leaf_begin);
            ++n_trees_;
        } catch (...) {
            feature_.resize(sizes[0]);
            value_.resize(sizes[1]);
            category_.resize(sizes[2]);
            leaf_base_.resize(sizes[3]);
            level_begin_.resize(sizes[4]);
            throw;
        }
    }

  private:
    [[nodiscard]] int group_depth() const {
        return static_cast<int>(level_begin_.back() - level_begin_[level_begin_.size() - 2]);
    }
    void start_group() {
        level_begin_.push_back(level_begin_.back());
        leaf_base_.resize(leaf_base_.size() + k_tree_lanes, 0);
    }
    /// Adds levels at the top of the open group: its trees so far get levels that send everything left.
    void deepen_group(int depth) {
        const int more = depth - group_depth();
        const std::size_t first = level_begin_[level_begin_.size() - 2];
        const auto at = static_cast<std::ptrdiff_t>(first * k_tree_lanes);
        const auto lanes = static_cast<std::size_t>(more) * k_tree_lanes;
        feature_.insert(feature_.begin() + at, lanes, 0);
        value_.insert(value_.begin() + at, lanes, k_never_right);
        category_.insert(category_.begin() + static_cast<std::ptrdiff_t>(first), static_cast<std::size_t>(more), 0);
        level_begin_.back() += static_cast<std::size_t>(more);
    }

    /// The bits of +infinity: no number, NaN included, is greater.
    static constexpr std::int32_t k_never_right = 0x7f800000;

    std::int64_t n_trees_ = 0;
    bool addressable_ = true;
    std::vector<std::int32_t, detail::aligned_allocator<std::int32_t>> feature_;
    std::vector<std::int32_t, detail::aligned_allocator<std::int32_t>> value_;
    std::vector<std::uint16_t> category_;
    std::vector<std::int32_t, detail::aligned_allocator<std::int32_t>> leaf_base_;
    std::vector<std::size_t> level_begin_{0}; ///< per group, its first level; one more at the end
};

} // namespace gbrl
