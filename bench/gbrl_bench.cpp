// gbrl_bench: the benchmark sweep of gbrl, each figure next to XGBoost's on the same task and data
// where XGBoost has one (built with XGBoost found; see bench/CMakeLists.txt).
//
//   gbrl_bench [--filter SUBSTRING]... [--exclude SUBSTRING]... [--repetitions R] [--quick]
//              [--threads 1,2] [--list] --out results.json
//
// Cases (their names start with these; --list prints them all):
//   fit/           one ensemble::step on a batch, binning included      (cases_fit.hpp)
//   predict/       ensemble::predict over K trees                         (cases_predict.hpp)
//   cache_update/  ensemble::update after one new tree, 65,536 rows       (cases_cache.hpp)
//   ppo/           PPO on CartPole-v1 for 1M steps, a child process each  (cases_ppo.hpp)
//   limits/        read bandwidth, root-histogram update rate             (cases_limits.hpp)
//   categorical/   MiniGrid-shaped categorical fit, cache and predict     (cases_categorical.hpp)
//   shap/          path-dependent and interventional TreeSHAP             (cases_explain.hpp)

#include "cases_cache.hpp"
#include "cases_categorical.hpp"
#include "cases_explain.hpp"
#include "cases_fit.hpp"
#include "cases_limits.hpp"
#include "cases_ppo.hpp"
#include "cases_predict.hpp"
#include "harness.hpp"
#include "session.hpp"
#if defined(GBRL_BENCH_WITH_XGBOOST)
#include "xgboost_runner.hpp"
#endif

#include <gbrl/core/threading.hpp>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <system_error>
#include <vector>

#if !defined(GBRL_BENCH_SOURCE_DIR)
#define GBRL_BENCH_SOURCE_DIR "."
#endif

namespace {

using gbrl::bench::bench_options;

/// What each case's timed region holds, written into the results so that they explain themselves.
nlohmann::json case_descriptions() {
    return {
        {"fit",
         "gbrl: one ensemble.step(X, G) on the whole batch of N rows, G standard normal (N x D): checking X and G, "
         "binning the batch afresh (quantile thresholds of this batch, numeric bins, categorical candidates), the "
         "criterion's gradient preparation, histograms, split search, leaves, appending the tree. Consecutive steps "
         "of one ensemble. Categorical: 51 features of 20 categories, codes already in the ensemble's dictionary. "
         "XGBoost (hist, same depth, max_bin 256, lambda 0, min_child_weight 0, one-hot categorical splits): "
         "'first_round' = making the DMatrix from X, the booster and its parameters, and one XGBoosterBoostOneIter "
         "(which sketches quantiles and bins the matrix), then freeing both; 'later_round' = one more "
         "XGBoosterBoostOneIter on the same DMatrix (sketch and bins kept). XGBoost rounds take gbrl's D = 1 "
         "gradients and unit hessians. XGBoost has no gradient interface for multi-output trees of this kind, so "
         "only gbrl's greedy/l2/D1 case is the same task (single output, squared error, where the two methods "
         "coincide; they still differ in where the candidate thresholds lie); every other ratio is against "
         "XGBoost's single-output tree at the same N, features, depth and threads."},
        {"predict",
         "gbrl: ensemble.predict(X, {0, K}) on N rows of 8 numeric features: the bias rows, checking X, and K "
         "depth-4 trees for every row; the ensembles (cosine criterion) were grown once to the largest K by steps "
         "on 256 rows with 32 bins (bins do not enter prediction). XGBoost: XGBoosterPredictFromDense (in place, no "
         "DMatrix) with iteration_end = K on a "
         "booster of single-output depth-4 trees grown on the same 256 rows (max_bin 32). The gbrl/xgboost ratio of D1 "
         "cases "
         "compares single-output predictions; D3 (CartPole's shared actor-critic) against the same XGBoost figure."},
        {"cache_update",
         "gbrl: ensemble.update(cache) with exactly one tree appended since the last update, on a cache of 65,536 "
         "rows; the step that appends the tree (256 rows) runs before each timed call, untimed. No XGBoost "
         "counterpart (its prediction cache is internal to a training round)."},
        {"ppo",
         "gbrl: PPO on CartPole-v1 with on_policy_config's defaults (the paper's settings), one child process per "
         "run. wall_s: making the trainer and training; steps_per_s: steps over the training time; "
         "steps_per_s_last_tenth: over the last tenth of the steps; peak_rss_mib: the child's VmHWM (peak resident set "
         "since its exec; its ru_maxrss would "
         "include this process's peak, which Linux carries across exec). One run, "
         "not repeated."},
        {"limits",
         "read_bandwidth: one thread summing the 8-byte words of an array of `bytes` (512 MiB: main memory; 1 MiB: "
         "L2), gb_per_s = bytes / median. histogram_root: cpu::build_histogram of one node of all N samples (64 "
         "features, 256 quantile bins), ns_per_update = median / (N x 64)."},
        {"categorical",
         "gbrl on MiniGrid-shaped data: 51 categorical features (49 view cells of 5 to 20 codes, "
         "code 0 with probability 0.55 and code 1 with 0.30, the rest geometric; the direction, 4; the mission, 12), "
         "no numeric feature; a rollout of 4096 rows; oblivious cosine depth-4 trees, n_bins 250, "
         "max_categorical_candidates 0 (n_categorical x n_bins, the reference's). fit/step: ensemble.step(X, codes, "
         "G) on 512 rows, consecutive steps of one ensemble; fit/numeric_step: the same on 51 numeric features; "
         "fit/part/*: the parts of a D 8 step timed alone on the same batch; fit/what_if/flat_binning: not the "
         "library, the binning part with flat (feature, code) arrays, checked to give the library's bins; fit/phases: "
         "a copy of oblivious::grow "
         "with a clock around each phase, medians over 200 growths; fit_cache: ensemble.step(cache, rows, G) on "
         "512 rows of a 4096-row cache against a step on the same rows gathered before; cache_update: "
         "ensemble.update(cache) of 4096 rows after one step (untimed) on cache rows; predict: ensemble.predict on "
         "random depth-4 trees (categorical: code == category; numeric: x > threshold), 16 and 4096 rows; "
         "predict_scalar: detail::predict_scalar on the same forests. Categorical figures carry their ratio to the "
         "numeric counterpart timed round-robin with them."},
        {"shap",
         "gbrl: path_dependent: gbrl::path_dependent_shap(model, X, {0, K}) of N rows of 4 standard normal "
         "features through K depth-4 trees (cosine criterion, grown by steps on 256 rows with 32 bins), every output; "
         "interventional: gbrl::interventional_shap(model, X, background, {0, K}) against B background rows. Each is "
         "timed round-robin with model.predict(X, {0, K}) (predict_timing). bound_units: Algorithm 2's K x N x L x "
         "D^2 (L = 16 leaves, D = 4), or K x N x B x L for interventional SHAP; ns_per_bound_unit = median / "
         "bound_units."},
    };
}

nlohmann::json run_header(const bench_options& options) {
    nlohmann::json header = {
        {"benchmark", "gbrl_bench"},
        {"date_utc", gbrl::bench::utc_now()},
        {"machine", gbrl::bench::machine_info()},
        {"source", gbrl::bench::source_info(GBRL_BENCH_SOURCE_DIR)},
        {"settings",
         {{"repeat", options.repeat},
          {"threads", options.threads},
          {"quick", options.quick},
          {"filters", options.filters},
          {"excludes", options.excludes},
          {"ppo_steps", options.quick ? gbrl::bench::k_ppo_quick_steps : options.ppo_steps},
          {"openmp_threads_available", gbrl::resolve_threads(0)}}},
        {"descriptions", case_descriptions()},
    };
#if defined(GBRL_BENCH_WITH_XGBOOST)
    header["xgboost"] = {{"version", gbrl::bench::xgb::version()}};
#else
    header["xgboost"] = nullptr;
#endif
    return header;
}

std::filesystem::path this_program(const char* argv0) {
    std::error_code error;
    std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
    return error ? std::filesystem::absolute(argv0) : self;
}

int run(int argc, char** argv) {
    bench_options options;
    bool quick = false;
    std::string out;
    std::string ppo_child;
    CLI::App app{"gbrl_bench: gbrl's benchmark sweep, with XGBoost's figures on the same data where it has them"};
    app.add_option("--filter", options.filters, "Run only cases whose name contains this (repeatable: any of them)");
    app.add_option("--exclude", options.excludes, "Skip cases whose name contains this (repeatable)");
    auto* repetitions = app.add_option("--repetitions", options.repeat.repetitions, "Timed rounds per case")
                            ->check(CLI::PositiveNumber);
    app.add_flag("--quick", quick, "Smallest sizes, one repetition, a short PPO run: a smoke test");
    app.add_option("--threads", options.threads, "Thread counts to run every case with")
        ->delimiter(',')
        ->check(CLI::PositiveNumber);
    app.add_option("--budget", options.repeat.budget_seconds,
                   "Seconds a set of cases timed together should take; fewer rounds where they would take longer")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--ppo-steps", options.ppo_steps, "Environment steps of each PPO run")->check(CLI::PositiveNumber);
    app.add_flag("--list", options.list_only, "Print the names of the selected cases and run nothing");
    app.add_option("--out", out, "Where to write the results (JSON)");
    app.add_option("--ppo-child", ppo_child, "Internal: run one PPO layout and write its result to --out")->group("");
    options.repeat.min_sample_seconds = 0.02;
    options.repeat.budget_seconds = 60;
    CLI11_PARSE(app, argc, argv);
    options.out = out;

    if (!ppo_child.empty()) {
        gbrl::detail::require(!options.out.empty(), "--ppo-child needs --out");
        return gbrl::bench::run_ppo_child(ppo_child, options.threads.front(), options.ppo_steps, options.out);
    }
    if (options.out.empty() && !options.list_only) {
        std::fprintf(stderr, "gbrl_bench: --out results.json is required\n");
        return 2;
    }
    options.quick = quick;
    if (quick) {
        options.repeat.warmup = 0;
        options.repeat.min_sample_seconds = 0;
        if (repetitions->count() == 0) options.repeat.repetitions = 1;
    }
    options.self = this_program(argv[0]);

    gbrl::bench::session s(options, run_header(options));
    if (!options.list_only) {
        const nlohmann::json machine = gbrl::bench::machine_info();
        std::printf("gbrl_bench on %s (%d cores, %u hardware threads), load %s; XGBoost %s\n",
                    machine["cpu"].get<std::string>().c_str(), machine["cores"].get<int>(),
                    machine["hardware_threads"].get<unsigned>(),
                    machine["load_average_1min"].get<std::string>().c_str(),
#if defined(GBRL_BENCH_WITH_XGBOOST)
                    gbrl::bench::xgb::version().c_str()
#else
                    "not built in"
#endif
        );
        std::printf("times: median (min, max, interquartile range; samples x calls per sample); "
                    "ratios are gbrl / xgboost medians\n");
    }
    gbrl::bench::run_fit_cases(s);
    gbrl::bench::run_predict_cases(s);
    gbrl::bench::run_cache_cases(s);
    gbrl::bench::run_ppo_cases(s);
    gbrl::bench::run_limit_cases(s);
    gbrl::bench::run_categorical_cases(s);
    gbrl::bench::run_explain_cases(s);
    if (!options.list_only) {
        s.finish();
        std::printf("wrote %s\n", options.out.string().c_str());
    }
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    try {
        return run(argc, argv);
    } catch (const std::exception& failure) {
        std::fprintf(stderr, "gbrl_bench: %s\n", failure.what());
        return 1;
    }
}
