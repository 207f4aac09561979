#pragma once
// The CPU backend.

#include "gbrl/backend/backend.hpp"
#include "gbrl/backend/detail/histogram_build.hpp"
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
        detail::build_histogram_rows(binned, split_gradients, samples, out, n_threads);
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
