#pragma once
// Quantile thresholds: the sorted column cut into n_bins + 1 nearly equal parts.

#include "gbrl/data/candidate_generator.hpp"
#include "gbrl/data/detail/numeric_binning.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace gbrl {

/// Models candidate_generator. For a column of n values sorted as v, the thresholds are
/// v[floor(k n / (n_bins + 1))] for k = 1 .. n_bins, with duplicates removed; so each threshold is a
/// value of the batch (as in GBRL's reference). The last one may be the column's maximum, which
/// separates nothing; learners never choose a split with an empty side.
///
/// The values at the cut points are found by radix selection on integer keys (docs/binning.md), not
/// by sorting; the result is the one of std::sort to the bit, falling back to std::sort itself in
/// the two cases where a selection cannot know it: a column with a NaN, and a threshold of zero in a
/// column holding -0 (where the sort's arrangement of -0 and +0 decides the sign).
struct quantile {
    static constexpr std::string_view name = "quantile";

    static std::vector<float> thresholds(std::span<const float> column, int n_bins) {
        std::vector<std::uint32_t> keys(column.size());
        const detail::key_range range = detail::keys_of(column, keys.data());
        return thresholds_of_keys(std::span<const std::uint32_t>(keys), range, n_bins, detail::thread_binning_scratch(),
                                  [&] { return column; });
    }

    /// The thresholds of a column given as float_key keys with their range; column() gives the
    /// floats, asked for only by the exact fallbacks.
    template <class Column>
    static std::vector<float> thresholds_of_keys(std::span<const std::uint32_t> keys, const detail::key_range& range,
                                                 int n_bins, detail::binning_scratch& scratch, Column&& column) {
        const std::size_t n = keys.size();
        if (n == 0) return {};
        if (range.has_nan()) return by_sorting(column(), n_bins);
        const auto m = static_cast<std::size_t>(n_bins);
        const std::size_t parts = m + 1;
        std::size_t* ranks = detail::sized(scratch.ranks, m);
        std::uint32_t* rank_keys = detail::sized(scratch.rank_keys, m);
        for (std::size_t k = 1; k < parts; ++k) ranks[k - 1] = std::min(n - 1, k * n / parts);
        detail::select_ranks(keys, range, std::span<const std::size_t>(ranks, m), rank_keys, scratch);
        std::vector<float> result;
        result.reserve(m);
        bool zero = false;
        for (std::size_t k = 0; k < m; ++k) {
            if (!result.empty() && rank_keys[k] == rank_keys[k - 1]) continue;
            const float value = detail::key_float(rank_keys[k]);
            zero = zero || value == 0.0f;
            result.push_back(value);
        }
        if (zero && range.negative_zero) return by_sorting(column(), n_bins);
        return result;
    }

    /// The definition itself: sort a copy, take the cut points, drop duplicates (the slow path).
    static std::vector<float> by_sorting(std::span<const float> column, int n_bins) {
        std::vector<float> sorted(column.begin(), column.end());
        std::sort(sorted.begin(), sorted.end());
        std::vector<float> result;
        const std::size_t n = sorted.size();
        if (n == 0) return result;
        result.reserve(static_cast<std::size_t>(n_bins));
        const std::size_t parts = static_cast<std::size_t>(n_bins) + 1;
        for (std::size_t k = 1; k < parts; ++k) {
            const float value = sorted[std::min(n - 1, k * n / parts)];
            if (result.empty() || value > result.back()) result.push_back(value);
        }
        return result;
    }
};

} // namespace gbrl
