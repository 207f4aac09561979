#pragma once
// The CPU backend.

#include "gbrl/backend/backend.hpp"
#include "gbrl/core/threading.hpp"

#include <algorithm>
#include <string_view>

namespace gbrl {

/// Models backend. Histograms are built one feature per thread; predictions one block of samples per
/// thread, each sample's trees added in tree order. Both are bit-identical for any thread count.
struct cpu {
    static constexpr std::string_view name = "cpu";

    static void build_histogram(const binned_matrix& binned, const row_matrix& split_gradients,
                                std::span<const std::int32_t> samples, histogram& out, int n_threads) {
        const index_t n_outputs = split_gradients.cols();
        const index_t stride = out.stride();
        const float* gradients = split_gradients.data();
        std::fill(out.values().begin(), out.values().end(), 0.0);
        parallel_for(0, binned.n_features(), n_threads, [&](index_t f) {
            const std::uint16_t* bins = binned.column(f);
            double* rows = out.row(binned.bin_offset[f]);
            for (const std::int32_t i : samples) {
                double* row = rows + bins[i] * stride;
                const float* g = gradients + i * n_outputs;
                row[0] += 1.0;
                for (index_t d = 0; d < n_outputs; ++d) row[1 + d] += g[d];
            }
        });
    }

    template <class Forest>
    static void predict(const Forest& forest, const feature_view& features, index_t first_tree, index_t last_tree,
                        float* predictions, int n_threads) {
        constexpr index_t k_block = 64;
        const index_t n_outputs = forest.n_outputs();
        const index_t n_blocks = (features.rows() + k_block - 1) / k_block;
        parallel_for(0, n_blocks, n_threads, [&](index_t block) {
            const index_t end = std::min(features.rows(), (block + 1) * k_block);
            for (index_t i = block * k_block; i < end; ++i) {
                const float* numeric_row = features.numeric_row(i);
                const std::int32_t* code_row = features.n_categorical() > 0 ? features.code_row(i) : nullptr;
                float* out = predictions + i * n_outputs;
                for (index_t t = first_tree; t < last_tree; ++t) {
                    const float* leaf = forest.leaf(t, numeric_row, code_row);
                    for (index_t d = 0; d < n_outputs; ++d) out[d] += leaf[d];
                }
            }
        });
    }
};

static_assert(backend<cpu>);

} // namespace gbrl
