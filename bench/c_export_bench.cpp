// gbrl_bench_c_export: the standalone C export (include/gbrl/export/c_export.hpp) of a trained
// CartPole policy against the library's own predict, one observation at a time.
//
//   gbrl_bench_c_export --model RUN/checkpoint/model.cbor [--cc cc] [--cflags "-O2"]
//                       [--observations 1024] [--repetitions 15] --out results.json
//
// The model is a gbrl_train CartPole run's shared actor-critic ensemble (oblivious trees, cosine
// criterion: the quick start's). The program exports it in the float format, compiles the source with
// the system C compiler into a shared object and loads it, checks that it equals ensemble::predict bit
// for bit on every observation, and then times, round-robin in this process (medians over
// repetitions), each of these over the same observations, one call per observation:
//   c_export        the exported <prefix>_predict(observation, NULL, out)
//   scalar_walk     detail::predict_scalar on a one-row view: the library's sample-by-sample walk
//   predict_single  ensemble::predict on a 1 x 4 matrix: the public API for one sample (checks, the
//                   result's allocation, the vectorised predictor where the processor has AVX-512)
// and, for scale, predict_batch (one ensemble::predict of all the observations, per observation) and
// c_export_fixed (the fixed-point export on the observations converted beforehand).
// The observations are the states the library's policy visits (argmax actions) from seeded resets.

#include "harness.hpp"

#include <gbrl/backend/detail/vector_predict.hpp>
#include <gbrl/export/c_export.hpp>
#include <gbrl/gbrl.hpp>
#include <gbrl/rl/envs/cartpole.hpp>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <dlfcn.h> // for dlopen: the export is compiled at run time
#include <exception>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#if !defined(GBRL_BENCH_SOURCE_DIR)
#define GBRL_BENCH_SOURCE_DIR "."
#endif

namespace {

namespace fs = std::filesystem;
using gbrl::index_t;
using policy_ensemble = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;
using c_predict_fn = void (*)(const float*, const std::int32_t*, float*);
using c_fixed_predict_fn = void (*)(const std::int32_t*, const std::int32_t*, std::int64_t*);

constexpr const char* k_prefix = "bench_policy";
constexpr const char* k_fixed_prefix = "bench_policy_fixed";

/// Observations the policy itself visits: argmax actions from resets with seeds 0, 1, ... until
/// `count` are collected.
gbrl::row_matrix policy_observations(const policy_ensemble& model, index_t count) {
    gbrl::row_matrix out(count, 4);
    index_t filled = 0;
    for (std::uint64_t seed = 0; filled < count; ++seed) {
        gbrl::cartpole env;
        gbrl::cartpole::observation_type observation = env.reset(seed);
        for (index_t step = 0; step < gbrl::cartpole::k_max_episode_steps && filled < count; ++step) {
            for (int f = 0; f < 4; ++f) out(filled, f) = observation[static_cast<std::size_t>(f)];
            const gbrl::row_matrix theta = model.predict(out.row(filled));
            ++filled;
            const auto result = env.step(theta(0, 1) > theta(0, 0) ? 1 : 0);
            if (result.terminated) break;
            observation = result.observation;
        }
    }
    return out;
}

/// Bytes the library keeps per tree: the canonical arrays (conditions, leaf values, two offsets per
/// tree) and the vectorised predictor's packed copy.
nlohmann::json library_bytes(const policy_ensemble& model) {
    const gbrl::oblivious_forest& forest = model.forest();
    const std::size_t canonical = forest.conditions().size() * sizeof(gbrl::split_condition) +
                                  forest.leaf_values().size() * sizeof(float) +
                                  (forest.level_begin().size() + forest.leaf_begin().size()) * sizeof(index_t);
    const auto per_tree = [&](std::size_t bytes) {
        return static_cast<double>(bytes) / static_cast<double>(model.n_trees());
    };
    return {{"canonical_bytes", canonical},
            {"canonical_bytes_per_tree", per_tree(canonical)},
            {"packed_bytes", forest.packed().bytes()},
            {"packed_bytes_per_tree", per_tree(forest.packed().bytes())}};
}

int run(int argc, char** argv) {
    std::string model_path;
    std::string out_path;
    std::string cc = "cc";
    std::string cflags = "-O2";
    index_t n_observations = 1024;
    gbrl::bench::repeat_settings repeat;
    repeat.repetitions = 15;
    repeat.warmup = 1;
    CLI::App app{"gbrl_bench_c_export: the C export of a CartPole policy against the library's predict"};
    app.add_option("--model", model_path, "The policy: a gbrl_train CartPole run's checkpoint/model.cbor")->required();
    app.add_option("--out", out_path, "Where to write the results (JSON)")->required();
    app.add_option("--cc", cc, "The C compiler");
    app.add_option("--cflags", cflags, "Optimisation flags for the export (with -std=c99 -fPIC -shared)");
    app.add_option("--observations", n_observations, "Observations per timed call")->check(CLI::PositiveNumber);
    app.add_option("--repetitions", repeat.repetitions, "Timed rounds")->check(CLI::PositiveNumber);
    CLI11_PARSE(app, argc, argv);

    const policy_ensemble model = gbrl::load<policy_ensemble>(model_path);
    gbrl::detail::require(model.settings().n_numeric == 4 && model.settings().n_categorical == 0 &&
                              model.n_outputs() >= 2 && model.n_outputs() <= 8,
                          "--model: expected a CartPole policy (4 numeric features, at least 2 outputs)");
    const gbrl::row_matrix observations = policy_observations(model, n_observations);

    // Export, compile, load: the float format, and the fixed-point one for comparison.
    const fs::path folder = fs::temp_directory_path() / "gbrl_bench_c_export";
    fs::remove_all(folder);
    std::vector<void*> handles;
    const auto build = [&](gbrl::c_number_format format, const std::string& prefix, gbrl::c_export_files& files,
                           std::string& command, double& seconds) {
        gbrl::c_export_settings settings;
        settings.prefix = prefix;
        settings.format = format;
        files = gbrl::export_c(model, settings);
        gbrl::write_c_export(files, folder);
        const fs::path library = folder / ("lib" + prefix + ".so");
        command = cc + " -std=c99 -Wall -Wextra -Werror -pedantic " + cflags + " -fPIC -shared -o '" +
                  library.string() + "' '" + (folder / files.source_name).string() + "'";
        std::printf("compiling: %s\n", command.c_str());
        seconds = gbrl::bench::seconds_of(
            [&] { gbrl::detail::require(std::system(command.c_str()) == 0, "the C compiler failed: ", command); });
        void* handle = dlopen(library.c_str(), RTLD_NOW | RTLD_LOCAL);
        gbrl::detail::require(handle != nullptr, "dlopen: ", dlerror());
        handles.push_back(handle);
        void* symbol = dlsym(handle, (prefix + "_predict").c_str());
        gbrl::detail::require(symbol != nullptr, "dlsym: ", dlerror());
        return std::pair{symbol, library};
    };
    gbrl::c_export_files files;
    gbrl::c_export_files fixed_files;
    std::string compile;
    std::string fixed_compile;
    double compile_seconds = 0;
    double fixed_compile_seconds = 0;
    const auto [float_symbol, library] =
        build(gbrl::c_number_format::float32, k_prefix, files, compile, compile_seconds);
    const auto [fixed_symbol, fixed_library] =
        build(gbrl::c_number_format::fixed_point, k_fixed_prefix, fixed_files, fixed_compile, fixed_compile_seconds);
    const auto c_predict = reinterpret_cast<c_predict_fn>(float_symbol);
    const auto c_predict_fixed = reinterpret_cast<c_fixed_predict_fn>(fixed_symbol);

    // Bit for bit, before anything is timed.
    const index_t n_outputs = model.n_outputs();
    const gbrl::row_matrix expected = model.predict(observations);
    gbrl::row_matrix c_out(observations.rows(), n_outputs);
    for (index_t i = 0; i < observations.rows(); ++i)
        c_predict(observations.row(i).data(), nullptr, c_out.row(i).data());
    index_t different = 0;
    for (index_t k = 0; k < expected.size(); ++k)
        different +=
            std::bit_cast<std::uint32_t>(expected.data()[k]) == std::bit_cast<std::uint32_t>(c_out.data()[k]) ? 0 : 1;
    gbrl::detail::require(different == 0, different, " of ", expected.size(),
                          " exported outputs differ from ensemble::predict");

    // The fixed-point outputs of the converted observations, within the stated bound of the float ones
    // (which see the same x' here: the observations' own scaled values).
    std::vector<std::int32_t> fixed_observations(static_cast<std::size_t>(observations.size()));
    for (index_t i = 0; i < observations.rows(); ++i)
        for (index_t f = 0; f < 4; ++f)
            fixed_observations[static_cast<std::size_t>(i * 4 + f)] =
                gbrl::to_fixed_input(observations(i, f), fixed_files.input_fraction_bits[static_cast<std::size_t>(f)]);
    double worst_fixed_error = 0; // against ensemble::predict
    double worst_exact_error = 0; // against the exact sum of the float leaves (the bound's reference)
    {
        gbrl::row_matrix x_prime(observations.rows(), 4);
        for (index_t i = 0; i < observations.rows(); ++i)
            for (index_t f = 0; f < 4; ++f)
                x_prime(i, f) = gbrl::fixed_input_value(fixed_observations[static_cast<std::size_t>(i * 4 + f)],
                                                        fixed_files.input_fraction_bits[static_cast<std::size_t>(f)]);
        const gbrl::row_matrix reference = model.predict(x_prime);
        std::vector<std::int64_t> sums(static_cast<std::size_t>(n_outputs));
        for (index_t i = 0; i < observations.rows(); ++i) {
            c_predict_fixed(fixed_observations.data() + i * 4, nullptr, sums.data());
            for (index_t d = 0; d < n_outputs; ++d) {
                long double exact = model.bias()[d];
                for (index_t t = 0; t < model.n_trees(); ++t)
                    exact += model.forest().leaf(t, x_prime.row(i).data(), nullptr)[d];
                worst_exact_error = std::max(worst_exact_error,
                                             static_cast<double>(std::fabs(
                                                 std::ldexp(static_cast<long double>(sums[static_cast<std::size_t>(d)]),
                                                            -fixed_files.output_fraction_bits) -
                                                 exact)));
                worst_fixed_error = std::max(
                    worst_fixed_error, std::fabs(std::ldexp(static_cast<double>(sums[static_cast<std::size_t>(d)]),
                                                            -fixed_files.output_fraction_bits) -
                                                 static_cast<double>(reference(i, d))));
            }
        }
    }
    const double fixed_bound = gbrl::fixed_output_error_bound(model.n_trees(), fixed_files.output_fraction_bits);

    const index_t n_trees = model.n_trees();
    gbrl::row_matrix scratch(1, n_outputs);
    std::vector<float> out(static_cast<std::size_t>(n_outputs));
    const std::vector<std::function<void()>> calls = {
        [&] {
            for (index_t i = 0; i < observations.rows(); ++i)
                c_predict(observations.row(i).data(), nullptr, out.data());
            gbrl::bench::keep(out[0]);
        },
        [&] {
            for (index_t i = 0; i < observations.rows(); ++i) {
                const auto view = gbrl::feature_view::of(observations.middleRows(i, 1));
                for (index_t d = 0; d < n_outputs; ++d) scratch(0, d) = model.bias()[d];
                gbrl::detail::predict_scalar(model.forest(), view, 0, n_trees, scratch.data(), 1);
            }
            gbrl::bench::keep(scratch(0, 0));
        },
        [&] {
            for (index_t i = 0; i < observations.rows(); ++i)
                gbrl::bench::keep(model.predict(observations.row(i))(0, 0));
        },
        [&] { gbrl::bench::keep(model.predict(observations)(0, 0)); },
        [&] {
            std::int64_t sums[8];
            for (index_t i = 0; i < observations.rows(); ++i)
                c_predict_fixed(fixed_observations.data() + i * 4, nullptr, sums);
            gbrl::bench::keep(static_cast<float>(sums[0]));
        },
    };
    const std::vector<std::string> names = {"c_export", "scalar_walk", "predict_single", "predict_batch",
                                            "c_export_fixed"};
    const std::string load_before = gbrl::bench::load_average();
    const std::vector<gbrl::bench::timing> timings = gbrl::bench::measure_interleaved(calls, repeat);

    nlohmann::json cases = nlohmann::json::object();
    const auto ns_per_inference = [&](const gbrl::bench::timing& t) {
        return t.median / static_cast<double>(observations.rows()) * 1e9;
    };
    for (std::size_t c = 0; c < calls.size(); ++c) {
        cases[names[c]] = {{"timing", timings[c]}, {"ns_per_inference", ns_per_inference(timings[c])}};
        std::printf("%-15s %10.0f ns per inference (median of %zu rounds of %lld observations; IQR %.1f%%)\n",
                    names[c].c_str(), ns_per_inference(timings[c]), timings[c].seconds.size(),
                    static_cast<long long>(observations.rows()), 100 * timings[c].iqr() / timings[c].median);
    }
    const double vs_scalar = timings[0].median / timings[1].median;
    const double vs_single = timings[0].median / timings[2].median;
    const double c_bytes_per_tree = static_cast<double>(files.table_bytes) / static_cast<double>(n_trees);
    std::printf("fixed point: L %d, largest error %.3g against the exact sum of the float leaves (stated bound "
                "%.3g), %.3g against predict (which rounds its float sum)\n",
                fixed_files.output_fraction_bits, worst_exact_error, fixed_bound, worst_fixed_error);
    gbrl::detail::require(worst_exact_error <= fixed_bound, "the fixed-point export exceeds its stated bound");
    std::printf("c_export / scalar_walk %.3f, c_export / predict_single %.3f\n", vs_scalar, vs_single);
    std::printf("%lld trees; C tables %zu bytes (%.1f per tree), shared object %lld bytes, source %zu bytes, "
                "compiled in %.1f s\n",
                static_cast<long long>(n_trees), files.table_bytes, c_bytes_per_tree,
                static_cast<long long>(fs::file_size(library)), files.source.size(), compile_seconds);

    const nlohmann::json result = {
        {"benchmark", "gbrl_bench_c_export"},
        {"date_utc", gbrl::bench::utc_now()},
        {"machine", gbrl::bench::machine_info()},
        {"load_average_before", load_before},
        {"source", gbrl::bench::source_info(GBRL_BENCH_SOURCE_DIR)},
        {"model", model_path},
        {"n_trees", n_trees},
        {"n_outputs", n_outputs},
        {"observations", observations.rows()},
        {"repeat", repeat},
        {"compile_command", compile},
        {"compile_seconds", compile_seconds},
        {"fixed_point",
         {{"compile_command", fixed_compile},
          {"compile_seconds", fixed_compile_seconds},
          {"output_fraction_bits", fixed_files.output_fraction_bits},
          {"input_fraction_bits", fixed_files.input_fraction_bits},
          {"stated_bound", fixed_bound},
          {"largest_error_against_predict", worst_fixed_error},
          {"largest_error_against_exact_sum", worst_exact_error},
          {"table_bytes", fixed_files.table_bytes}}},
        {"bit_identical_outputs", expected.size()},
        {"cases", cases},
        {"ratios", {{"c_export_over_scalar_walk", vs_scalar}, {"c_export_over_predict_single", vs_single}}},
        {"bytes",
         {{"c_tables", files.table_bytes},
          {"c_tables_per_tree", c_bytes_per_tree},
          {"c_shared_object", fs::file_size(library)},
          {"c_source", files.source.size()},
          {"library", library_bytes(model)}}},
    };
    gbrl::bench::write_json(out_path, result);
    std::printf("wrote %s\n", out_path.c_str());
    for (void* handle : handles) dlclose(handle);
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    try {
        return run(argc, argv);
    } catch (const std::exception& failure) {
        std::fprintf(stderr, "gbrl_bench_c_export: %s\n", failure.what());
        return 1;
    }
}
