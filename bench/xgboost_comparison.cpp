// Fits the same synthetic regression with gbrl's greedy L2 learner and with XGBoost's hist method,
// and reports both test RMSEs and both times per tree at 1 and 2 threads.
//
// With lambda = 0 and min_child_weight = 0, XGBoost's squared-error gain at a node is the reduction
// in squared error of fitting each side by its mean, which is what gbrl's L2 score maximises on the
// standardised gradients (standardising shifts and scales every gradient alike, so the best split
// stays the same), and both leaves are -eta * mean gradient. The two fits differ only where the
// candidate thresholds lie, so their test errors should agree closely.
//
//   gbrl_bench_xgboost [result.json] [repetitions]

#include "harness.hpp"
#include "xgboost_runner.hpp"

#include <gbrl/gbrl.hpp>

#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace xgb = gbrl::bench::xgb;

constexpr int k_trees = 200;
constexpr int k_max_depth = 4;
constexpr int k_bins = 256;
constexpr double k_learning_rate = 0.1;
constexpr gbrl::index_t k_train_rows = 20000;
constexpr gbrl::index_t k_test_rows = 10000;
constexpr gbrl::index_t k_features = 8;
constexpr double k_noise = 0.5;
constexpr std::uint64_t k_seed = 20240601;

struct data_set {
    gbrl::row_matrix features; ///< rows x k_features
    gbrl::row_matrix targets;  ///< rows x 1, with noise
    gbrl::row_matrix clean;    ///< rows x 1, the noise-free function
};

double standard_normal(gbrl::rng& random) {
    // Box-Muller; 1 - u keeps the logarithm's argument in (0, 1].
    const double u = 1.0 - random.uniform();
    const double v = random.uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * std::numbers::pi * v);
}

// Friedman's first function (Friedman, "Multivariate adaptive regression splines", 1991) on
// x ~ U[0, 1]^8: 10 sin(pi x0 x1) + 20 (x2 - 0.5)^2 + 10 x3 + 5 x4, so x5 .. x7 are pure noise
// features; it has an interaction, a curvature and linear terms, which depth-4 trees must
// approximate by steps, so threshold placement matters a little.
data_set make_data(gbrl::index_t rows, gbrl::rng& random) {
    data_set data{gbrl::row_matrix(rows, k_features), gbrl::row_matrix(rows, 1), gbrl::row_matrix(rows, 1)};
    for (gbrl::index_t i = 0; i < rows; ++i) {
        for (gbrl::index_t f = 0; f < k_features; ++f) data.features(i, f) = static_cast<float>(random.uniform());
        const auto x = [&](gbrl::index_t f) { return static_cast<double>(data.features(i, f)); };
        const double clean =
            10 * std::sin(std::numbers::pi * x(0) * x(1)) + 20 * (x(2) - 0.5) * (x(2) - 0.5) + 10 * x(3) + 5 * x(4);
        data.clean(i, 0) = static_cast<float>(clean);
        data.targets(i, 0) = static_cast<float>(clean + k_noise * standard_normal(random));
    }
    return data;
}

double rmse(const float* predictions, const gbrl::row_matrix& targets) {
    double squares = 0;
    for (gbrl::index_t i = 0; i < targets.rows(); ++i) {
        const double error = static_cast<double>(predictions[i]) - targets(i, 0);
        squares += error * error;
    }
    return std::sqrt(squares / static_cast<double>(targets.rows()));
}

// ---- gbrl --------------------------------------------------------------------------------------

using gbrl_model = gbrl::ensemble<gbrl::greedy<gbrl::l2>>;

gbrl_model fit_gbrl(const data_set& train, int n_threads) {
    gbrl::ensemble_settings settings;
    settings.n_outputs = 1;
    settings.n_numeric = static_cast<int>(k_features);
    settings.tree.max_depth = k_max_depth;
    settings.tree.n_bins = k_bins;
    settings.learning_rates = {{0, 1, {gbrl::schedule_kind::constant, k_learning_rate, k_learning_rate, 0}}};
    settings.n_threads = n_threads;
    gbrl_model model(settings);
    gbrl::fit_settings fit;
    fit.iterations = k_trees;
    gbrl::fit(model, train.features, train.targets, fit);
    return model;
}

// ---- XGBoost, through its C API (xgboost_runner.hpp) --------------------------------------------

// The training matrix is made inside the fit, because XGBoost caches its quantile sketch and bin
// indices in the DMatrix: reusing one matrix across repetitions would leave them out of every fit
// after the first. It lives as long as the booster that was created on it.
struct xgb_fit {
    xgb::matrix train;
    xgb::booster booster;
};

void fit_xgboost(const data_set& train, float base_score, int n_threads, xgb_fit& out) {
    xgb::make_matrix(train.features, n_threads, out.train);
    xgb::set_labels(out.train, train.targets);
    xgb::hist_settings settings;
    settings.max_depth = k_max_depth;
    settings.max_bin = k_bins;
    settings.eta = k_learning_rate;
    settings.base_score = base_score;
    settings.n_threads = n_threads;
    xgb::make_booster(out.train, settings, out.booster);
    for (int iteration = 0; iteration < k_trees; ++iteration) xgb::update_one_iter(out.booster, iteration, out.train);
}

// ---- the comparison ----------------------------------------------------------------------------

struct accuracy {
    double train_rmse = 0;
    double test_rmse = 0;
    double test_rmse_to_clean = 0; ///< against the noise-free function: the model's own error
};

nlohmann::json to_json(const accuracy& a) {
    return {{"train_rmse", a.train_rmse}, {"test_rmse", a.test_rmse}, {"test_rmse_to_clean", a.test_rmse_to_clean}};
}

accuracy gbrl_accuracy(const gbrl_model& model, const data_set& train, const data_set& test) {
    const gbrl::row_matrix on_train = model.predict(train.features);
    const gbrl::row_matrix on_test = model.predict(test.features);
    return {rmse(on_train.data(), train.targets), rmse(on_test.data(), test.targets), rmse(on_test.data(), test.clean)};
}

accuracy xgboost_accuracy(const xgb::booster& booster, const data_set& train, const data_set& test, int n_threads) {
    const std::vector<float> on_train = xgb::predict(booster, train.features, n_threads);
    const std::vector<float> on_test = xgb::predict(booster, test.features, n_threads);
    return {rmse(on_train.data(), train.targets), rmse(on_test.data(), test.targets), rmse(on_test.data(), test.clean)};
}

int run(int argc, char** argv) {
    const std::filesystem::path result_path = argc > 1 ? argv[1] : "bench_results/xgboost_comparison.json";
    gbrl::bench::repeat_settings repeat;
    if (argc > 2) repeat.repetitions = std::stoi(argv[2]);
    const std::vector<int> thread_counts = {1, 2};

    const nlohmann::json machine = gbrl::bench::machine_info(); // before any work of ours adds to the load
    gbrl::rng random(k_seed);
    const data_set train = make_data(k_train_rows, random);
    const data_set test = make_data(k_test_rows, random);
    // The value gbrl::fit gives the bias, handed to XGBoost as base_score, so both start equal.
    const float base_score = gbrl::multi_rmse::initial_bias(train.targets)[0];
    const std::string xgboost_version = xgb::version();

    std::printf("gbrl greedy<l2> vs XGBoost %s hist: %lld train rows, %lld test rows, %lld features, %d trees\n",
                xgboost_version.c_str(), static_cast<long long>(k_train_rows), static_cast<long long>(k_test_rows),
                static_cast<long long>(k_features), k_trees);
    std::printf("noise sd %.3f (the best possible test RMSE), target mean %.4f\n", k_noise,
                static_cast<double>(base_score));
    std::printf("%s, %u hardware threads, load average %s\n\n", machine["cpu"].get<std::string>().c_str(),
                machine["hardware_threads"].get<unsigned>(), machine["load_average_1min"].get<std::string>().c_str());

    // Accuracy, from one fit per library and thread count; both should be the same for any count.
    nlohmann::json accuracy_json = nlohmann::json::array();
    std::printf("%8s  %-8s  %10s  %10s  %14s\n", "threads", "library", "train RMSE", "test RMSE", "test vs clean");
    accuracy reference_gbrl, reference_xgboost;
    for (const int threads : thread_counts) {
        const accuracy ours = gbrl_accuracy(fit_gbrl(train, threads), train, test);
        xgb_fit theirs_fit;
        fit_xgboost(train, base_score, threads, theirs_fit);
        const accuracy theirs = xgboost_accuracy(theirs_fit.booster, train, test, threads);
        if (threads == thread_counts.front()) {
            reference_gbrl = ours;
            reference_xgboost = theirs;
        }
        for (const auto& [name, a] : {std::pair{"gbrl", ours}, std::pair{"xgboost", theirs}})
            std::printf("%8d  %-8s  %10.5f  %10.5f  %14.5f\n", threads, name, a.train_rmse, a.test_rmse,
                        a.test_rmse_to_clean);
        accuracy_json.push_back({{"threads", threads},
                                 {"gbrl", to_json(ours)},
                                 {"xgboost", to_json(theirs)},
                                 {"test_rmse_ratio", ours.test_rmse / theirs.test_rmse}});
    }
    const double rmse_ratio = reference_gbrl.test_rmse / reference_xgboost.test_rmse;
    const bool within_2_percent = std::abs(rmse_ratio - 1.0) <= 0.02;
    std::printf("\ntest RMSE ratio gbrl / xgboost = %.4f (%s 2%%)\n\n", rmse_ratio,
                within_2_percent ? "within" : "NOT within");

    // Time per tree: whole fits timed round-robin, so load from elsewhere hits every case alike.
    std::vector<std::function<void()>> cases;
    for (const int threads : thread_counts) {
        cases.emplace_back([&train, threads] { (void)fit_gbrl(train, threads); });
        cases.emplace_back([&train, base_score, threads] {
            xgb_fit discarded;
            fit_xgboost(train, base_score, threads, discarded);
        });
    }
    const std::vector<gbrl::bench::timing> timings = gbrl::bench::measure_interleaved(cases, repeat);

    nlohmann::json timing_json = nlohmann::json::array();
    std::printf("time per tree, median of %d fits of %d trees (min .. max) [interquartile range]\n", repeat.repetitions,
                k_trees);
    for (std::size_t t = 0; t < thread_counts.size(); ++t) {
        const gbrl::bench::timing& ours = timings[2 * t];
        const gbrl::bench::timing& theirs = timings[2 * t + 1];
        const auto per_tree_ms = [](double seconds) { return 1000.0 * seconds / k_trees; };
        for (const auto& [name, timed] : {std::pair{"gbrl", &ours}, std::pair{"xgboost", &theirs}})
            std::printf("%8d  %-8s  %8.3f ms  (%.3f .. %.3f) [%.3f]\n", thread_counts[t], name,
                        per_tree_ms(timed->median), per_tree_ms(timed->min), per_tree_ms(timed->max),
                        per_tree_ms(timed->iqr()));
        std::printf("%8d  ratio gbrl / xgboost = %.2f\n", thread_counts[t], ours.median / theirs.median);
        timing_json.push_back({{"threads", thread_counts[t]},
                               {"gbrl_fit", ours},
                               {"xgboost_fit", theirs},
                               {"gbrl_ms_per_tree", per_tree_ms(ours.median)},
                               {"xgboost_ms_per_tree", per_tree_ms(theirs.median)},
                               {"ratio_gbrl_over_xgboost", ours.median / theirs.median}});
    }

    const nlohmann::json result = {
        {"benchmark", "xgboost_comparison"},
        {"date_utc", gbrl::bench::utc_now()},
        {"machine", machine},
        {"load_average_1min_after", gbrl::bench::load_average()},
        {"xgboost_version", xgboost_version},
        {"data",
         {{"function", "friedman1"},
          {"train_rows", k_train_rows},
          {"test_rows", k_test_rows},
          {"features", k_features},
          {"noise_sd", k_noise},
          {"seed", k_seed}}},
        {"settings",
         {{"trees", k_trees},
          {"max_depth", k_max_depth},
          {"bins", k_bins},
          {"learning_rate", k_learning_rate},
          {"base_score", base_score},
          {"xgboost", "tree_method=hist lambda=0 min_child_weight=0 objective=reg:squarederror"},
          {"gbrl", "ensemble<greedy<l2>> (quantile thresholds, mean_gradient leaves), gbrl::fit full batch"}}},
        {"accuracy", accuracy_json},
        {"test_rmse_ratio", rmse_ratio},
        {"within_2_percent", within_2_percent},
        {"repeat", repeat},
        {"timing", timing_json},
        {"timing_covers",
         "gbrl: building the ensemble and gbrl::fit, which for a full-batch fit bins the numeric features once "
         "(quantile thresholds from each sorted column, then bin indices) and per tree computes gradients, "
         "standardises them, grows the tree, updates the training-set prediction cache and computes the training "
         "RMSE. XGBoost: creating the training DMatrix, "
         "setting labels and parameters, creating the booster and 200 XGBoosterUpdateOneIter calls (its quantile "
         "sketch and bin indices are built once, in the first iteration). Prediction on the test set is not timed."},
    };
    std::printf("load average after: %s\n", result["load_average_1min_after"].get<std::string>().c_str());
    gbrl::bench::write_json(result_path, result);
    std::printf("\nwrote %s\n", result_path.string().c_str());
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    try {
        return run(argc, argv);
    } catch (const std::exception& failure) {
        std::fprintf(stderr, "gbrl_bench_xgboost: %s\n", failure.what());
        return 1;
    }
}
