#pragma once
// The evaluation layout of shallow trees, kept beside a forest's canonical arrays for the vectorised
// CPU predictor. A tree of depth at most k_packed_max_depth is stored complete to its depth: its
// conditions (oblivious: one per level; greedy: every inner node in heap order, a leaf above the
// last level padded by "no condition" nodes that send everything left), and its leaves output-major
// (all leaves of output 0, then output 1, ...), so that one output's leaves sit in one or two vector
// registers and a leaf lookup is a register permute instead of a memory gather. A greedy leaf above
// the last level fills the run of heap leaves under it. Deeper trees are not packed; the predictor
// walks them one sample at a time.

#include "gbrl/core/aligned_allocator.hpp"
#include "gbrl/tree/split_condition.hpp"

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

namespace gbrl {

namespace detail {

/// Drops the elements past `size` (never allocates: rolling back a failed append).
template <class T, class Allocator> void shrink_to(std::vector<T, Allocator>& values, std::size_t size) {
    if (values.size() > size) values.erase(values.begin() + static_cast<std::ptrdiff_t>(size), values.end());
}

} // namespace detail

/// Deepest tree the packed layout holds: 31 greedy inner nodes fit the bits of a 32-bit word and 32
/// leaves two 16-float registers.
inline constexpr int k_packed_max_depth = 5;

/// Leaves are stored at least this many per output (one 16-float register), repeating a shallower
/// tree's leaves, so the predictor loads whole registers.
inline constexpr int k_packed_min_leaves = 16;

/// A condition slot of a packed greedy tree that tests nothing: samples go left.
inline constexpr std::int32_t k_no_condition = -1;

/// Packed trees, one entry per tree of the forest (trees too deep to pack have depth -1).
class packed_trees {
  public:
    /// Depth of tree t in the packed layout, or -1 when it is not packed.
    [[nodiscard]] int depth(std::int64_t tree) const { return depth_[static_cast<std::size_t>(tree)]; }
    [[nodiscard]] const split_condition* conditions(std::int64_t tree) const {
        return conditions_.data() + condition_begin_[static_cast<std::size_t>(tree)];
    }
    /// The leaves of output d of tree t: leaves_per_output(t) floats.
    [[nodiscard]] const float* leaves(std::int64_t tree, std::int64_t output) const {
        const auto t = static_cast<std::size_t>(tree);
        return leaves_.data() + leaf_begin_[t] + output * leaves_per_output(depth_[t]);
    }
    /// Leaves stored per output for a packed tree of this depth.
    [[nodiscard]] static std::int64_t leaves_per_output(int depth) {
        return std::max<std::int64_t>(k_packed_min_leaves, std::int64_t{1} << std::max(depth, 0));
    }
    [[nodiscard]] std::size_t bytes() const {
        return conditions_.size() * sizeof(split_condition) + leaves_.size() * sizeof(float) +
               depth_.size() * (sizeof(int) + 2 * sizeof(std::int64_t));
    }

    /// An oblivious tree: its level conditions and 2^levels x n_outputs row-major leaf values. Every
    /// append is all or nothing: if an allocation throws, nothing of the tree stays.
    void append_oblivious(std::span<const split_condition> levels, std::span<const float> leaf_values,
                          std::int64_t n_outputs) {
        all_or_nothing([&] {
            const auto depth = static_cast<int>(levels.size());
            if (!begin_tree(depth)) return;
            conditions_.insert(conditions_.end(), levels.begin(), levels.end());
            const std::int64_t n_leaves = std::int64_t{1} << depth;
            append_leaves(
                depth, n_outputs, [&](std::int64_t slot) { return slot % n_leaves; }, leaf_values);
        });
    }

    /// A greedy tree: nodes as greedy_forest stores them (children at left and left + 1, leaves with
    /// dense leaf indices), root first, and n_leaves x n_outputs row-major leaf values.
    template <class Node>
    void append_greedy(std::span<const Node> nodes, std::span<const float> leaf_values, std::int64_t n_outputs) {
        all_or_nothing([&] { append_greedy_tree(nodes, leaf_values, n_outputs); });
    }

  private:
    /// Runs append; if it throws, shrinks every array back to its size before (shrinking never
    /// allocates) and rethrows.
    template <class Append> void all_or_nothing(Append&& append) {
        const std::size_t trees = depth_.size();
        const std::size_t conditions = conditions_.size();
        const std::size_t leaves = leaves_.size();
        try {
            append();
        } catch (...) {
            detail::shrink_to(depth_, trees);
            detail::shrink_to(condition_begin_, trees);
            detail::shrink_to(leaf_begin_, trees);
            detail::shrink_to(conditions_, conditions);
            detail::shrink_to(leaves_, leaves);
            throw;
        }
    }

    template <class Node>
    void append_greedy_tree(std::span<const Node> nodes, std::span<const float> leaf_values, std::int64_t n_outputs) {
        const int depth = greedy_depth(nodes, 0);
        if (!begin_tree(depth)) return;
        const std::int64_t n_inner = (std::int64_t{1} << depth) - 1;
        const std::int64_t n_leaves = std::int64_t{1} << depth;
        const std::size_t first_condition = conditions_.size();
        split_condition none;
        none.feature = k_no_condition;
        conditions_.resize(first_condition + static_cast<std::size_t>(n_inner), none);
        // Heap slot of every leaf position, filled by walking the tree from the root.
        std::vector<std::int32_t> leaf_of_slot(static_cast<std::size_t>(n_leaves), 0);
        fill_greedy(nodes, 0, 0, 0, depth, conditions_.data() + first_condition, leaf_of_slot);
        append_leaves(
            depth, n_outputs,
            [&](std::int64_t slot) { return std::int64_t{leaf_of_slot[static_cast<std::size_t>(slot % n_leaves)]}; },
            leaf_values);
    }

    template <class Node> static int greedy_depth(std::span<const Node> nodes, std::int32_t k) {
        const Node& node = nodes[static_cast<std::size_t>(k)];
        if (node.is_leaf()) return 0;
        return 1 + std::max(greedy_depth(nodes, node.left), greedy_depth(nodes, node.left + 1));
    }

    /// Writes node k, found at heap slot `slot` of `level`, and its subtree.
    template <class Node>
    static void fill_greedy(std::span<const Node> nodes, std::int32_t k, std::int64_t slot, int level, int depth,
                            split_condition* conditions, std::vector<std::int32_t>& leaf_of_slot) {
        const Node& node = nodes[static_cast<std::size_t>(k)];
        if (node.is_leaf()) {
            // The heap leaves under this slot: a run of 2^(depth - level) positions.
            const std::int64_t width = std::int64_t{1} << (depth - level);
            const std::int64_t first = (slot + 1) * width - (std::int64_t{1} << depth);
            std::fill_n(leaf_of_slot.begin() + first, width, node.leaf);
            return;
        }
        conditions[slot] = node.condition;
        fill_greedy(nodes, node.left, 2 * slot + 1, level + 1, depth, conditions, leaf_of_slot);
        fill_greedy(nodes, node.left + 1, 2 * slot + 2, level + 1, depth, conditions, leaf_of_slot);
    }

    bool begin_tree(int depth) {
        const bool packed = depth <= k_packed_max_depth;
        depth_.push_back(packed ? depth : -1);
        condition_begin_.push_back(static_cast<std::int64_t>(conditions_.size()));
        leaf_begin_.push_back(static_cast<std::int64_t>(leaves_.size()));
        return packed;
    }

    /// Output-major leaves: slot s of output d holds the row-major leaf leaf_of(s) of output d.
    template <class LeafOf>
    void append_leaves(int depth, std::int64_t n_outputs, LeafOf leaf_of, std::span<const float> leaf_values) {
        const std::int64_t per_output = leaves_per_output(depth);
        for (std::int64_t d = 0; d < n_outputs; ++d)
            for (std::int64_t s = 0; s < per_output; ++s)
                leaves_.push_back(leaf_values[static_cast<std::size_t>(leaf_of(s) * n_outputs + d)]);
    }

    std::vector<int> depth_;
    std::vector<std::int64_t> condition_begin_;
    std::vector<std::int64_t> leaf_begin_;
    // Cache-line aligned: each output's 16 leaves of a depth-4 tree are one aligned 64-byte load.
    std::vector<split_condition, detail::aligned_allocator<split_condition>> conditions_;
    std::vector<float, detail::aligned_allocator<float>> leaves_;
};

} // namespace gbrl
