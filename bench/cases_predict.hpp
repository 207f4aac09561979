#pragma once
// Predict: what ensemble::predict(X, {0, K}) costs for the first K depth-4 trees of an ensemble on N
// rows of 8 numeric features (bias rows, checking X, then every tree for every row), timed together
// with XGBoost's in-place prediction of its first K rounds on the same rows.
//
// Each ensemble is grown once, to the largest K, by steps on a small batch (256 rows, fresh standard
// normal gradients per step, 32 bins), so that 100,000 trees take seconds rather than minutes: the
// split search of a step costs in proportion to the candidates, and prediction only compares
// thresholds, whatever number of bins they came from. K trees are then a range of the ensemble,
// which reads the same trees in the same order as an ensemble of K trees would.

#include "harness.hpp"
#include "session.hpp"
#include "synthetic_data.hpp"
#if defined(GBRL_BENCH_WITH_XGBOOST)
#include "xgboost_runner.hpp"
#endif

#include <gbrl/gbrl.hpp>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace gbrl::bench {

inline constexpr index_t k_predict_features = 8;
inline constexpr index_t k_predict_build_rows = 256;
inline constexpr int k_predict_depth = 4;
inline constexpr int k_predict_build_bins = 32;
inline constexpr std::uint64_t k_predict_seed = 20240602;
/// Growing XGBoost's booster is stopped before a K it would take longer than this to reach.
inline constexpr double k_xgboost_build_limit_seconds = 60;

inline std::string predict_name(const std::string& library, int outputs, index_t trees, index_t rows, int threads) {
    return "predict/" + library + "/D" + std::to_string(outputs) + "/K" + std::to_string(trees) + "/N" +
           std::to_string(rows) + "/t" + std::to_string(threads);
}

/// One grown ensemble behind a type-erased face, since greedy and oblivious ones differ in type.
struct predict_model {
    std::string learner;
    int outputs = 1;
    double build_seconds = 0;
    /// Replaces the ensemble by a copy that predicts with this many threads (the thread count is a
    /// setting fixed at construction, so a copy is made through the constructor that restores one).
    std::function<void(int)> use_threads;
    /// The timed call: predictions of the first K trees on X.
    std::function<std::function<void()>(const row_matrix&, index_t)> predict_call;

    [[nodiscard]] std::string name(index_t trees, index_t rows, int threads) const {
        return predict_name(learner, outputs, trees, rows, threads);
    }
};

/// \tparam Learner models tree_learner.
template <class Learner>
predict_model make_predict_model(int outputs, index_t trees, const row_matrix& build_rows, std::uint64_t seed) {
    using model_type = ensemble<Learner>;
    ensemble_settings settings;
    settings.n_outputs = outputs;
    settings.n_numeric = static_cast<int>(k_predict_features);
    settings.tree.max_depth = k_predict_depth;
    settings.tree.n_bins = k_predict_build_bins;
    settings.n_threads = 1;
    rng random(seed);
    const auto start = std::chrono::steady_clock::now();
    auto model = std::make_shared<std::shared_ptr<const model_type>>();
    {
        model_type grown(settings);
        for (index_t t = 0; t < trees; ++t) grown.step(build_rows, gaussian_matrix(build_rows.rows(), outputs, random));
        *model = std::make_shared<const model_type>(std::move(grown));
    }
    predict_model out;
    out.learner = std::string(Learner::name);
    out.outputs = outputs;
    out.build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    out.use_threads = [model](int threads) {
        const model_type& current = **model;
        ensemble_settings copy_settings = current.settings();
        copy_settings.n_threads = threads;
        *model =
            std::make_shared<const model_type>(copy_settings, current.bias(), current.categories(), current.forest());
    };
    out.predict_call = [model](const row_matrix& x, index_t k) {
        return std::function<void()>([current = *model, &x, k] { keep(current->predict(x, tree_range{0, k})(0, 0)); });
    };
    return out;
}

inline std::string xgboost_predict_name(index_t trees, index_t rows, int threads) {
    return predict_name("xgboost", 1, trees, rows, threads);
}

#if defined(GBRL_BENCH_WITH_XGBOOST)
/// XGBoost's booster for the predict cases: single-output depth-wise trees of depth 4, one per round,
/// grown by rounds on the same 256 rows with fresh standard normal gradients and unit hessians.
struct xgboost_predict_model {
    xgb::matrix train;
    xgb::booster booster;
    index_t rounds = 0;
    double build_seconds = 0;
    std::string stopped_because; ///< empty where every K was reached
};

inline void grow_xgboost_predict_model(xgboost_predict_model& out, const row_matrix& build_rows,
                                       const std::vector<index_t>& tree_counts, std::uint64_t seed) {
    xgb::make_matrix(build_rows, 1, out.train);
    xgb::hist_settings settings;
    settings.max_depth = k_predict_depth;
    settings.max_bin = k_predict_build_bins;
    settings.base_score = 0;
    settings.n_threads = 1;
    xgb::make_booster(out.train, settings, out.booster);
    rng random(seed);
    std::vector<float> gradients(static_cast<std::size_t>(build_rows.rows()));
    std::vector<float> hessians(gradients.size(), 1.0f);
    const auto start = std::chrono::steady_clock::now();
    const auto elapsed = [&] {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    for (const index_t target : tree_counts) {
        while (out.rounds < target) {
            for (float& g : gradients) g = static_cast<float>(rl::diag_gaussian::standard_normal(random));
            xgb::boost_one_iter(out.booster, out.train, gradients, hessians);
            ++out.rounds;
            // Past the first rounds, the rate so far says whether the target can be reached in time.
            if (out.rounds % 256 == 0) {
                const double projected = elapsed() / static_cast<double>(out.rounds) * static_cast<double>(target);
                if (projected > k_xgboost_build_limit_seconds) {
                    char text[200];
                    std::snprintf(text, sizeof text,
                                  "growing %lld rounds was projected to take %.0f s (> %.0f s); stopped at %lld rounds",
                                  static_cast<long long>(target), projected, k_xgboost_build_limit_seconds,
                                  static_cast<long long>(out.rounds));
                    out.stopped_because = text;
                    out.build_seconds = elapsed();
                    return;
                }
            }
        }
    }
    out.build_seconds = elapsed();
}
#endif

inline void run_predict_cases(session& s) {
    const bool quick = s.options().quick;
    const std::vector<index_t> tree_counts =
        quick ? std::vector<index_t>{1000} : std::vector<index_t>{1000, 10000, 100000};
    const std::vector<index_t> row_counts = quick ? std::vector<index_t>{16} : std::vector<index_t>{16, 2048, 65536};
    const std::vector<int>& thread_counts = s.options().threads;
    const index_t max_trees = tree_counts.back();

    struct model_spec {
        std::string learner;
        int outputs;
    };
    const std::vector<model_spec> specs = {{"greedy", 1}, {"greedy", 3}, {"oblivious", 1}, {"oblivious", 3}};
    const auto spec_name = [](const model_spec& spec, index_t k, index_t n, int t) {
        return predict_name(spec.learner, spec.outputs, k, n, t);
    };
    std::vector<bool> spec_needed(specs.size(), false);
    bool xgboost_selected = false;
    for (const int t : thread_counts)
        for (const index_t k : tree_counts)
            for (const index_t n : row_counts) {
                for (std::size_t m = 0; m < specs.size(); ++m)
                    if (s.selected(spec_name(specs[m], k, n, t))) spec_needed[m] = true;
                xgboost_selected = xgboost_selected || s.selected(xgboost_predict_name(k, n, t));
            }
    bool any_gbrl = false;
    for (const bool needed : spec_needed) any_gbrl = any_gbrl || needed;
    const bool with_xgboost = k_with_xgboost && (any_gbrl || xgboost_selected);
    if (!any_gbrl && !with_xgboost) return;

    if (s.listing()) {
        for (const int t : thread_counts)
            for (const index_t k : tree_counts)
                for (const index_t n : row_counts) {
                    bool any_here = false;
                    for (const model_spec& spec : specs)
                        if (s.selected(spec_name(spec, k, n, t))) {
                            s.list(spec_name(spec, k, n, t));
                            any_here = true;
                        }
                    const std::string name = xgboost_predict_name(k, n, t);
                    if (k_with_xgboost && (any_here || s.selected(name))) s.list(name, !s.selected(name));
                }
        return;
    }

    rng data_random(k_predict_seed);
    const row_matrix build_rows = gaussian_matrix(k_predict_build_rows, k_predict_features, data_random);
    std::map<index_t, row_matrix> inputs;
    for (const index_t n : row_counts) inputs[n] = gaussian_matrix(n, k_predict_features, data_random);

    s.section("predict: growing the ensembles (" + std::to_string(max_trees) + " trees each, untimed)");
    std::vector<predict_model> models;
    nlohmann::json build_notes = nlohmann::json::array();
    for (std::size_t m = 0; m < specs.size(); ++m) {
        if (!spec_needed[m]) continue;
        const std::uint64_t seed = k_predict_seed + 17 * (m + 1);
        if (specs[m].learner == "greedy")
            models.push_back(make_predict_model<greedy<cosine>>(specs[m].outputs, max_trees, build_rows, seed));
        else
            models.push_back(make_predict_model<oblivious<cosine>>(specs[m].outputs, max_trees, build_rows, seed));
        build_notes.push_back({{"learner", models.back().learner},
                               {"outputs", models.back().outputs},
                               {"trees", max_trees},
                               {"seconds", models.back().build_seconds}});
    }
    nlohmann::json predict_notes = {{"gbrl_models", build_notes}};
#if defined(GBRL_BENCH_WITH_XGBOOST)
    xgboost_predict_model theirs;
    if (with_xgboost) {
        grow_xgboost_predict_model(theirs, build_rows, tree_counts, k_predict_seed + 1);
        predict_notes["xgboost_model"] = {
            {"rounds", theirs.rounds}, {"seconds", theirs.build_seconds}, {"stopped_because", theirs.stopped_because}};
        if (!theirs.stopped_because.empty())
            s.section("predict: XGBoost's booster is short of the largest K: " + theirs.stopped_because);
    }
#endif
    s.note("predict_models", predict_notes);

    for (const int t : thread_counts) {
        for (predict_model& model : models) model.use_threads(t);
#if defined(GBRL_BENCH_WITH_XGBOOST)
        if (with_xgboost) xgb::set_threads(theirs.booster, t);
#endif
        for (const index_t k : tree_counts)
            for (const index_t n : row_counts) {
                const row_matrix& x = inputs.at(n);
                std::vector<const predict_model*> chosen;
                std::vector<timed_case> cases;
                for (const predict_model& model : models)
                    if (s.selected(model.name(k, n, t))) {
                        chosen.push_back(&model);
                        cases.push_back({model.predict_call(x, k), {}});
                    }
                // XGBoost runs where it is a ratio's baseline or was selected itself.
                const bool xgboost_wanted =
                    with_xgboost && (!chosen.empty() || s.selected(xgboost_predict_name(k, n, t)));
                bool xgboost_here = false;
#if defined(GBRL_BENCH_WITH_XGBOOST)
                xgboost_here = xgboost_wanted && theirs.rounds >= k;
                if (xgboost_here)
                    cases.push_back({[&theirs, &x, k] {
                                         keep(xgb::predict_in_place(theirs.booster, x.data(), x.rows(), x.cols(),
                                                                    static_cast<int>(k))[0]);
                                     },
                                     {}});
#endif
                if (chosen.empty() && !xgboost_wanted) continue;
                s.section("predict: K " + std::to_string(k) + " trees, N " + std::to_string(n) + " rows, " +
                          std::to_string(t) + " thread(s)");
                const std::vector<timing> timings =
                    cases.empty() ? std::vector<timing>{} : measure_cases(cases, s.options().repeat);
                const timing* xgboost_timing = xgboost_here ? &timings.back() : nullptr;
                const nlohmann::json common = {
                    {"case", "predict"},        {"trees", k},  {"rows", n}, {"features", k_predict_features},
                    {"depth", k_predict_depth}, {"threads", t}};
                for (std::size_t c = 0; c < chosen.size(); ++c) {
                    const std::string name = chosen[c]->name(k, n, t);
                    nlohmann::json entry = common;
                    entry.update({{"name", name},
                                  {"library", "gbrl"},
                                  {"learner", chosen[c]->learner},
                                  {"criterion", "cosine"},
                                  {"outputs", chosen[c]->outputs},
                                  {"timing", timings[c]}});
                    std::string line = timing_line(name, timings[c]);
                    if (xgboost_timing != nullptr) {
                        // Single-output depth-wise trees are XGBoost's kind; the rest are read against them.
                        const bool same_task = chosen[c]->learner == "greedy" && chosen[c]->outputs == 1;
                        const double ratio = timings[c].median / xgboost_timing->median;
                        entry["xgboost_ratio"] = ratio;
                        entry["same_task_as_xgboost"] = same_task;
                        char text[96];
                        std::snprintf(text, sizeof text, "  gbrl/xgboost %.2f%s", ratio,
                                      same_task ? ", same task" : ", vs its 1-output depth-wise trees");
                        line += text;
                    }
                    s.record(std::move(entry), line);
                }
                if (xgboost_wanted) {
                    const std::string name = xgboost_predict_name(k, n, t);
                    nlohmann::json entry = common;
                    entry.update({{"name", name}, {"library", "xgboost"}, {"outputs", 1}});
                    if (xgboost_timing != nullptr) {
                        entry["timing"] = *xgboost_timing;
                        s.record(std::move(entry), timing_line(name, *xgboost_timing));
                    } else {
                        entry["skipped"] = "the booster was not grown to K trees (see notes.predict_models)";
                        s.record(std::move(entry), name + "  skipped: the booster was not grown to K trees");
                    }
                }
            }
    }
}

} // namespace gbrl::bench
