#pragma once
// The slow, obviously right numeric binning that gbrl used before docs/binning.md's algorithm:
// copy each column, std::sort it for quantile thresholds (std::minmax_element for uniform ones),
// then bin every value by binary search. The fast path must give the same floats and bins.

#include <gbrl/data/binned_matrix.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace gbrl_test {

struct reference_quantile {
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

struct reference_uniform {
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

/// Thresholds and numeric bins of a batch, the old way (one column at a time, serial).
struct reference_binning {
    std::vector<std::vector<float>> thresholds;
    std::vector<std::uint16_t> bins; // feature-major, as binned_matrix::bins
};

template <class Thresholds> reference_binning reference_bin_numeric(const gbrl::feature_view& features, int n_bins) {
    reference_binning result;
    const gbrl::index_t rows = features.rows();
    result.thresholds.resize(static_cast<std::size_t>(features.n_numeric()));
    result.bins.resize(static_cast<std::size_t>(rows * features.n_numeric()));
    for (gbrl::index_t f = 0; f < features.n_numeric(); ++f) {
        std::vector<float> column(static_cast<std::size_t>(rows));
        for (gbrl::index_t i = 0; i < rows; ++i) column[static_cast<std::size_t>(i)] = features.numeric(i, f);
        auto& thresholds = result.thresholds[static_cast<std::size_t>(f)];
        thresholds = Thresholds::thresholds(std::span<const float>(column), n_bins);
        for (gbrl::index_t i = 0; i < rows; ++i) {
            const float x = column[static_cast<std::size_t>(i)];
            result.bins[static_cast<std::size_t>(f * rows + i)] = static_cast<std::uint16_t>(
                std::lower_bound(thresholds.begin(), thresholds.end(), x) - thresholds.begin());
        }
    }
    return result;
}

} // namespace gbrl_test
