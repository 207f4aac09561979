#pragma once
// Parallel loops, run by gbrl's worker pool (worker_pool.hpp: chunks taken from a shared counter, so
// a loop does not stall when the machine's cores are busy elsewhere). Every parallel loop in gbrl
// gives each output element to exactly one iteration and sums in a fixed order inside it, so results
// are bit-identical for any thread count. A build with OpenMP (GBRL_ENABLE_OPENMP) is a threaded
// build, and OpenMP's thread count (OMP_NUM_THREADS) is the default; a build without it is serial.

#include "gbrl/core/config.hpp"
#include "gbrl/core/worker_pool.hpp"

#include <algorithm>

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace gbrl {

/// Number of threads a loop will use when settings ask for n_threads (0 = all available).
inline int resolve_threads(int n_threads) {
#if defined(_OPENMP)
    return n_threads > 0 ? n_threads : omp_get_max_threads();
#else
    (void)n_threads; // a build without OpenMP (GBRL_ENABLE_OPENMP off, or none found) is serial
    return 1;
#endif
}

/// Below this many elementary operations a loop runs serially: waking threads costs microseconds,
/// and on a loaded machine a waiting thread may not run for a while.
inline constexpr index_t k_min_parallel_work = index_t{1} << 15;

/// Calls body(i) for i in [begin, end), spread over n_threads threads (chunks taken by whichever runs)
/// when the loop has at least two iterations and `work` (the caller's estimate of the operations in
/// the whole loop) is at least k_min_parallel_work.
template <class Body> void parallel_for(index_t begin, index_t end, int n_threads, index_t work, Body&& body) {
    const int threads = resolve_threads(n_threads);
    if (threads > 1 && end - begin >= 2 && work >= k_min_parallel_work) {
        const int useful = static_cast<int>(std::min<index_t>(threads, end - begin));
        if (detail::worker_pool::instance().run(begin, end, useful, body)) return;
    }
    for (index_t i = begin; i < end; ++i) body(i);
}

} // namespace gbrl
