#pragma once
// Uniform thresholds: n_bins evenly spaced values from the column's minimum.

#include "gbrl/data/candidate_generator.hpp"

#include <algorithm>
#include <span>
#include <string_view>
#include <vector>

namespace gbrl {

/// Models candidate_generator. Thresholds min + k (max - min) / n_bins for k = 0 .. n_bins - 1,
/// computed in double and rounded to float, duplicates removed (a constant column gives one).
struct uniform {
    static constexpr std::string_view name = "uniform";

    static std::vector<float> thresholds(std::span<const float> column, int n_bins) {
        std::vector<float> result;
        if (column.empty()) return result;
        const auto [low, high] = std::minmax_element(column.begin(), column.end());
        const double min = *low;
        const double width = (static_cast<double>(*high) - min) / n_bins;
        result.reserve(static_cast<std::size_t>(n_bins));
        for (int k = 0; k < n_bins; ++k) {
            const auto value = static_cast<float>(min + k * width);
            if (result.empty() || value > result.back()) result.push_back(value);
        }
        return result;
    }
};

} // namespace gbrl
