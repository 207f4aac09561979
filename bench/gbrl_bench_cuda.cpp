// gbrl_bench_cuda: the CUDA backend against the CPU backend on the same machine.
//
//   gbrl_bench_cuda --out cuda.json [--quick] [--only fit|predict|cache]
//
// Cases:
//   fit/     one ensemble.step(X, G) of oblivious<cosine> (quantile, 256 bins, depth 4), F = 64,
//            D = 3, N in {2048, 65536, 1048576}: cpu with every thread, cuda end to end (copying X
//            and G to the device included), cuda on rows of a prediction cache (the observations
//            already on the device, as in the trainers), and cuda's device time split into its
//            stages; greedy<l2> at N = 65536
//   predict/ K = 100,000 random depth-4 oblivious trees (D = 3) over N = 65,536 rows of 8 features:
//            cpu, cuda end to end (X up, predictions up and down), and cuda's kernel time alone
//   cache/   ensemble.update(cache) of one new tree on a cache of 65,536 rows
// Times are medians of repeated calls (wall clock; device events for the kernel-only figures).

#include <gbrl/backend/cuda.hpp>
#include <gbrl/gbrl.hpp>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace {

using gbrl::index_t;
using gbrl::row_matrix;
using clock_type = std::chrono::steady_clock;

row_matrix gaussian(gbrl::rng& random, index_t rows, index_t cols) {
    row_matrix x(rows, cols);
    for (index_t i = 0; i < rows; ++i)
        for (index_t f = 0; f < cols; ++f) {
            const double u1 = std::max(random.uniform(), 1e-12);
            x(i, f) = static_cast<float>(std::sqrt(-2 * std::log(u1)) * std::cos(6.283185307179586 * random.uniform()));
        }
    return x;
}

double seconds_since(clock_type::time_point start) {
    return std::chrono::duration<double>(clock_type::now() - start).count();
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

/// Median seconds of `repetitions` calls after `warmup` untimed ones.
double time_median(int warmup, int repetitions, const std::function<void()>& call) {
    for (int k = 0; k < warmup; ++k) call();
    std::vector<double> times;
    for (int k = 0; k < repetitions; ++k) {
        const auto start = clock_type::now();
        call();
        times.push_back(seconds_since(start));
    }
    return median(times);
}

gbrl::ensemble_settings fit_settings(int depth, int n_numeric) {
    gbrl::ensemble_settings s;
    s.n_outputs = 3;
    s.n_numeric = n_numeric;
    s.tree.max_depth = depth;
    s.tree.n_bins = 256;
    s.learning_rates = {{0, 3, {gbrl::schedule_kind::constant, 0.05}}};
    return s;
}

template <class Learner, class Backend>
using ensemble_of = gbrl::ensemble<Learner, gbrl::quantile, gbrl::mean_gradient, Backend>;

/// A random depth-4 oblivious forest of K trees over F features, D outputs.
/// Appends `count` random depth-4 oblivious trees to the forest.
void append_random_trees(gbrl::rng& random, gbrl::oblivious_forest& forest, index_t count) {
    const index_t n_numeric = forest.n_numeric();
    gbrl::oblivious_tree tree;
    for (index_t t = 0; t < count; ++t) {
        tree.levels.assign(4, {});
        for (auto& level : tree.levels) {
            level.feature = static_cast<std::int32_t>(random.uniform() * static_cast<double>(n_numeric));
            level.threshold = static_cast<float>(2 * random.uniform() - 1);
        }
        tree.leaf_values.resize(16 * static_cast<std::size_t>(forest.n_outputs()));
        for (float& v : tree.leaf_values) v = static_cast<float>(0.01 * (2 * random.uniform() - 1));
        forest.append(tree);
    }
}

gbrl::oblivious_forest random_forest(gbrl::rng& random, index_t n_trees, index_t n_numeric, index_t n_outputs) {
    gbrl::oblivious_forest forest(n_outputs, n_numeric);
    append_random_trees(random, forest, n_trees);
    return forest;
}

/// Device bytes a tree when the trees come a few at a time, as in training: 100 appended between
/// two predictions, so that the mirror grows by its reallocations rather than in one reservation.
double bytes_per_tree_grown(gbrl::rng& random, index_t n_trees, index_t n_numeric, index_t n_outputs) {
    gbrl::oblivious_forest forest(n_outputs, n_numeric);
    gbrl::cuda_detail::context context;
    const row_matrix x = row_matrix::Zero(1, n_numeric);
    std::vector<float> out(static_cast<std::size_t>(n_outputs));
    while (forest.n_trees() < n_trees) {
        append_random_trees(random, forest, std::min<index_t>(100, n_trees - forest.n_trees()));
        context.predict(forest, gbrl::feature_view::of(x), 0, forest.n_trees(), out.data());
    }
    return static_cast<double>(context.tree_bytes()) / static_cast<double>(n_trees);
}

} // namespace

int main(int argc, char** argv) {
    CLI::App app{"gbrl_bench_cuda: the cuda backend against the cpu backend"};
    std::string out = "cuda.json";
    bool quick = false;
    app.add_option("--out", out, "results (JSON)");
    bool profile = false;
    app.add_flag("--quick", quick, "small sizes, a smoke test");
    app.add_flag("--profile", profile,
                 "only grow a few trees (oblivious cosine, greedy l2; N = 65536 rows of a cache) for a profiler");
    std::string only;
    app.add_option("--only", only, "one group of cases: fit, predict or cache")
        ->check(CLI::IsMember({"fit", "predict", "cache"}));
    CLI11_PARSE(app, argc, argv);
    const auto wanted = [&](const char* group) { return only.empty() || only == group; };
    if (!gbrl::cuda_detail::device_available()) {
        std::fprintf(stderr, "gbrl_bench_cuda: %s\n", gbrl::cuda_detail::device_description().c_str());
        return 2;
    }
    if (profile) {
        gbrl::rng random(7);
        const index_t n = 65536;
        const row_matrix x = gaussian(random, n, 64);
        const row_matrix g = gaussian(random, n, 3);
        std::vector<std::int32_t> all_rows(static_cast<std::size_t>(n));
        for (std::size_t k = 0; k < all_rows.size(); ++k) all_rows[k] = static_cast<std::int32_t>(k);
        ensemble_of<gbrl::oblivious<gbrl::cosine>, gbrl::cuda> oblivious(fit_settings(4, 64));
        ensemble_of<gbrl::greedy<gbrl::l2>, gbrl::cuda> greedy(fit_settings(4, 64));
        const gbrl::prediction_cache oblivious_cache = oblivious.make_cache(x);
        const gbrl::prediction_cache greedy_cache = greedy.make_cache(x);
        for (int k = 0; k < 3; ++k) {
            oblivious.step(oblivious_cache, all_rows, g);
            greedy.step(greedy_cache, all_rows, g);
        }
        std::printf("grew %lld + %lld trees\n", static_cast<long long>(oblivious.n_trees()),
                    static_cast<long long>(greedy.n_trees()));
        return 0;
    }
    nlohmann::json results;
    results["device"] = gbrl::cuda_detail::device_description();
    results["cpu_threads"] = gbrl::resolve_threads(0);
    results["date_utc"] = [] {
        const std::time_t now = std::time(nullptr);
        char text[32];
        std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
        return std::string(text);
    }();
    std::printf("device: %s; cpu threads: %d\n", results["device"].get<std::string>().c_str(),
                gbrl::resolve_threads(0));
    gbrl::rng random(20240601);

    // --- fit ---
    const std::vector<index_t> sizes = quick ? std::vector<index_t>{2048} : std::vector<index_t>{2048, 65536, 1048576};
    const index_t F = 64;
    if (wanted("fit"))
        for (const index_t n : sizes) {
            const row_matrix x = gaussian(random, n, F);
            row_matrix g = gaussian(random, n, 3);
            const int reps = n >= 1048576 ? 5 : 15;
            using learner = gbrl::oblivious<gbrl::cosine>;
            ensemble_of<learner, gbrl::cpu> cpu(fit_settings(4, static_cast<int>(F)));
            ensemble_of<learner, gbrl::cuda> gpu(fit_settings(4, static_cast<int>(F)));
            const double cpu_s = time_median(1, reps, [&] { cpu.step(x, g); });
            const double gpu_s = time_median(2, reps, [&] { gpu.step(x, g); });
            // The trainers' flow: the batch is rows of a prediction cache, whose observations the cuda
            // backend keeps on the device (uploaded once, here by the warm-up call).
            std::vector<std::int32_t> all_rows(static_cast<std::size_t>(n));
            for (std::size_t k = 0; k < all_rows.size(); ++k) all_rows[k] = static_cast<std::int32_t>(k);
            const gbrl::prediction_cache cache = gpu.make_cache(x);
            const double gpu_cache_s = time_median(2, reps, [&] { gpu.step(cache, all_rows, g); });
            // The device stages, from the context's events.
            gbrl::cuda_detail::context context;
            gbrl::cuda_detail::growth_request request;
            row_matrix split = g;
            const std::vector<double> weights(static_cast<std::size_t>(F), 1.0);
            request.numeric = x.data();
            request.numeric_stride = F;
            request.rows = n;
            request.n_numeric = F;
            request.split_gradients = split.data();
            request.raw_gradients = g.data();
            request.raw_stride = 3;
            request.n_outputs = 3;
            request.feature_weights = weights.data();
            std::vector<double> upload, binning, growth, download, total;
            for (int k = 0; k < reps + 2; ++k) {
                const auto start = clock_type::now();
                (void)context.grow_oblivious(request);
                const double wall = seconds_since(start);
                if (k < 2) continue;
                const auto t = context.last_growth_timing();
                upload.push_back(t.upload_ms);
                binning.push_back(t.binning_ms);
                growth.push_back(t.growth_ms);
                download.push_back(t.download_ms);
                total.push_back(wall * 1e3);
            }
            nlohmann::json row = {
                {"case", "fit/oblivious_cosine/N" + std::to_string(n) + "/F64/D3/depth4"},
                {"rows", n},
                {"cpu_ms", cpu_s * 1e3},
                {"cuda_ms", gpu_s * 1e3},
                {"speedup", cpu_s / gpu_s},
                {"cuda_from_cache_rows_ms", gpu_cache_s * 1e3},
                {"speedup_from_cache_rows", cpu_s / gpu_cache_s},
                {"cuda_upload_ms", median(upload)},
                {"cuda_binning_ms", median(binning)},
                {"cuda_growth_ms", median(growth)},
                {"cuda_download_ms", median(download)},
                {"cuda_grow_wall_ms", median(total)},
                {"cuda_device_ms_without_upload", median(binning) + median(growth) + median(download)}};
            std::printf("%-44s cpu %9.3f ms  cuda %8.3f ms  x%6.1f  from cache rows %8.3f ms  x%6.1f | device: upload "
                        "%.3f bin %.3f grow %.3f down %.3f\n",
                        row["case"].get<std::string>().c_str(), cpu_s * 1e3, gpu_s * 1e3, cpu_s / gpu_s,
                        gpu_cache_s * 1e3, cpu_s / gpu_cache_s, median(upload), median(binning), median(growth),
                        median(download));
            results["fit"].push_back(row);
        }
    if (wanted("fit")) {
        const index_t n = quick ? 2048 : 65536;
        const row_matrix x = gaussian(random, n, F);
        const row_matrix g = gaussian(random, n, 3);
        using learner = gbrl::greedy<gbrl::l2>;
        ensemble_of<learner, gbrl::cpu> cpu(fit_settings(4, static_cast<int>(F)));
        ensemble_of<learner, gbrl::cuda> gpu(fit_settings(4, static_cast<int>(F)));
        const double cpu_s = time_median(1, 7, [&] { cpu.step(x, g); });
        const double gpu_s = time_median(1, 7, [&] { gpu.step(x, g); });
        std::vector<std::int32_t> all_rows(static_cast<std::size_t>(n));
        for (std::size_t k = 0; k < all_rows.size(); ++k) all_rows[k] = static_cast<std::int32_t>(k);
        const gbrl::prediction_cache cache = gpu.make_cache(x);
        const double gpu_cache_s = time_median(2, 7, [&] { gpu.step(cache, all_rows, g); });
        nlohmann::json row = {{"case", "fit/greedy_l2/N" + std::to_string(n) + "/F64/D3/depth4"},
                              {"rows", n},
                              {"cpu_ms", cpu_s * 1e3},
                              {"cuda_ms", gpu_s * 1e3},
                              {"speedup", cpu_s / gpu_s},
                              {"cuda_from_cache_rows_ms", gpu_cache_s * 1e3},
                              {"speedup_from_cache_rows", cpu_s / gpu_cache_s}};
        std::printf("%-44s cpu %9.3f ms  cuda %8.3f ms  x%6.1f  from cache rows %8.3f ms  x%6.1f\n",
                    row["case"].get<std::string>().c_str(), cpu_s * 1e3, gpu_s * 1e3, cpu_s / gpu_s, gpu_cache_s * 1e3,
                    cpu_s / gpu_cache_s);
        results["fit"].push_back(row);
    }

    // --- predict ---
    if (wanted("predict")) {
        const index_t K = quick ? 1000 : 100000;
        const index_t N = 65536;
        const index_t n_numeric = 8;
        gbrl::ensemble_settings s = fit_settings(4, static_cast<int>(n_numeric));
        const gbrl::oblivious_forest forest = random_forest(random, K, n_numeric, 3);
        using learner = gbrl::oblivious<gbrl::cosine>;
        ensemble_of<learner, gbrl::cpu> cpu(s, gbrl::output_vector::Zero(3), gbrl::category_dictionary(0), forest);
        ensemble_of<learner, gbrl::cuda> gpu(s, gbrl::output_vector::Zero(3), gbrl::category_dictionary(0), forest);
        const row_matrix x = gaussian(random, N, n_numeric);
        row_matrix cpu_out;
        row_matrix gpu_out;
        const double cpu_s = time_median(0, quick ? 1 : 2, [&] { cpu_out = cpu.predict(x); });
        const double gpu_s = time_median(1, 10, [&] { gpu_out = gpu.predict(x); });
        double diff = 0;
        double norm = 0;
        for (index_t k = 0; k < cpu_out.size(); ++k) {
            diff += std::pow(double(cpu_out.data()[k]) - gpu_out.data()[k], 2);
            norm += std::pow(double(cpu_out.data()[k]), 2);
        }
        gbrl::cuda_detail::context context;
        std::vector<double> kernel;
        std::vector<float> buffer(static_cast<std::size_t>(N * 3));
        const auto view = gbrl::feature_view::of(x);
        for (int k = 0; k < 12; ++k) {
            std::fill(buffer.begin(), buffer.end(), 0.0f);
            context.predict(forest, view, 0, K, buffer.data());
            if (k >= 2) kernel.push_back(context.last_predict_kernel_ms());
        }
        const double used_bytes = static_cast<double>(forest.conditions().size() * 8 + forest.leaf_values().size() * 4 +
                                                      2 * 4 * (forest.n_trees() + 1)) /
                                  static_cast<double>(K);
        nlohmann::json row = {
            {"case", "predict/oblivious/K" + std::to_string(K) + "/N65536/F8/D3/depth4"},
            {"trees", K},
            {"rows", N},
            {"cpu_ms", cpu_s * 1e3},
            {"cuda_ms", gpu_s * 1e3},
            {"cuda_kernel_ms", median(kernel)},
            {"speedup", cpu_s / gpu_s},
            {"relative_error", std::sqrt(diff / norm)},
            {"device_bytes_per_tree_used", used_bytes},
            {"device_bytes_per_tree_allocated", static_cast<double>(context.tree_bytes()) / static_cast<double>(K)},
            {"device_bytes_per_tree_allocated_grown", bytes_per_tree_grown(random, K, n_numeric, 3)}};
        std::printf("%-44s cpu %9.3f ms  cuda %8.3f ms (kernels %.3f ms)  x%6.1f  rel.err %.2e  %.1f B/tree used, "
                    "%.1f allocated (%.1f grown 100 trees at a time)\n",
                    row["case"].get<std::string>().c_str(), cpu_s * 1e3, gpu_s * 1e3, median(kernel), cpu_s / gpu_s,
                    std::sqrt(diff / norm), used_bytes, static_cast<double>(context.tree_bytes()) / double(K),
                    row["device_bytes_per_tree_allocated_grown"].get<double>());
        results["predict"].push_back(row);
    }

    // --- cache update of one tree ---
    if (wanted("cache")) {
        const index_t N = 65536;
        using learner = gbrl::oblivious<gbrl::cosine>;
        ensemble_of<learner, gbrl::cpu> cpu(fit_settings(4, 8));
        ensemble_of<learner, gbrl::cuda> gpu(fit_settings(4, 8));
        const row_matrix rollout = gaussian(random, N, 8);
        auto cpu_cache = cpu.make_cache(rollout);
        auto gpu_cache = gpu.make_cache(rollout);
        const row_matrix xs = gaussian(random, 256, 8);
        const row_matrix gs = gaussian(random, 256, 3);
        std::vector<double> cpu_t, gpu_t;
        for (int k = 0; k < 30; ++k) {
            cpu.step(xs, gs);
            gpu.step(xs, gs);
            auto start = clock_type::now();
            cpu.update(cpu_cache);
            cpu_t.push_back(seconds_since(start));
            start = clock_type::now();
            gpu.update(gpu_cache);
            gpu_t.push_back(seconds_since(start));
        }
        nlohmann::json row = {{"case", "cache_update/one_tree/N65536/F8/D3"},
                              {"cpu_ms", median(cpu_t) * 1e3},
                              {"cuda_ms", median(gpu_t) * 1e3},
                              {"bit_identical", gpu_cache.predictions() == gpu.predict(rollout)}};
        std::printf("%-44s cpu %9.3f ms  cuda %8.3f ms\n", row["case"].get<std::string>().c_str(), median(cpu_t) * 1e3,
                    median(gpu_t) * 1e3);
        results["cache_update"].push_back(row);
    }
    std::ofstream(out) << results.dump(2) << '\n';
    return 0;
}
