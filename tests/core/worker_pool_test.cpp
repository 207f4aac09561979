// The worker pool behind parallel_for (gbrl/core/worker_pool.hpp): every index run exactly once,
// exceptions carried to the caller, pools that are destroyed before their workers first run, and a
// forked child that uses and destroys its copy of a pool.

#include <catch2/catch.hpp>
#include <gbrl/core/threading.hpp>
#include <gbrl/core/worker_pool.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <future>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#if defined(__unix__)
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>
#endif

namespace {

using gbrl::index_t;
using gbrl::detail::worker_pool;

/// Runs `work` on a thread of its own and aborts the test program, saying why, if it has not finished
/// within `limit`: a pool that hangs in its destructor would otherwise hang the suite until CTest's
/// timeout, with no message.
template <class Work> void within(std::chrono::seconds limit, const char* what, Work work) {
    std::packaged_task<void()> task(work);
    std::future<void> done = task.get_future();
    std::thread runner(std::move(task));
    if (done.wait_for(limit) != std::future_status::ready) {
        std::fprintf(stderr, "worker pool test: %s did not finish within %lld s (a hang)\n", what,
                     static_cast<long long>(limit.count()));
        std::abort();
    }
    runner.join();
    done.get();
}

} // namespace

TEST_CASE("a worker pool runs every index exactly once, for any range and thread count", "[core][threads]") {
    worker_pool pool;
    for (const int threads : {2, 3, 4, 8})
        for (const index_t n : {index_t{2}, index_t{3}, index_t{17}, index_t{1000}, index_t{100003}}) {
            std::vector<std::atomic<int>> runs(static_cast<std::size_t>(n) + 10);
            auto body = [&](index_t i) { runs[static_cast<std::size_t>(i)].fetch_add(1, std::memory_order_relaxed); };
            REQUIRE(pool.run(5, n + 5, threads, body)); // a free pool takes the loop
            for (index_t i = 0; i < n + 10; ++i) {
                const int expected = i >= 5 && i < n + 5 ? 1 : 0;
                if (runs[static_cast<std::size_t>(i)].load() != expected) {
                    INFO("threads " << threads << ", n " << n << ", index " << i);
                    CHECK(runs[static_cast<std::size_t>(i)].load() == expected);
                }
            }
        }
}

TEST_CASE("a worker pool gives the caller the first exception a loop body throws", "[core][threads]") {
    worker_pool pool;
    std::atomic<index_t> ran{0};
    auto body = [&](index_t i) {
        ran.fetch_add(1, std::memory_order_relaxed);
        if (i == 1234) throw std::runtime_error("index 1234 failed");
    };
    CHECK_THROWS_WITH(pool.run(0, 100000, 2, body), "index 1234 failed");
    CHECK(ran.load() <= 100000); // chunks stop being handed out after the failure
    // The pool is usable afterwards.
    std::atomic<index_t> sum{0};
    auto add = [&](index_t i) { sum.fetch_add(i, std::memory_order_relaxed); };
    REQUIRE(pool.run(0, 1000, 2, add));
    CHECK(sum.load() == 999 * 1000 / 2);
}

TEST_CASE("a nested loop on a busy pool is refused and runs in its caller", "[core][threads]") {
    worker_pool pool;
    std::atomic<int> refused{0};
    std::atomic<index_t> inner_runs{0};
    auto inner = [&](index_t) { inner_runs.fetch_add(1, std::memory_order_relaxed); };
    auto outer = [&](index_t) {
        if (!pool.run(0, 10, 2, inner)) {
            refused.fetch_add(1, std::memory_order_relaxed);
            for (index_t i = 0; i < 10; ++i) inner(i);
        }
    };
    REQUIRE(pool.run(0, 8, 2, outer));
    CHECK(refused.load() == 8);
    CHECK(inner_runs.load() == 80);
}

// The hang CI met (every test's assertions passed, then the program never exited): a worker the
// scheduler first ran after the destructor had announced the stop took that announcement for an
// epoch it had already seen and slept forever, so join() never returned. Pools destroyed right after
// their first loop, with their workers barely started, reproduce it within a few hundred rounds on a
// busy machine.
TEST_CASE("a worker pool destroyed right after its first loop joins its workers", "[core][threads]") {
    within(std::chrono::seconds(120), "creating and destroying 400 pools", [] {
        for (int round = 0; round < 400; ++round) {
            worker_pool pool;
            std::atomic<index_t> sum{0};
            auto add = [&](index_t i) { sum.fetch_add(i, std::memory_order_relaxed); };
            REQUIRE(pool.run(0, 64, 2 + round % 3, add));
            REQUIRE(sum.load() == 63 * 64 / 2);
        } // ~worker_pool: stop announced, workers joined
    });
}

#if defined(__unix__)
// A child forked after the parent's pool has started workers has none of them: its loops must run in
// the child itself, and its exit (which destroys the pool) must not wait for the parent's threads.
TEST_CASE("a forked child runs parallel loops alone and exits without joining its parent's workers",
          "[core][threads]") {
    std::atomic<index_t> warm{0};
    gbrl::parallel_for(0, 1 << 16, 2, index_t{1} << 20,
                       [&](index_t i) { warm.fetch_add(i & 1, std::memory_order_relaxed); });
    REQUIRE(warm.load() == (1 << 15));

    worker_pool pool; // a second pool, with workers, to be destroyed by the child's own code
    std::atomic<index_t> before{0};
    auto count = [&](index_t) { before.fetch_add(1, std::memory_order_relaxed); };
    REQUIRE(pool.run(0, 5000, 2, count));

    const pid_t child = fork();
    REQUIRE(child >= 0);
    if (child == 0) {
        // The child: exit code 0 only if every loop ran right and both pools were destroyed. The
        // local pool is destroyed here by hand (std::exit destroys no locals), the static one by
        // std::exit.
        int status = 0;
        {
            std::atomic<index_t> sum{0};
            auto add = [&](index_t i) { sum.fetch_add(i, std::memory_order_relaxed); };
            if (pool.run(0, 1000, 2, add)) status = 2; // an orphaned pool refuses: the caller runs it
            gbrl::parallel_for(0, 1000, 2, index_t{1} << 20, add);
            if (sum.load() != 999 * 1000 / 2) status = 3;
        }
        std::destroy_at(&pool);
        std::exit(status);
    }
    int status = -1;
    bool exited = false;
    for (int tick = 0; tick < 600 && !exited; ++tick) { // up to 60 s
        const pid_t got = waitpid(child, &status, WNOHANG);
        REQUIRE(got >= 0);
        exited = got == child;
        if (!exited) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (!exited) {
        kill(child, SIGKILL);
        waitpid(child, &status, 0);
    }
    REQUIRE(exited); // the child did not hang at exit
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
}
#endif
