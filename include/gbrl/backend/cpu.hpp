#pragma once
// The CPU backend.

#include "gbrl/backend/backend.hpp"
#include "gbrl/backend/detail/vector_predict.hpp"
#include "gbrl/core/threading.hpp"

#include <algorithm>
#include <string_view>

namespace gbrl {

/// Models backend. Histograms are built one feature per thread. Predictions go block by block of
/// 64 samples, and within a block tree by tree, so each tree is read once per block while it is in
/// cache: vectorised with AVX-512 where the processor has it, one sample at a time otherwise
/// (backend/detail/vector_predict.hpp). Every sample adds its trees in tree order, so the sums are
/// bit-identical between the two, to a sample-by-sample walk and to the prediction cache, for any
/// thread count.
struct cpu {
    static constexpr std::string_view name = "cpu";

    static void build_histogram(const binned_matrix& binned, const row_matrix& split_gradients,
                                std::span<const std::int32_t> samples, histogram& out, int n_threads) {
        const index_t n_outputs = split_gradients.cols();
        const index_t stride = out.stride();
        const float* gradients = split_gradients.data();
        std::fill(out.values().begin(), out.values().end(), 0.0);
        const auto work = static_cast<index_t>(samples.size()) * binned.n_features() * stride;
        parallel_for(0, binned.n_features(), n_threads, work, [&](index_t f) {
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
#if GBRL_HAS_AVX512_PREDICT
        if (detail::avx512_predict_available()) {
            detail::predict_avx512(forest, features, first_tree, last_tree, predictions, n_threads);
            return;
        }
#endif
        detail::predict_scalar(forest, features, first_tree, last_tree, predictions, n_threads);
    }
};

static_assert(backend<cpu>);

} // namespace gbrl
