#pragma once
// Quantile thresholds: the sorted column cut into n_bins + 1 nearly equal parts.

#include "gbrl/data/candidate_generator.hpp"

#include <algorithm>
#include <cstddef>
#include <span>
#include <string_view>
#include <vector>

namespace gbrl {

/// Models candidate_generator. For a column of n values sorted as v, the thresholds are
/// v[floor(k n / (n_bins + 1))] for k = 1 .. n_bins, with duplicates removed; so each threshold is a
/// value of the batch (as in GBRL's reference). The last one may be the column's maximum, which
/// separates nothing; learners never choose a split with an empty side.
struct quantile {
    static constexpr std::string_view name = "quantile";

    static std::vector<float> thresholds(std::span<const float> column, int n_bins) {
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
