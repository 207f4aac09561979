#pragma once
// The threads behind parallel_for (threading.hpp): a pool of workers that take chunks of a loop
// from a shared counter, so that whoever runs does the work.
//
// Why not an OpenMP team: a team splits a loop statically and waits at its barrier for every member.
// When the machine's cores are busy with other programs, one member is often not running, and the
// others spin at the barrier until the scheduler brings it back: on 2 busy cores one tree fit took
// 20 to 30 times its 1-thread time (bench/under_load.cpp). Here the caller takes chunks too, a
// worker that wakes late finds the loop done and leaves, and the caller waits only for workers that
// actually joined, spinning briefly and then sleeping on a futex (std::atomic::wait). Every index is
// still run exactly once, by one thread, so results stay bit-identical for any thread count.
//
// One loop runs on the pool at a time: a parallel_for called while another holds the pool (from
// another thread of the program, or nested inside a loop's body) runs serially in its caller, which
// also makes concurrent callers safe. A forked child inherits none of the parent's threads: its pool
// is marked orphaned at the fork, runs every loop in its caller and never joins threads it lacks.

#include "gbrl/core/config.hpp"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#if defined(__unix__) || defined(__APPLE__)
#include <pthread.h>
#define GBRL_POOL_HAS_ATFORK 1
#endif

namespace gbrl::detail {

/// Spins this many times (a pause each) before sleeping: long enough to catch the next loop of a
/// tree's growth on an idle machine, short enough not to hold a busy core.
inline constexpr int k_pool_spin = 4000;

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
}

class worker_pool {
  public:
    /// The process's pool, behind every parallel_for.
    static worker_pool& instance() {
        static worker_pool pool;
        return pool;
    }

    /// A pool of its own (tests create and destroy pools; the library uses instance()).
    worker_pool() {
#if defined(GBRL_POOL_HAS_ATFORK)
        static const bool registered = [] {
            pthread_atfork(nullptr, nullptr, [] { orphan_all_after_fork(); });
            return true;
        }();
        (void)registered;
#endif
        const std::lock_guard lock(live_pools_lock());
        live_pools().push_back(this);
    }

    worker_pool(const worker_pool&) = delete;
    worker_pool& operator=(const worker_pool&) = delete;
    ~worker_pool() {
        {
            const std::lock_guard lock(live_pools_lock());
            std::erase(live_pools(), this);
        }
        if (orphaned_) return; // a forked child: the workers are the parent's, not ours to join
        {
            const std::lock_guard lock(busy_);
            stopping_.store(true, std::memory_order_relaxed);
            state_.fetch_add(k_epoch_step, std::memory_order_release);
            state_.notify_all();
        }
        for (std::thread& worker : workers_) worker.join();
    }

    /// Runs body(i) for i in [begin, end) on the caller and up to threads - 1 workers; returns false,
    /// having run nothing, when the pool is taken (the caller then runs the loop itself).
    template <class Body> bool run(index_t begin, index_t end, int threads, Body& body) {
        if (orphaned_) return false;
        std::unique_lock lock(busy_, std::try_to_lock);
        if (!lock.owns_lock()) return false;
        start_workers(threads - 1);
        job_.call = [](void* context, index_t i) { (*static_cast<Body*>(context))(i); };
        job_.context = &body;
        job_.end = end;
        // Small chunks: a worker the scheduler stops mid-chunk holds back little of the loop.
        job_.chunk = std::max<index_t>(1, (end - begin) / (16 * static_cast<index_t>(threads)));
        job_.next.store(begin, std::memory_order_relaxed);
        job_.failure = nullptr;
        wanted_.store(threads - 1, std::memory_order_relaxed);
        // Open the job: an even epoch (its low word, the joined workers, is 0).
        const std::uint64_t open = (state_.load(std::memory_order_relaxed) | k_active_mask) + 1;
        state_.store(open, std::memory_order_release);
        state_.notify_all();

        take_chunks();
        // Close it (odd epoch): no worker joins any more; wait for those that did.
        state_.fetch_add(k_epoch_step, std::memory_order_acq_rel);
        wait_until([](std::uint64_t s) { return (s & k_active_mask) == 0; });
        if (job_.failure) std::rethrow_exception(job_.failure);
        return true;
    }

  private:
    // state_: epoch in the high 32 bits (even: a job is open, odd: closed), workers inside the job in
    // the low 32 bits.
    static constexpr std::uint64_t k_epoch_step = std::uint64_t{1} << 32;
    static constexpr std::uint64_t k_active_mask = k_epoch_step - 1;

    struct job {
        void (*call)(void*, index_t) = nullptr;
        void* context = nullptr;
        index_t end = 0;
        index_t chunk = 1;
        std::atomic<index_t> next{0};
        std::exception_ptr failure; ///< the first exception a chunk threw (written under failure_lock)
        std::mutex failure_lock;
    };

    static std::vector<worker_pool*>& live_pools() {
        static std::vector<worker_pool*> pools;
        return pools;
    }
    static std::mutex& live_pools_lock() {
        static std::mutex lock;
        return lock;
    }

    /// Runs in a forked child, whose only thread is the one that called fork(): every pool's workers
    /// (and perhaps its busy_ lock, held by a parent thread mid-loop) stayed in the parent. The
    /// thread objects are leaked on purpose: joining or destroying them would wait for, or abort on,
    /// threads that do not exist here. (The child's copy of live_pools_lock is free unless fork()
    /// came from inside a pool's constructor or destructor on another thread.)
    static void orphan_all_after_fork() {
        for (worker_pool* pool : live_pools()) {
            pool->orphaned_ = true;
            new std::vector<std::thread>(std::move(pool->workers_)); // NOLINT: never to be joined
        }
    }

    /// Starts workers up to `count`, called under busy_ before a job opens. Each worker is told the
    /// epoch it starts from: a thread the scheduler first runs much later (a busy machine, or the
    /// program already exiting) must still see every later epoch change, the destructor's included,
    /// rather than take the current epoch for one it has seen and sleep through it.
    void start_workers(int count) {
        const std::uint64_t epoch = state_.load(std::memory_order_relaxed) >> 32;
        while (static_cast<int>(workers_.size()) < count) {
            const int index = static_cast<int>(workers_.size());
            workers_.emplace_back([this, index, epoch] { work(index, epoch); });
        }
    }

    /// Runs chunks until the loop is exhausted; exceptions are kept for the caller.
    void take_chunks() {
        for (;;) {
            const index_t first = job_.next.fetch_add(job_.chunk, std::memory_order_relaxed);
            if (first >= job_.end) return;
            const index_t last = std::min(job_.end, first + job_.chunk);
            try {
                for (index_t i = first; i < last; ++i) job_.call(job_.context, i);
            } catch (...) {
                const std::lock_guard lock(job_.failure_lock);
                if (!job_.failure) job_.failure = std::current_exception();
                job_.next.store(job_.end, std::memory_order_relaxed); // stop handing out chunks
            }
        }
    }

    /// The state once done(state) holds: spins k_pool_spin pauses, then sleeps on the futex.
    template <class Done> std::uint64_t wait_until(Done done) {
        std::uint64_t s = state_.load(std::memory_order_acquire);
        for (int spin = 0; !done(s); ++spin) {
            if (spin < k_pool_spin)
                cpu_relax();
            else
                state_.wait(s, std::memory_order_acquire);
            s = state_.load(std::memory_order_acquire);
        }
        return s;
    }

    void work(int index, std::uint64_t seen) {
        for (;;) {
            std::uint64_t s = wait_until([seen](std::uint64_t now) { return (now >> 32) != seen; });
            if (stopping_.load(std::memory_order_relaxed)) return;
            seen = s >> 32;
            if ((seen & 1) != 0 || index >= wanted_.load(std::memory_order_relaxed)) continue; // closed, or not needed
            // Join, unless the job closed in the meantime.
            bool joined = false;
            while (!joined && (s >> 32) == seen)
                joined = state_.compare_exchange_weak(s, s + 1, std::memory_order_acq_rel, std::memory_order_acquire);
            if (!joined) continue;
            take_chunks();
            if (((state_.fetch_sub(1, std::memory_order_acq_rel) - 1) & k_active_mask) == 0) state_.notify_all();
        }
    }

    std::mutex busy_;
    std::vector<std::thread> workers_;
    std::atomic<std::uint64_t> state_{k_epoch_step}; // epoch 1: closed
    std::atomic<int> wanted_{0};
    std::atomic<bool> stopping_{false};
    bool orphaned_ = false; ///< set in a forked child (orphan_all_after_fork)
    job job_;
};

} // namespace gbrl::detail

#undef GBRL_POOL_HAS_ATFORK
