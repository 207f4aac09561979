// The standalone C export. Cases that need no C compiler run with the others; the
// ones that compile the export with the system C compiler are hidden ([.]) and run as their own CTest
// entry (export.c_compiled in tests/CMakeLists.txt), which ends the process with 77, reported as
// skipped, where no C compiler is found.

#include "support/temporary_folder.hpp"
#include "support/test_support.hpp"

#include <catch2/catch.hpp>
#include <gbrl/backend/detail/vector_predict.hpp>
#include <gbrl/export/c_export.hpp>
#include <gbrl/gbrl.hpp>
#include <gbrl/rl/actor_critic.hpp>
#include <gbrl/rl/distributions/categorical.hpp>
#include <gbrl/rl/distributions/diag_gaussian.hpp>
#include <gbrl/rl/envs/cartpole.hpp>
#include <gbrl/rl/envs/time_limit.hpp>
#include <gbrl/rl/losses/ppo.hpp>
#include <gbrl/rl/trainers/from_config.hpp>
#include <gbrl/rl/trainers/on_policy_trainer.hpp>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using gbrl::index_t;

constexpr int k_skip_return_code = 77;
constexpr const char* k_prefix = "test_model";
const std::string k_c_flags = "-std=c99 -Wall -Wextra -Werror -pedantic";
/// Further warnings the export's own source must pass: what a firmware build might turn on.
const std::string k_strict_flags = " -Wconversion -Wsign-conversion -Wshadow -Wstrict-prototypes -Wmissing-prototypes";

// ---------------------------------------------------------------------------------------------------
// Finding and running the C compiler.

/// The C compiler: $CC where set, else the first of cc, gcc, clang on PATH; empty where none is found.
std::string find_c_compiler() {
    if (const char* cc = std::getenv("CC"); cc != nullptr && *cc != '\0') return cc;
    const char* path = std::getenv("PATH");
    std::stringstream folders(path != nullptr ? path : "");
    std::vector<std::string> dirs;
    for (std::string dir; std::getline(folders, dir, ':');) dirs.push_back(dir);
    for (const char* name : {"cc", "gcc", "clang"})
        for (const std::string& dir : dirs)
            if (!dir.empty() && fs::exists(fs::path(dir) / name)) return (fs::path(dir) / name).string();
    return {};
}

/// The compiler, or the end of the process with the skip code and a message saying why.
std::string require_c_compiler() {
    const std::string cc = find_c_compiler();
    if (cc.empty()) {
        std::cerr << "SKIPPED: no C compiler found ($CC unset, no cc, gcc or clang on PATH); the C export's "
                     "compiled tests need one\n";
        std::exit(k_skip_return_code);
    }
    return cc;
}

/// clang where it is on PATH and is not already the compiler in use; empty otherwise.
std::string second_compiler(const std::string& first) {
    const char* path = std::getenv("PATH");
    std::stringstream folders(path != nullptr ? path : "");
    for (std::string dir; std::getline(folders, dir, ':');)
        if (!dir.empty() && fs::exists(fs::path(dir) / "clang") && first.find("clang") == std::string::npos)
            return (fs::path(dir) / "clang").string();
    return {};
}

std::string read_text(const fs::path& path) {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

void write_text(const fs::path& path, const std::string& text) {
    std::ofstream out(path);
    out << text;
}

/// Runs a shell command; returns its exit status, with its output in `log` (stdout and stderr).
int shell(const std::string& command, std::string& log, const fs::path& log_file) {
    const int status = std::system((command + " > '" + log_file.string() + "' 2>&1").c_str());
    log = read_text(log_file);
    return status;
}

/// <this process's own temporary folder>/<name>, empty; all of them removed when the tests exit.
fs::path fresh_folder(const std::string& name) {
    static const gbrl_test::temporary_folder root("gbrl_c_export");
    const fs::path folder = root / name;
    fs::remove_all(folder);
    fs::create_directories(folder);
    return folder;
}

/// Compiles sources into `program`; REQUIREs success, showing the compiler's messages otherwise.
void compile(const std::string& cc, const std::string& flags, const std::vector<fs::path>& sources,
             const fs::path& program, const std::string& libraries = "") {
    std::string command = cc + " " + flags;
    for (const fs::path& source : sources) command += " '" + source.string() + "'";
    command += " -o '" + program.string() + "' " + libraries;
    std::string log;
    const int status = shell(command, log, program.string() + ".log");
    INFO(command << "\n" << log);
    REQUIRE(status == 0);
}

/// Runs program < input > output; REQUIREs success; returns the output.
std::string run_program(const fs::path& program, const std::string& arguments, const std::string& input) {
    const fs::path in = program.string() + ".in";
    const fs::path out = program.string() + ".out";
    write_text(in, input);
    const std::string command =
        "'" + program.string() + "' " + arguments + " < '" + in.string() + "' > '" + out.string() + "'";
    const int status = std::system(command.c_str());
    INFO(command);
    REQUIRE(status == 0);
    return read_text(out);
}

std::string hex(float value) {
    char text[48];
    std::snprintf(text, sizeof text, "%a", static_cast<double>(value));
    return text;
}

// ---------------------------------------------------------------------------------------------------
// Random models and inputs.

struct model_shape {
    int n_numeric = 3;
    int n_categorical = 0;
    int n_outputs = 2;
    int depth = 3;
    int n_trees = 20;
};

const std::vector<std::string> k_odd_categories = {
    "red", "green", "with \"quotes\" */ and ?\?=", "tab\there", "caf\xc3\xa9", "v5", "v6"};

/// A model fitted through the public API: steps on random observations (numeric standard-ish normal,
/// categorical strings drawn from a small vocabulary) with fresh random gradients, and a random bias.
template <class Learner> gbrl::ensemble<Learner> random_model(const model_shape& shape, std::uint64_t seed) {
    gbrl::ensemble_settings settings;
    settings.n_outputs = shape.n_outputs;
    settings.n_numeric = shape.n_numeric;
    settings.n_categorical = shape.n_categorical;
    settings.tree.max_depth = shape.depth;
    settings.tree.n_bins = 16;
    settings.tree.min_data_in_leaf = 8; // uneven greedy trees: some branches stop early
    settings.n_threads = 1;
    gbrl::ensemble<Learner> model(settings);
    gbrl::rng random(seed);
    const index_t rows = 120;
    gbrl::row_matrix numeric(rows, shape.n_numeric);
    gbrl::string_matrix strings(rows, shape.n_categorical);
    for (index_t i = 0; i < rows; ++i) {
        for (int f = 0; f < shape.n_numeric; ++f)
            numeric(i, f) = static_cast<float>(4 * random.uniform() - 2) * static_cast<float>(f + 1);
        for (int c = 0; c < shape.n_categorical; ++c)
            strings(i, c) = k_odd_categories[static_cast<std::size_t>(random() % (4 + c))];
    }
    for (int t = 0; t < shape.n_trees; ++t) {
        gbrl::row_matrix gradients(rows, shape.n_outputs);
        for (index_t k = 0; k < gradients.size(); ++k)
            gradients.data()[k] = static_cast<float>(gbrl::rl::diag_gaussian::standard_normal(random));
        // Gradients that follow the features give real splits; the noise varies them.
        for (index_t i = 0; i < rows; ++i) gradients(i, 0) += 2 * (shape.n_numeric > 0 ? numeric(i, 0) : 0.0f);
        if (shape.n_categorical > 0)
            model.step(numeric, strings, gradients);
        else
            model.step(numeric, gradients);
    }
    gbrl::output_vector bias(shape.n_outputs);
    for (int d = 0; d < shape.n_outputs; ++d) bias[d] = static_cast<float>(random.uniform() - 0.5);
    model.set_bias(bias);
    return model;
}

/// Every numeric split of the forest as (feature, threshold).
template <class Forest> std::vector<gbrl::split_condition> numeric_splits(const Forest& forest, int n_numeric) {
    std::vector<gbrl::split_condition> out;
    for (const gbrl::split_condition& c : gbrl_test::all_conditions(forest))
        if (c.feature < n_numeric) out.push_back(c);
    return out;
}

struct inputs {
    gbrl::row_matrix numeric;
    gbrl::code_matrix codes;
};

/// Random rows, and rows whose numeric values sit on, just below and just above every threshold.
template <class Model> inputs random_inputs(const Model& model, std::uint64_t seed, index_t random_rows) {
    const auto& s = model.settings();
    const std::vector<gbrl::split_condition> splits = numeric_splits(model.forest(), s.n_numeric);
    const index_t rows = random_rows + 3 * static_cast<index_t>(splits.size());
    inputs in{gbrl::row_matrix(rows, s.n_numeric), gbrl::code_matrix(rows, s.n_categorical)};
    gbrl::rng random(seed);
    for (index_t i = 0; i < rows; ++i) {
        for (int f = 0; f < s.n_numeric; ++f)
            in.numeric(i, f) = static_cast<float>(6 * random.uniform() - 3) * static_cast<float>(f + 1);
        for (int c = 0; c < s.n_categorical; ++c)
            in.codes(i, c) = static_cast<std::int32_t>(random() % (model.categories().size(c) + 1)) - 1;
    }
    for (std::size_t k = 0; k < splits.size(); ++k) {
        const float t = splits[k].threshold;
        const index_t row = random_rows + 3 * static_cast<index_t>(k);
        in.numeric(row, splits[k].feature) = t;
        in.numeric(row + 1, splits[k].feature) = std::nextafter(t, -std::numeric_limits<float>::infinity());
        in.numeric(row + 2, splits[k].feature) = std::nextafter(t, std::numeric_limits<float>::infinity());
    }
    return in;
}

/// The input file of the drivers: the row count, then per row its numeric values and its codes.
template <class Numeric> std::string driver_input(const inputs& in, Numeric numeric_text) {
    std::string text = std::to_string(in.numeric.rows()) + "\n";
    for (index_t i = 0; i < in.numeric.rows(); ++i) {
        for (index_t f = 0; f < in.numeric.cols(); ++f) text += numeric_text(i, f) + " ";
        for (index_t c = 0; c < in.codes.cols(); ++c) text += std::to_string(in.codes(i, c)) + " ";
        text += "\n";
    }
    return text;
}

/// A C program that reads driver_input and prints each row's outputs, as hex floats (float format)
/// or decimal int64 (fixed point). "to_fixed" mode reads (feature, hex float) pairs and prints q.
std::string driver_source(bool fixed) {
    std::string source = R"(#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include "test_model.h"

static int read_int(long* value) { return scanf("%ld", value) == 1; }

int main(int argc, char** argv) {
    long rows, value;
    int f, c, d;
    char text[64];
    NUMERIC_TYPE numeric[TEST_MODEL_N_NUMERIC + 1];
    int32_t codes[TEST_MODEL_N_CATEGORICAL + 1];
    OUTPUT_TYPE out[TEST_MODEL_N_OUTPUTS];
    (void)text;
    (void)argv;
    if (argc > 1) return TO_FIXED_MODE;
    if (!read_int(&rows)) return 1;
    while (rows-- > 0) {
        for (f = 0; f < TEST_MODEL_N_NUMERIC; ++f) {
            READ_NUMERIC
        }
        for (c = 0; c < TEST_MODEL_N_CATEGORICAL; ++c) {
            if (!read_int(&value)) return 1;
            codes[c] = (int32_t)value;
        }
        test_model_predict(numeric, TEST_MODEL_N_CATEGORICAL > 0 ? codes : NULL, out);
        for (d = 0; d < TEST_MODEL_N_OUTPUTS; ++d) PRINT_OUTPUT
        printf("\n");
    }
    return 0;
}
)";
    const auto replace = [&](const std::string& from, const std::string& to) {
        source.replace(source.find(from), from.size(), to);
    };
    if (fixed) {
        replace("NUMERIC_TYPE", "int32_t");
        replace("OUTPUT_TYPE", "int64_t");
        replace("READ_NUMERIC", "if (!read_int(&value)) return 1;\n            numeric[f] = (int32_t)value;");
        replace("PRINT_OUTPUT", "printf(\"%\" PRId64 \" \", out[d]);");
        // to_fixed mode: pairs of (feature, hex float) until the end of the input.
        replace("return TO_FIXED_MODE;", R"({
#if TEST_MODEL_N_NUMERIC > 0
        while (read_int(&value) && scanf("%63s", text) == 1)
            printf("%ld\n", (long)test_model_to_fixed((int32_t)value, strtof(text, NULL)));
#endif
        return 0;
    })");
    } else {
        replace("NUMERIC_TYPE", "float");
        replace("OUTPUT_TYPE", "float");
        replace("READ_NUMERIC",
                "if (scanf(\"%63s\", text) != 1) return 1;\n            numeric[f] = strtof(text, NULL);");
        replace("PRINT_OUTPUT", "printf(\"%a \", (double)out[d]);");
        replace("return TO_FIXED_MODE;", "return 2;");
    }
    return source;
}

/// Writes the export and the driver into a fresh folder and compiles them; returns the program.
template <class Model>
fs::path build_export(const Model& model, gbrl::c_number_format format, const std::string& cc, const std::string& flags,
                      const std::string& name, gbrl::c_export_files* files_out = nullptr) {
    const fs::path folder = fresh_folder(name);
    gbrl::c_export_settings settings;
    settings.prefix = k_prefix;
    settings.format = format;
    const gbrl::c_export_files files = gbrl::export_c(model, settings);
    gbrl::write_c_export(files, folder);
    write_text(folder / "driver.c", driver_source(format == gbrl::c_number_format::fixed_point));
    // The export alone passes the stricter warnings too.
    compile(cc, flags + k_strict_flags + " -c", {folder / files.source_name}, folder / "export.o");
    compile(cc, flags, {folder / "driver.c", folder / files.source_name}, folder / "driver");
    if (files_out != nullptr) *files_out = files;
    return folder / "driver";
}

std::vector<std::vector<std::string>> parse_rows(const std::string& text) {
    std::vector<std::vector<std::string>> rows;
    std::stringstream lines(text);
    for (std::string line; std::getline(lines, line);) {
        std::stringstream words(line);
        rows.emplace_back();
        for (std::string word; words >> word;) rows.back().push_back(word);
    }
    return rows;
}

/// Float export against the library on every input, bit for bit: ensemble::predict (the vectorised
/// predictor where the processor has AVX-512) and the scalar walk.
template <class Model>
void check_float_export(const Model& model, const inputs& in, const std::string& cc, const std::string& flags,
                        const std::string& name) {
    const fs::path program = build_export(model, gbrl::c_number_format::float32, cc, flags, name);
    const std::string output =
        run_program(program, "", driver_input(in, [&](index_t i, index_t f) { return hex(in.numeric(i, f)); }));
    const auto rows = parse_rows(output);
    REQUIRE(rows.size() == static_cast<std::size_t>(in.numeric.rows()));
    const gbrl::row_matrix expected = model.predict(in.numeric, in.codes);
    gbrl::row_matrix scalar = model.bias().transpose().replicate(in.numeric.rows(), 1);
    gbrl::detail::predict_scalar(model.forest(), gbrl::feature_view::of(in.numeric, in.codes), 0, model.n_trees(),
                                 scalar.data(), 1);
    REQUIRE(gbrl_test::n_different(expected, scalar) == 0);
    index_t different = 0;
    for (index_t i = 0; i < in.numeric.rows(); ++i) {
        REQUIRE(rows[static_cast<std::size_t>(i)].size() == static_cast<std::size_t>(model.n_outputs()));
        for (int d = 0; d < model.n_outputs(); ++d) {
            const float c_value =
                std::strtof(rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(d)].c_str(), nullptr);
            if (std::bit_cast<std::uint32_t>(c_value) != std::bit_cast<std::uint32_t>(expected(i, d))) {
                if (different == 0)
                    UNSCOPED_INFO("row " << i << " output " << d << ": C " << hex(c_value) << ", library "
                                         << hex(expected(i, d)));
                ++different;
            }
        }
    }
    INFO(name << ": " << in.numeric.rows() << " rows, " << model.n_trees() << " trees, compiled with " << cc << " "
              << flags);
    CHECK(different == 0);
}

/// Fixed-point inputs for the rows: random q over the whole range and, for every numeric split, its
/// T - 1, T and T + 1 (where a comparison could go wrong), with codes as in `in`.
template <class Model>
std::vector<std::vector<std::int32_t>> fixed_inputs(const Model& model, const gbrl::c_export_files& files,
                                                    const inputs& in, std::uint64_t seed) {
    const int n_numeric = model.settings().n_numeric;
    const auto splits = numeric_splits(model.forest(), n_numeric);
    std::vector<std::vector<std::int32_t>> q(static_cast<std::size_t>(in.numeric.rows()),
                                             std::vector<std::int32_t>(static_cast<std::size_t>(n_numeric)));
    gbrl::rng random(seed);
    for (std::size_t i = 0; i < q.size(); ++i)
        for (int f = 0; f < n_numeric; ++f) {
            const int s = files.input_fraction_bits[static_cast<std::size_t>(f)];
            // Mostly the float inputs converted; one row in eight anywhere in the range.
            q[i][static_cast<std::size_t>(f)] =
                i % 8 == 7 ? static_cast<std::int32_t>(static_cast<std::int64_t>(random() % 0xffffffffu) -
                                                       gbrl::k_fixed_input_max)
                           : gbrl::to_fixed_input(in.numeric(static_cast<index_t>(i), f), s);
        }
    const std::size_t first = q.size() - 3 * splits.size(); // random_inputs' threshold rows
    for (std::size_t k = 0; k < splits.size(); ++k) {
        const auto f = static_cast<std::size_t>(splits[k].feature);
        const std::int32_t t = gbrl::fixed_threshold(splits[k].threshold, files.input_fraction_bits[f]);
        const std::int64_t around[3] = {std::int64_t{t} - 1, t, std::int64_t{t} + 1};
        for (int j = 0; j < 3; ++j)
            q[first + 3 * k + static_cast<std::size_t>(j)][f] = static_cast<std::int32_t>(
                std::clamp<std::int64_t>(around[j], -gbrl::k_fixed_input_max, gbrl::k_fixed_input_max));
    }
    return q;
}

/// Fixed-point export against the library: the exact integer sum of the quantised leaves the float
/// model chooses for x' = fl(q * 2^-s) (equality shows the decisions are the float model's), and the
/// stated bound against the exact sum of its float leaves and against ensemble::predict.
template <class Model>
void check_fixed_export(const Model& model, const inputs& in, const std::string& cc, const std::string& flags,
                        const std::string& name) {
    gbrl::c_export_files files;
    const fs::path program = build_export(model, gbrl::c_number_format::fixed_point, cc, flags, name, &files);
    const int n_numeric = model.settings().n_numeric;
    const auto q = fixed_inputs(model, files, in, 99);
    const std::string output =
        run_program(program, "", driver_input(in, [&](index_t i, index_t f) {
                        return std::to_string(q[static_cast<std::size_t>(i)][static_cast<std::size_t>(f)]);
                    }));
    const auto rows = parse_rows(output);
    REQUIRE(rows.size() == q.size());
    const int l = files.output_fraction_bits;
    const double bound = gbrl::fixed_output_error_bound(model.n_trees(), l);
    gbrl::row_matrix x_prime(in.numeric.rows(), n_numeric);
    for (index_t i = 0; i < x_prime.rows(); ++i)
        for (int f = 0; f < n_numeric; ++f)
            x_prime(i, f) = gbrl::fixed_input_value(q[static_cast<std::size_t>(i)][static_cast<std::size_t>(f)],
                                                    files.input_fraction_bits[static_cast<std::size_t>(f)]);
    const gbrl::row_matrix library = model.predict(x_prime, in.codes);
    index_t wrong_sums = 0;
    double worst_exact = 0; // largest distance to the exact sum, in units of the bound
    double worst_library = 0;
    for (index_t i = 0; i < x_prime.rows(); ++i) {
        const auto& row = rows[static_cast<std::size_t>(i)];
        REQUIRE(row.size() == static_cast<std::size_t>(model.n_outputs()));
        for (int d = 0; d < model.n_outputs(); ++d) {
            std::int64_t expected = gbrl::fixed_bias(model.bias()[d], l);
            long double exact = model.bias()[d];
            long double magnitude = std::fabs(exact);
            for (index_t t = 0; t < model.n_trees(); ++t) {
                const float v = model.forest().leaf(t, x_prime.row(i).data(),
                                                    in.codes.cols() > 0 ? in.codes.row(i).data() : nullptr)[d];
                expected += gbrl::fixed_leaf(v, l);
                exact += v;
                magnitude += std::fabs(v);
            }
            const std::int64_t c_value = std::stoll(row[static_cast<std::size_t>(d)]);
            if (c_value != expected) ++wrong_sums;
            const long double value = std::ldexp(static_cast<long double>(c_value), -l);
            worst_exact = std::max(worst_exact, static_cast<double>(std::fabs(value - exact)) / bound);
            // The library's float sum adds its own rounding: at most n * 2^-24 of the sum of magnitudes
            // (to first order; the factor 1.01 covers the rest for these sizes).
            const double float_error =
                1.01 * static_cast<double>(model.n_trees()) * 0x1p-24 * static_cast<double>(magnitude);
            worst_library =
                std::max(worst_library, static_cast<double>(std::fabs(value - library(i, d))) / (bound + float_error));
        }
    }
    INFO(name << ": " << q.size() << " rows, " << model.n_trees() << " trees, L " << l << ", bound " << bound
              << "; worst error / bound: " << worst_exact << " (exact sum), " << worst_library << " (predict)");
    CHECK(wrong_sums == 0);
    CHECK(worst_exact <= 1.0);
    CHECK(worst_library <= 1.0);

    // The generated float-to-fixed helper equals to_fixed_input: random bit patterns (subnormals,
    // infinities and NaN among them), halves, and the inputs above.
    gbrl::rng random(7);
    std::string pairs;
    std::vector<std::int32_t> expected_q;
    const auto add = [&](int f, float x) {
        pairs += std::to_string(f) + " " + hex(x) + "\n";
        expected_q.push_back(gbrl::to_fixed_input(x, files.input_fraction_bits[static_cast<std::size_t>(f)]));
    };
    for (int k = 0; k < 3000 && n_numeric > 0; ++k) {
        const int f = static_cast<int>(random() % static_cast<std::uint64_t>(n_numeric));
        const int s = files.input_fraction_bits[static_cast<std::size_t>(f)];
        switch (k % 3) {
        case 0:
            add(f, std::bit_cast<float>(static_cast<std::uint32_t>(random())));
            break;
        case 1: // a half: (m + 1/2) * 2^-s
            add(f, std::ldexp(static_cast<float>(static_cast<std::int64_t>(random() % 2001) - 1000) + 0.5f, -s));
            break;
        default:
            add(f, in.numeric(static_cast<index_t>(random() % static_cast<std::uint64_t>(in.numeric.rows())), f));
        }
    }
    if (n_numeric > 0) {
        for (const float x : {0.0f, -0.0f, std::numeric_limits<float>::infinity(),
                              -std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN(),
                              std::numeric_limits<float>::denorm_min(), std::numeric_limits<float>::max()})
            add(0, x);
        const std::string printed = run_program(program, "to_fixed", pairs);
        std::stringstream values(printed);
        index_t mismatches = 0;
        for (const std::int32_t want : expected_q) {
            long long got = 0;
            REQUIRE(static_cast<bool>(values >> got));
            mismatches += got == want ? 0 : 1;
        }
        CHECK(mismatches == 0);
    }
}

template <class Learner> void check_both_formats(const model_shape& shape, std::uint64_t seed, const std::string& tag) {
    const std::string cc = require_c_compiler();
    const auto model = random_model<Learner>(shape, seed);
    const inputs in = random_inputs(model, seed + 1, 1500);
    const std::string name = std::string(Learner::name) + "_" + tag;
    check_float_export(model, in, cc, k_c_flags, name + "_default");
    check_float_export(model, in, cc, k_c_flags + " -O2", name + "_O2");
    if (const std::string clang = second_compiler(cc); !clang.empty())
        check_float_export(model, in, clang, k_c_flags + " -O2", name + "_clang_O2");
    check_fixed_export(model, in, cc, k_c_flags + " -O2", name + "_fixed");
}

const std::vector<model_shape> k_shapes = {
    {3, 0, 1, 3, 25},  // numeric, one output
    {4, 0, 3, 4, 40},  // numeric, CartPole-like: two logits and a value
    {2, 2, 2, 5, 30},  // mixed numeric and categorical
    {0, 3, 3, 3, 20},  // categorical only
    {3, 1, 10, 4, 15}, // more outputs than the named sums
    {5, 0, 2, 1, 10},  // stumps
};

} // namespace

// ---------------------------------------------------------------------------------------------------
// Without a C compiler.

TEST_CASE("the C export rejects a symbol prefix that is not a usable C identifier", "[export][c_export]") {
    const auto model = random_model<gbrl::oblivious<gbrl::l2>>({2, 0, 1, 2, 2}, 1);
    const auto message_of = [&](const std::string& prefix) {
        gbrl::c_export_settings settings;
        settings.prefix = prefix;
        try {
            (void)gbrl::export_c(model, settings);
        } catch (const gbrl::error& failure) {
            return std::string(failure.what());
        }
        return std::string();
    };
    CHECK_THAT(message_of(""), Catch::Contains("empty"));
    CHECK_THAT(message_of("1model"), Catch::Contains("must start with a letter"));
    CHECK_THAT(message_of("_model"), Catch::Contains("reserved"));
    CHECK_THAT(message_of("my-model"), Catch::Contains("'-' at position 2"));
    CHECK_THAT(message_of("model\n"), Catch::Contains("\\012"));
    CHECK_THAT(message_of("int"), Catch::Contains("keyword"));
    CHECK_THAT(message_of(std::string(60, 'a')), Catch::Contains("60 characters"));
    CHECK(message_of("cartpole_policy_v2").empty());
    gbrl::c_export_settings settings;
    settings.prefix = "a b";
    CHECK_THROWS_AS(gbrl::export_c(model, settings), gbrl::value_error);
}

TEST_CASE("the fixed-point threshold T is the largest input whose float is at most the threshold",
          "[export][c_export][fixed_point]") {
    gbrl::rng random(3);
    for (int trial = 0; trial < 4000; ++trial) {
        const int s = static_cast<int>(random() % 65) - 32;
        const float t = trial % 4 == 0 ? static_cast<float>(std::ldexp(random.uniform() - 0.5, 31 - s))
                                       : std::ldexp(static_cast<float>(random.uniform() * 40 - 20), -s + 20);
        const std::int32_t big_t = gbrl::fixed_threshold(t, s);
        INFO("t " << hex(t) << ", s " << s << ", T " << big_t);
        if (big_t == std::numeric_limits<std::int32_t>::min()) {
            CHECK(gbrl::fixed_input_value(-gbrl::k_fixed_input_max, s) > t);
            continue;
        }
        CHECK(gbrl::fixed_input_value(big_t, s) <= t);
        if (big_t < gbrl::k_fixed_input_max) CHECK(gbrl::fixed_input_value(std::int64_t{big_t} + 1, s) > t);
        // Below 2^24 in magnitude the rule is floor(t * 2^s).
        const double scaled = std::ldexp(static_cast<double>(t), s);
        if (std::fabs(scaled) < 0x1p24) CHECK(big_t == static_cast<std::int32_t>(std::floor(scaled)));
    }
    CHECK(gbrl::fixed_threshold(1e30f, 0) == gbrl::k_fixed_input_max);
    CHECK(gbrl::fixed_threshold(-1e30f, 0) == std::numeric_limits<std::int32_t>::min());
    CHECK(gbrl::fixed_threshold(0.0f, 16) == 0);
    CHECK(gbrl::fixed_threshold(-0x1p-20f, 16) == -1);
}

TEST_CASE("to_fixed_input rounds halves away from zero and saturates", "[export][c_export][fixed_point]") {
    CHECK(gbrl::to_fixed_input(2.5f, 0) == 3);
    CHECK(gbrl::to_fixed_input(-2.5f, 0) == -3);
    CHECK(gbrl::to_fixed_input(0.75f, 1) == 2);
    CHECK(gbrl::to_fixed_input(1e20f, 0) == gbrl::k_fixed_input_max);
    CHECK(gbrl::to_fixed_input(-1e20f, 0) == -gbrl::k_fixed_input_max);
    CHECK(gbrl::to_fixed_input(std::numeric_limits<float>::quiet_NaN(), 4) == -gbrl::k_fixed_input_max);
    // Unsaturated, q * 2^-s is within half a quantum of x and is the float the input stands for.
    gbrl::rng random(5);
    for (int k = 0; k < 2000; ++k) {
        const int s = static_cast<int>(random() % 33);
        const auto x = static_cast<float>(std::ldexp(random.uniform() - 0.5, 30 - s));
        const std::int32_t q = gbrl::to_fixed_input(x, s);
        CHECK(std::fabs(std::ldexp(static_cast<double>(q), -s) - x) <= std::ldexp(0.5, -s));
        CHECK(static_cast<double>(gbrl::fixed_input_value(q, s)) == std::ldexp(static_cast<double>(q), -s));
    }
}

TEST_CASE("the C export's header states the shape, the categories and the fixed-point scales", "[export][c_export]") {
    const auto model = random_model<gbrl::greedy<gbrl::l2>>({2, 2, 3, 3, 5}, 11);
    gbrl::c_export_settings settings;
    settings.prefix = "demo";
    const gbrl::c_export_files plain = gbrl::export_c(model, settings);
    CHECK(plain.header_name == "demo.h");
    CHECK(plain.source_name == "demo.c");
    CHECK_THAT(plain.header, Catch::Contains("#define DEMO_N_OUTPUTS 3"));
    CHECK_THAT(plain.header, Catch::Contains("#define DEMO_N_NUMERIC 2"));
    CHECK_THAT(plain.header, Catch::Contains("#define DEMO_N_CATEGORICAL 2"));
    CHECK_THAT(plain.header,
               Catch::Contains("void demo_predict(const float* numeric, const int32_t* codes, float* out);"));
    // Category strings, escaped for a comment and for a string literal.
    CHECK_THAT(plain.header, Catch::Contains("\"with \\\"quotes\\\" *\\/ and \\?\\?=\""));
    CHECK_THAT(plain.source, Catch::Contains("\"with \\\"quotes\\\" */ and \\?\\?=\""));
    CHECK_THAT(plain.source, Catch::Contains("\"caf\\303\\251\""));
    CHECK(plain.source.find("#include <") == std::string::npos); // nothing beyond the header's <stdint.h>
    CHECK(export_c(model, settings).source == plain.source);     // deterministic

    settings.format = gbrl::c_number_format::fixed_point;
    const gbrl::c_export_files fixed = gbrl::export_c(model, settings);
    CHECK_THAT(fixed.header,
               Catch::Contains("void demo_predict(const int32_t* numeric, const int32_t* codes, int64_t* out);"));
    CHECK_THAT(fixed.header,
               Catch::Contains("#define DEMO_OUTPUT_FRACTION_BITS " + std::to_string(fixed.output_fraction_bits)));
    CHECK_THAT(fixed.header,
               Catch::Contains("#define DEMO_INPUT_FRACTION_BITS_1 " + std::to_string(fixed.input_fraction_bits[1])));
    CHECK_THAT(fixed.header, Catch::Contains("(n_trees + 1) * 2^-(L + 1)"));

    settings.fixed_point.input_fraction_bits = {8};
    CHECK_THROWS_AS(gbrl::export_c(model, settings), gbrl::shape_error);
    settings.fixed_point.input_fraction_bits = {8, 40};
    CHECK_THROWS_AS(gbrl::export_c(model, settings), gbrl::value_error);
    settings.fixed_point.input_fraction_bits = {8, 12};
    settings.fixed_point.output_fraction_bits = fixed.output_fraction_bits + 1;
    CHECK_THROWS_WITH(gbrl::export_c(model, settings), Catch::Contains("does not fit"));
    settings.fixed_point.output_fraction_bits = fixed.output_fraction_bits - 3;
    CHECK(gbrl::export_c(model, settings).output_fraction_bits == fixed.output_fraction_bits - 3);
}

// ---------------------------------------------------------------------------------------------------
// Compiled with the system C compiler (hidden; CTest entry export.c_compiled).

TEST_CASE("exported oblivious ensembles compile as C99 and match the library on every input",
          "[.][c_compiled][export][c_export]") {
    for (std::size_t k = 0; k < k_shapes.size(); ++k) {
        INFO("shape " << k);
        check_both_formats<gbrl::oblivious<gbrl::cosine>>(k_shapes[k], 100 + k, std::to_string(k));
    }
}

TEST_CASE("exported greedy ensembles compile as C99 and match the library on every input",
          "[.][c_compiled][export][c_export]") {
    for (std::size_t k = 0; k < k_shapes.size(); ++k) {
        INFO("shape " << k);
        check_both_formats<gbrl::greedy<gbrl::l2>>(k_shapes[k], 200 + k, std::to_string(k));
    }
}

TEST_CASE("an ensemble without trees exports its bias", "[.][c_compiled][export][c_export]") {
    const std::string cc = require_c_compiler();
    auto model = random_model<gbrl::oblivious<gbrl::l2>>({2, 1, 2, 2, 0}, 5);
    const inputs in = random_inputs(model, 6, 10);
    check_float_export(model, in, cc, k_c_flags, "empty");
    check_fixed_export(model, in, cc, k_c_flags, "empty_fixed");
}

namespace {

/// A C program: CartPole-v1 as cartpole.hpp has it (Gymnasium 0.29.1's arithmetic, in the same order),
/// driven by the exported policy's argmax action from each initial state read from the input (four hex
/// doubles per episode); prints each episode's return and final state.
const char* const k_cartpole_driver = R"(#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include "test_model.h"

int main(void) {
    const double gravity = 9.8, cart_mass = 1.0, pole_mass = 0.1, half_length = 0.5, force_mag = 10.0, tau = 0.02;
    const double total_mass = pole_mass + cart_mass, pole_mass_length = pole_mass * half_length;
    const double pi = 3.14159265358979323846;
    const double theta_threshold = 12 * 2 * pi / 360, x_threshold = 2.4;
    char text[4][64];
    while (scanf("%63s %63s %63s %63s", text[0], text[1], text[2], text[3]) == 4) {
        double x = strtod(text[0], NULL), x_dot = strtod(text[1], NULL);
        double theta = strtod(text[2], NULL), theta_dot = strtod(text[3], NULL);
        int steps = 0, terminated = 0;
        while (!terminated && steps < 500) {
            float observation[4], out[TEST_MODEL_N_OUTPUTS];
            double force, cos_theta, sin_theta, temp, theta_acc, x_acc;
            observation[0] = (float)x;
            observation[1] = (float)x_dot;
            observation[2] = (float)theta;
            observation[3] = (float)theta_dot;
            test_model_predict(observation, NULL, out);
            force = out[1] > out[0] ? force_mag : -force_mag; /* argmax, the first of equals */
            cos_theta = cos(theta);
            sin_theta = sin(theta);
            temp = (force + pole_mass_length * (theta_dot * theta_dot) * sin_theta) / total_mass;
            theta_acc = (gravity * sin_theta - cos_theta * temp) /
                        (half_length * (4.0 / 3.0 - pole_mass * (cos_theta * cos_theta) / total_mass));
            x_acc = temp - pole_mass_length * theta_acc * cos_theta / total_mass;
            x = x + tau * x_dot;
            x_dot = x_dot + tau * x_acc;
            theta = theta + tau * theta_dot;
            theta_dot = theta_dot + tau * theta_acc;
            ++steps;
            terminated = x < -x_threshold || x > x_threshold || theta < -theta_threshold || theta > theta_threshold;
        }
        printf("%d %a %a %a %a\n", steps, x, x_dot, theta, theta_dot);
    }
    return 0;
}
)";

std::string hex_double(double value) {
    char text[48];
    std::snprintf(text, sizeof text, "%a", value);
    return text;
}

} // namespace

TEST_CASE("the exported CartPole policy drives a C CartPole to the library policy's returns",
          "[.][c_compiled][export][c_export][rl]") {
    const std::string cc = require_c_compiler();
    using ensemble_type = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;
    using ac = gbrl::rl::shared_actor_critic<ensemble_type>;
    gbrl::rl::on_policy_config config;
    config.total_steps = 100000;
    config.seed = 1;
    gbrl::rl::on_policy_trainer<ac, gbrl::rl::categorical, gbrl::rl::ppo, gbrl::time_limit<gbrl::cartpole>> trainer(
        config, ac(gbrl::rl::actor_critic_settings_of(config, 4, 2)), gbrl::rl::categorical(2),
        gbrl::rl::ppo_of(config), gbrl::time_limit<gbrl::cartpole>{});
    trainer.train();
    const ensemble_type& model = trainer.model().ensemble();

    // The library's policy, argmax of the two logits, from the initial states of 20 seeds.
    std::string initial_states;
    std::vector<std::string> expected;
    double mean_return = 0;
    for (std::uint64_t seed = 0; seed < 20; ++seed) {
        gbrl::cartpole env;
        gbrl::cartpole::observation_type observation = env.reset(1000 + seed);
        const gbrl::cartpole::state_type start = env.state();
        for (const double v : start) initial_states += hex_double(v) + " ";
        initial_states += "\n";
        int steps = 0;
        bool terminated = false;
        while (!terminated && steps < gbrl::cartpole::k_max_episode_steps) {
            gbrl::row_matrix row(1, 4);
            for (int f = 0; f < 4; ++f) row(0, f) = observation[static_cast<std::size_t>(f)];
            const gbrl::row_matrix out = model.predict(row);
            const auto result = env.step(out(0, 1) > out(0, 0) ? 1 : 0);
            observation = result.observation;
            terminated = result.terminated;
            ++steps;
        }
        std::string line = std::to_string(steps);
        for (const double v : env.state()) line += " " + hex_double(v);
        expected.push_back(line);
        mean_return += steps / 20.0;
    }

    const fs::path folder = fresh_folder("cartpole");
    gbrl::c_export_settings settings;
    settings.prefix = k_prefix;
    const gbrl::c_export_files files = gbrl::export_c(model, settings);
    gbrl::write_c_export(files, folder);
    write_text(folder / "cartpole.c", k_cartpole_driver);
    compile(cc, k_c_flags + " -O2", {folder / "cartpole.c", folder / files.source_name}, folder / "cartpole", "-lm");
    const std::string output = run_program(folder / "cartpole", "", initial_states);
    std::vector<std::string> got;
    std::stringstream lines(output);
    for (std::string line; std::getline(lines, line);) got.push_back(line);
    INFO(model.n_trees() << " trees; the library's mean return " << mean_return);
    REQUIRE(got.size() == expected.size());
    for (std::size_t k = 0; k < got.size(); ++k) {
        INFO("episode " << k);
        CHECK(got[k] == expected[k]);
    }
    CHECK(mean_return > 50); // a trained policy, not a random one (about 22)
}
