#pragma once
// The CPU backend's histogram build. The node's split gradients are first copied once into
// contiguous [1, g'_0, ..., g'_{D-1}] rows of doubles in sample order, so the pass over each feature
// reads them sequentially and converts nothing, instead of reading and widening D floats of a
// scattered gradient row once per feature. Each feature's bins still receive its samples in sample
// order, so the sums are the same, bit for bit, as adding the samples one by one.

#include "gbrl/core/threading.hpp"
#include "gbrl/data/binned_matrix.hpp"
#include "gbrl/split/histogram.hpp"

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

namespace gbrl::detail {

/// Adds every sample's row to its bin of features [0, Group) of the given columns, all in one pass
/// over the samples: the independent chains of the features hide each other's latency. Stride > 0
/// fixes the row length at compile time (the common D = 1, 2, 3), 0 takes it from `stride`.
template <int Group, int Stride>
void add_feature_rows(const std::uint16_t* const* bins, std::span<const std::int32_t> samples,
                      const double* sample_rows, index_t stride, double* const* feature_rows) {
    const index_t width = Stride > 0 ? Stride : stride;
    for (std::size_t k = 0; k < samples.size(); ++k) {
        const double* add = sample_rows + static_cast<index_t>(k) * width;
        const std::int32_t i = samples[k];
        for (int f = 0; f < Group; ++f) {
            double* row = feature_rows[f] + bins[f][i] * width;
            for (index_t j = 0; j < width; ++j) row[j] += add[j];
        }
    }
}

/// Features per pass over a node's samples.
inline constexpr index_t k_histogram_feature_group = 4;

template <int Group>
void add_feature_group(const std::uint16_t* const* bins, std::span<const std::int32_t> samples,
                       const double* sample_rows, index_t stride, double* const* feature_rows) {
    switch (stride) {
    case 2:
        add_feature_rows<Group, 2>(bins, samples, sample_rows, stride, feature_rows);
        break;
    case 3:
        add_feature_rows<Group, 3>(bins, samples, sample_rows, stride, feature_rows);
        break;
    case 4:
        add_feature_rows<Group, 4>(bins, samples, sample_rows, stride, feature_rows);
        break;
    default:
        add_feature_rows<Group, 0>(bins, samples, sample_rows, stride, feature_rows);
        break;
    }
}

inline void build_histogram_rows(const binned_matrix& binned, const row_matrix& split_gradients,
                                 std::span<const std::int32_t> samples, histogram& out, int n_threads) {
    const index_t n_outputs = split_gradients.cols();
    const index_t stride = out.stride();
    std::fill(out.values().begin(), out.values().end(), 0.0);
    thread_local std::vector<double> sample_rows;
    sample_rows.resize(samples.size() * static_cast<std::size_t>(stride));
    for (std::size_t k = 0; k < samples.size(); ++k) {
        double* row = sample_rows.data() + static_cast<index_t>(k) * stride;
        const float* g = split_gradients.data() + index_t{samples[k]} * n_outputs;
        row[0] = 1.0;
        for (index_t d = 0; d < n_outputs; ++d) row[1 + d] = g[d];
    }
    const double* rows = sample_rows.data();
    const index_t n_features = binned.n_features();
    const index_t n_groups = (n_features + k_histogram_feature_group - 1) / k_histogram_feature_group;
    const auto work = static_cast<index_t>(samples.size()) * n_features * stride;
    parallel_for(0, n_groups, n_threads, work, [&](index_t group) {
        const index_t first = group * k_histogram_feature_group;
        const index_t count = std::min(k_histogram_feature_group, n_features - first);
        const std::uint16_t* bins[k_histogram_feature_group];
        double* feature_rows[k_histogram_feature_group];
        for (index_t f = 0; f < count; ++f) {
            bins[f] = binned.column(first + f);
            feature_rows[f] = out.row(binned.bin_offset[first + f]);
        }
        if (count == k_histogram_feature_group)
            add_feature_group<k_histogram_feature_group>(bins, samples, rows, stride, feature_rows);
        else
            for (index_t f = 0; f < count; ++f) add_feature_group<1>(bins + f, samples, rows, stride, feature_rows + f);
    });
}

} // namespace gbrl::detail
