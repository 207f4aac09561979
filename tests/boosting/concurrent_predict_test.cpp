// The promise of docs/reliability.md for concurrent prediction: predict() is const and keeps no
// state between calls (on the cpu backend), so any number of threads may call it on one shared
// ensemble at once, each getting exactly what a single caller gets. Run under ThreadSanitizer by
// .ci/sanitize, which also proves the calls do not race.

#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>

#include <cmath>
#include <cstdint>
#include <latch>
#include <string>
#include <thread>
#include <vector>

#include "support/test_support.hpp"

namespace {

using gbrl::index_t;
using gbrl_test::label;

using greedy_l2 = gbrl::ensemble<gbrl::greedy<gbrl::l2>>;
using oblivious_cosine = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;

constexpr index_t k_rows = 1500; // with 40 trees, past k_min_parallel_work: n_threads = 2 runs a team
constexpr int k_trees = 40;
constexpr int k_callers = 4;
constexpr int k_calls_per_caller = 6;

struct observations {
    gbrl::row_matrix numeric;
    gbrl::string_matrix strings;
};

observations make_observations(gbrl::rng& random, index_t rows) {
    observations o{gbrl::row_matrix(rows, 3), gbrl::string_matrix(rows, 2)};
    for (index_t i = 0; i < rows; ++i) {
        for (int f = 0; f < 3; ++f) o.numeric(i, f) = static_cast<float>(2 * random.uniform() - 1);
        for (int c = 0; c < 2; ++c) o.strings(i, c) = label("v", random.below(static_cast<std::uint64_t>(4 + c)));
    }
    return o;
}

/// An ensemble of k_trees trees that split on numeric and categorical features.
template <class Ensemble> Ensemble trained(int n_threads) {
    gbrl::ensemble_settings s;
    s.n_outputs = 2;
    s.n_numeric = 3;
    s.n_categorical = 2;
    s.tree.max_depth = 4;
    s.tree.n_bins = 32;
    s.n_threads = n_threads;
    Ensemble model(s);
    gbrl::rng random(17);
    const observations o = make_observations(random, 400);
    for (int t = 0; t < k_trees; ++t) {
        gbrl::row_matrix gradients(o.numeric.rows(), 2);
        const gbrl::row_matrix current = model.predict(o.numeric, o.strings);
        for (index_t i = 0; i < o.numeric.rows(); ++i) {
            const double target0 = std::sin(3.0 * o.numeric(i, 0)) + (o.strings(i, 0) == "v1" ? 1.5 : 0.0);
            const double target1 = o.numeric(i, 1) * o.numeric(i, 2) - (o.strings(i, 1) == "v2" ? 1.0 : 0.0);
            gradients(i, 0) = static_cast<float>(current(i, 0) - target0);
            gradients(i, 1) = static_cast<float>(current(i, 1) - target1);
        }
        model.step(o.numeric, o.strings, gradients);
    }
    return model;
}

} // namespace

TEMPLATE_TEST_CASE("threads predicting on one shared const ensemble at once get the single caller's predictions",
                   "[ensemble][predict][concurrency]", greedy_l2, oblivious_cosine) {
    const int n_threads = GENERATE(1, 2); // 2: each caller's predict also runs its own OpenMP team
    const TestType model = trained<TestType>(n_threads);
    REQUIRE(model.n_trees() == k_trees);
    gbrl::rng random(23);
    const observations o = make_observations(random, k_rows);
    const gbrl::code_matrix codes = model.categories().lookup(o.strings);
    const gbrl::tree_range first_half{0, k_trees / 2};

    // The references, from one caller before any other thread exists.
    const gbrl::row_matrix whole = model.predict(o.numeric, o.strings);
    const gbrl::row_matrix half = model.predict(o.numeric, codes, first_half);
    const gbrl::row_matrix one_row = model.predict(o.numeric.topRows(1), codes.topRows(1));
    REQUIRE(gbrl_test::n_different(whole, half) > 0); // the two ranges must be told apart

    // Each caller checks its own results and records how many differed; the main thread asserts.
    std::vector<int> mismatches(k_callers, 0);
    std::latch start(k_callers);
    std::vector<std::thread> callers;
    for (int caller = 0; caller < k_callers; ++caller) {
        callers.emplace_back([&, caller] {
            start.arrive_and_wait(); // all callers inside predict together, not one after another
            int& wrong = mismatches[static_cast<std::size_t>(caller)];
            for (int call = 0; call < k_calls_per_caller; ++call) {
                // Callers interleave the overloads, so different paths run on the ensemble at once.
                switch ((call + caller) % 3) {
                case 0:
                    wrong += model.predict(o.numeric, o.strings) == whole ? 0 : 1;
                    break;
                case 1:
                    wrong += model.predict(o.numeric, codes, first_half) == half ? 0 : 1;
                    break;
                default:
                    wrong += model.predict(o.numeric.topRows(1), codes.topRows(1)) == one_row ? 0 : 1;
                    wrong += model.predict(o.numeric, codes) == whole ? 0 : 1;
                }
            }
        });
    }
    for (std::thread& caller : callers) caller.join();
    INFO("n_threads = " << n_threads);
    for (int caller = 0; caller < k_callers; ++caller) CHECK(mismatches[static_cast<std::size_t>(caller)] == 0);
}
