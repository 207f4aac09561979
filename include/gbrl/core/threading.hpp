#pragma once
// Parallel loops. OpenMP when the build has it (GBRL_ENABLE_OPENMP), a plain loop otherwise.
// Every parallel loop in gbrl gives each output element to exactly one iteration and sums in a fixed
// order inside it, so results are bit-identical for any thread count.

#include "gbrl/core/config.hpp"

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace gbrl {

/// Number of threads a loop will use when settings ask for n_threads (0 = all available).
inline int resolve_threads(int n_threads) {
#if defined(_OPENMP)
    return n_threads > 0 ? n_threads : omp_get_max_threads();
#else
    (void)n_threads;
    return 1;
#endif
}

/// Below this many elementary operations a loop runs serially: waking threads costs microseconds,
/// and on a loaded machine a spinning OpenMP team costs far more.
inline constexpr index_t k_min_parallel_work = index_t{1} << 15;

/// Calls body(i) for i in [begin, end), spread over n_threads threads in static contiguous chunks
/// when the loop has at least two iterations and `work` (the caller's estimate of the operations in
/// the whole loop) is at least k_min_parallel_work.
template <class Body> void parallel_for(index_t begin, index_t end, int n_threads, index_t work, Body&& body) {
#if defined(_OPENMP)
    const int threads = resolve_threads(n_threads);
    if (threads > 1 && end - begin >= 2 && work >= k_min_parallel_work) {
#pragma omp parallel for schedule(static) num_threads(threads)
        for (index_t i = begin; i < end; ++i) body(i);
        return;
    }
#else
    (void)n_threads;
    (void)work;
#endif
    for (index_t i = begin; i < end; ++i) body(i);
}

} // namespace gbrl
