#pragma once
// Cache update: what ensemble::update(cache) costs when one tree was appended since the last
// update, on a cache of 65,536 rows; that is the per-step cost of keeping a rollout's predictions
// current. Before each timed update an untimed step adds the tree (depth 4, 3 outputs, fit on a
// batch of 256 of the same kind of rows). XGBoost keeps its prediction cache inside its training
// round and offers no separate call, so there is no ratio here.

#include "harness.hpp"
#include "session.hpp"
#include "synthetic_data.hpp"

#include <gbrl/gbrl.hpp>

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace gbrl::bench {

inline constexpr index_t k_cache_rows = 65536;
inline constexpr index_t k_cache_step_rows = 256;
inline constexpr int k_cache_outputs = 3;
inline constexpr int k_cache_depth = 4;
inline constexpr std::uint64_t k_cache_seed = 20240603;

inline std::string cache_name(const std::string& learner, index_t features, int threads) {
    return "cache_update/" + learner + "/N" + std::to_string(k_cache_rows) + "/F" + std::to_string(features) + "/D" +
           std::to_string(k_cache_outputs) + "/t" + std::to_string(threads);
}

/// \tparam Learner models tree_learner.
template <class Learner> timed_case cache_update_case(index_t features, int threads) {
    ensemble_settings settings;
    settings.n_outputs = k_cache_outputs;
    settings.n_numeric = static_cast<int>(features);
    settings.tree.max_depth = k_cache_depth;
    settings.tree.n_bins = 256;
    settings.n_threads = threads;
    struct state {
        ensemble<Learner> model;
        rng random;
        row_matrix step_rows;
        prediction_cache cache;
    };
    auto shared = std::make_shared<state>(state{ensemble<Learner>(settings), rng(k_cache_seed + features), {}, {}});
    shared->step_rows = gaussian_matrix(k_cache_step_rows, features, shared->random);
    shared->cache = shared->model.make_cache(gaussian_matrix(k_cache_rows, features, shared->random));
    return {[shared] { shared->model.update(shared->cache); },
            [shared] {
                shared->model.step(shared->step_rows,
                                   gaussian_matrix(k_cache_step_rows, k_cache_outputs, shared->random));
            }};
}

inline void run_cache_cases(session& s) {
    for (const int threads : s.options().threads)
        for (const index_t features : {index_t{4}, index_t{64}}) {
            const std::string greedy_name = cache_name("greedy", features, threads);
            const std::string oblivious_name = cache_name("oblivious", features, threads);
            const bool with_greedy = s.selected(greedy_name);
            const bool with_oblivious = s.selected(oblivious_name);
            if (!with_greedy && !with_oblivious) continue;
            if (s.listing()) {
                if (with_greedy) s.list(greedy_name);
                if (with_oblivious) s.list(oblivious_name);
                continue;
            }
            s.section("cache update: one new tree on " + std::to_string(k_cache_rows) + " rows, F " +
                      std::to_string(features) + ", " + std::to_string(threads) + " thread(s)");
            std::vector<timed_case> cases;
            std::vector<std::pair<std::string, std::string>> chosen; // (name, learner)
            if (with_greedy) {
                cases.push_back(cache_update_case<greedy<cosine>>(features, threads));
                chosen.emplace_back(greedy_name, "greedy");
            }
            if (with_oblivious) {
                cases.push_back(cache_update_case<oblivious<cosine>>(features, threads));
                chosen.emplace_back(oblivious_name, "oblivious");
            }
            const std::vector<timing> timings = measure_cases(cases, s.options().repeat);
            for (std::size_t c = 0; c < chosen.size(); ++c)
                s.record({{"name", chosen[c].first},
                          {"case", "cache_update"},
                          {"library", "gbrl"},
                          {"learner", chosen[c].second},
                          {"criterion", "cosine"},
                          {"rows", k_cache_rows},
                          {"features", features},
                          {"outputs", k_cache_outputs},
                          {"depth", k_cache_depth},
                          {"threads", threads},
                          {"new_trees_per_update", 1},
                          {"timing", timings[c]}},
                         timing_line(chosen[c].first, timings[c]));
        }
}

} // namespace gbrl::bench
