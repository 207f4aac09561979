#pragma once
// Uniform thresholds: n_bins evenly spaced values from the column's minimum.

#include "gbrl/data/candidate_generator.hpp"
#include "gbrl/data/detail/numeric_binning.hpp"

#include <algorithm>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace gbrl {

/// Models candidate_generator. Thresholds min + k (max - min) / n_bins for k = 0 .. n_bins - 1,
/// computed in double and rounded to float, duplicates removed (a constant column gives one).
struct uniform {
    static constexpr std::string_view name = "uniform";

    static std::vector<float> thresholds(std::span<const float> column, int n_bins) {
        if (column.empty()) return {};
        const auto [low, high] = std::minmax_element(column.begin(), column.end());
        return of_range(*low, *high, n_bins);
    }

    /// The thresholds of a column given as float_key keys with their range (min and max come from
    /// the range); column() gives the floats, asked for only where the range cannot tell the result:
    /// a NaN, or an extreme of zero in a column holding -0 (std::minmax_element's pick decides the sign).
    template <class Column>
    static std::vector<float> thresholds_of_keys(std::span<const std::uint32_t> keys, const detail::key_range& range,
                                                 int n_bins, detail::binning_scratch& /*scratch*/, Column&& column) {
        if (keys.empty()) return {};
        const float low = detail::key_float(range.low);
        const float high = detail::key_float(range.high);
        if (range.has_nan() || (range.negative_zero && (low == 0.0f || high == 0.0f)))
            return thresholds(column(), n_bins);
        return of_range(low, high, n_bins);
    }

    /// The thresholds of a column whose minimum is low and maximum high.
    static std::vector<float> of_range(float low, float high, int n_bins) {
        std::vector<float> result;
        const double min = low;
        const double width = (static_cast<double>(high) - min) / n_bins;
        result.reserve(static_cast<std::size_t>(n_bins));
        for (int k = 0; k < n_bins; ++k) {
            const auto value = static_cast<float>(min + k * width);
            if (result.empty() || value > result.back()) result.push_back(value);
        }
        return result;
    }
};

} // namespace gbrl
