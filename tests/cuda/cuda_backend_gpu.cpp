// GPU tests of the cuda backend against the CPU backend. The binary's main skips every
// test, with a message, where no CUDA device can be used (CI), and returns CTest's skip code.

#include "support/test_support.hpp"

#include <catch2/catch.hpp>
#include <gbrl/backend/cuda.hpp>
#include <gbrl/gbrl.hpp>
#include <gbrl/rl/actor_critic.hpp>
#include <gbrl/rl/distributions/categorical.hpp>
#include <gbrl/rl/envs/cartpole.hpp>
#include <gbrl/rl/envs/time_limit.hpp>
#include <gbrl/rl/losses/ppo.hpp>
#include <gbrl/rl/trainers/from_config.hpp>
#include <gbrl/rl/trainers/on_policy_trainer.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace {

using gbrl::index_t;
using gbrl::row_matrix;

row_matrix gaussian(gbrl::rng& random, index_t rows, index_t cols) {
    row_matrix x(rows, cols);
    for (index_t i = 0; i < rows; ++i)
        for (index_t f = 0; f < cols; ++f) {
            const double u1 = std::max(random.uniform(), 1e-12);
            const double u2 = random.uniform();
            x(i, f) = static_cast<float>(std::sqrt(-2 * std::log(u1)) * std::cos(6.283185307179586 * u2));
        }
    return x;
}

gbrl::code_matrix random_codes(gbrl::rng& random, index_t rows, index_t cols, int categories) {
    gbrl::code_matrix codes(rows, cols);
    for (index_t i = 0; i < rows; ++i)
        for (index_t c = 0; c < cols; ++c) codes(i, c) = static_cast<std::int32_t>(random.uniform() * categories);
    return codes;
}

/// Gradients with structure in the features (so best splits are clear) plus noise.
row_matrix gradients_of(gbrl::rng& random, const row_matrix& x, int d_out) {
    row_matrix g = gaussian(random, x.rows(), d_out);
    for (index_t i = 0; i < x.rows(); ++i)
        for (int d = 0; d < d_out; ++d)
            g(i, d) = 0.3f * g(i, d) + (x(i, d % x.cols()) > 0.3f ? 1.0f : -0.5f) +
                      0.5f * x(i, (d + 1) % x.cols()) * x(i, (d + 2) % x.cols());
    return g;
}

/// Gradients with structure in the categories (for batches without numeric features) plus noise.
row_matrix gradients_of(gbrl::rng& random, const gbrl::code_matrix& codes, int d_out) {
    row_matrix g = gaussian(random, codes.rows(), d_out);
    for (index_t i = 0; i < codes.rows(); ++i)
        for (int d = 0; d < d_out; ++d)
            g(i, d) = 0.3f * g(i, d) + (codes(i, d % codes.cols()) == 1 ? 1.0f : -0.5f) +
                      (codes(i, (d + 1) % codes.cols()) == 4 ? 0.7f : 0.0f);
    return g;
}

/// ||a - b|| / ||b|| over all entries.
double relative_error(const row_matrix& a, const row_matrix& b) {
    REQUIRE(a.rows() == b.rows());
    REQUIRE(a.cols() == b.cols());
    double diff = 0;
    double norm = 0;
    for (index_t k = 0; k < a.size(); ++k) {
        diff += (double(a.data()[k]) - b.data()[k]) * (double(a.data()[k]) - b.data()[k]);
        norm += double(b.data()[k]) * b.data()[k];
    }
    return std::sqrt(diff / std::max(norm, 1e-300));
}

gbrl::ensemble_settings settings_of(int n_outputs, int n_numeric, int n_categorical, int depth) {
    gbrl::ensemble_settings s;
    s.n_outputs = n_outputs;
    s.n_numeric = n_numeric;
    s.n_categorical = n_categorical;
    s.tree.max_depth = depth;
    s.learning_rates = {{0, n_outputs, gbrl_test::constant(0.1)}};
    return s;
}

template <class Learner, class Generator = gbrl::quantile>
using cpu_ensemble = gbrl::ensemble<Learner, Generator, gbrl::mean_gradient, gbrl::cpu>;
template <class Learner, class Generator = gbrl::quantile>
using cuda_ensemble = gbrl::ensemble<Learner, Generator, gbrl::mean_gradient, gbrl::cuda>;

/// The same ensemble on the cuda backend, from the CPU ensemble's parts.
template <class Learner, class Generator>
cuda_ensemble<Learner, Generator> on_cuda(const cpu_ensemble<Learner, Generator>& model) {
    return cuda_ensemble<Learner, Generator>(model.settings(), model.bias(), model.categories(), model.forest());
}

template <class Learner> void check_predictions(int n_outputs, int n_numeric, int n_categorical, int n_trees) {
    gbrl::rng random(17 + n_outputs * 5 + n_numeric * 3 + n_categorical + n_trees);
    auto settings = settings_of(n_outputs, n_numeric, n_categorical, 4);
    cpu_ensemble<Learner> model(settings);
    gbrl::output_vector bias(n_outputs);
    for (int d = 0; d < n_outputs; ++d) bias[d] = static_cast<float>(random.uniform());
    model.set_bias(bias);
    const index_t rows = 600;
    for (int c = 0; c < n_categorical; ++c)
        for (int k = 0; k < 12; ++k) model.categories().encode(c, gbrl_test::label("c", k), gbrl::unseen_category::add);
    for (int t = 0; t < n_trees; ++t) {
        const row_matrix x = gaussian(random, rows, n_numeric);
        const gbrl::code_matrix codes = random_codes(random, rows, n_categorical, 12);
        model.step(x, codes, gaussian(random, rows, n_outputs));
    }
    auto device = on_cuda(model);
    for (const index_t n : {index_t{1}, index_t{77}, index_t{5000}}) {
        const row_matrix x = gaussian(random, n, n_numeric);
        gbrl::code_matrix codes = random_codes(random, n, n_categorical, 13); // 12 = unseen: -1
        for (index_t k = 0; k < codes.size(); ++k)
            if (codes.data()[k] == 12) codes.data()[k] = gbrl::k_unseen_category;
        const row_matrix expected = model.predict(x, codes);
        const row_matrix got = device.predict(x, codes);
        INFO("rows " << n << ", trees " << n_trees << ", outputs " << n_outputs);
        CHECK(relative_error(got, expected) <= 1e-5);
        // Entry by entry, relative to the entry or (for entries near 0) to the predictions' rms.
        double squares = 0;
        for (index_t k = 0; k < expected.size(); ++k) squares += double(expected.data()[k]) * expected.data()[k];
        const double rms = std::sqrt(squares / static_cast<double>(expected.size()));
        double worst = 0;
        for (index_t k = 0; k < got.size(); ++k)
            worst = std::max(worst, std::abs(double(got.data()[k]) - expected.data()[k]) /
                                        std::max(rms, std::abs(double(expected.data()[k]))));
        INFO("worst entry difference " << worst << " (rms " << rms << ")");
        CHECK(worst <= 1e-5);
        // A range of trees.
        const row_matrix part = device.predict(x, codes, {n_trees / 3, n_trees});
        CHECK(relative_error(part, model.predict(x, codes, {n_trees / 3, n_trees})) <= 1e-5);
    }
}

} // namespace

TEST_CASE("cuda: predictions equal the CPU backend's (oblivious, numeric and categorical)", "[cuda][predict]") {
    check_predictions<gbrl::oblivious<gbrl::cosine>>(3, 6, 0, 40);
    check_predictions<gbrl::oblivious<gbrl::cosine>>(3, 5, 3, 300);
    check_predictions<gbrl::oblivious<gbrl::l2>>(1, 4, 0, 2000);
    check_predictions<gbrl::oblivious<gbrl::l2>>(7, 70, 2, 30);  // several output passes
    check_predictions<gbrl::oblivious<gbrl::l2>>(2, 200, 0, 20); // too wide for the shared tile
}

TEST_CASE("cuda: predictions equal the CPU backend's (greedy, numeric and categorical)", "[cuda][predict]") {
    check_predictions<gbrl::greedy<gbrl::l2>>(3, 6, 0, 40);
    check_predictions<gbrl::greedy<gbrl::cosine>>(3, 5, 3, 300);
    check_predictions<gbrl::greedy<gbrl::l2>>(5, 3, 4, 1500);
}

TEST_CASE("cuda: one-tree cache updates equal a full predict, bit for bit", "[cuda][predict][cache]") {
    gbrl::rng random(5);
    cuda_ensemble<gbrl::oblivious<gbrl::cosine>> device(settings_of(3, 4, 0, 4));
    const row_matrix rollout = gaussian(random, 2048, 4);
    auto cache = device.make_cache(rollout);
    for (int t = 0; t < 30; ++t) {
        const row_matrix x = gaussian(random, 256, 4);
        device.step(x, gradients_of(random, x, 3));
        device.update(cache);
    }
    CHECK(gbrl_test::n_different(cache.predictions(), device.predict(rollout)) == 0);
    gbrl::cuda_detail::context probe;
    INFO("device bytes for 30 trees: " << device.n_trees());
}

TEST_CASE("cuda: device bins equal the CPU's (quantile and uniform)", "[cuda][binning]") {
    gbrl::rng random(11);
    gbrl::cuda_detail::context context;
    for (const index_t rows : {index_t{1}, index_t{3}, index_t{100}, index_t{4099}, index_t{70000}}) {
        row_matrix x = gaussian(random, rows, 9);
        for (index_t i = 0; i < rows; ++i) {
            x(i, 3) = std::round(x(i, 3) * 2); // many duplicates
            x(i, 4) = 1.5f;                    // constant
            x(i, 5) = i % 2 == 0 ? -0.0f : 0.0f;
        }
        const auto view = gbrl::feature_view::of(x);
        for (const int n_bins : {1, 16, 256, 1000}) {
            INFO("rows " << rows << ", bins " << n_bins);
            const auto quantile_cpu = gbrl::bin_numeric<gbrl::quantile>(view, n_bins, 1);
            const auto quantile_gpu = context.bin_numeric(view, gbrl::cuda_detail::generator_kind::quantile, n_bins);
            CHECK(quantile_gpu.thresholds == quantile_cpu.thresholds);
            CHECK(quantile_gpu.bins == quantile_cpu.bins);
            const auto uniform_cpu = gbrl::bin_numeric<gbrl::uniform>(view, n_bins, 1);
            const auto uniform_gpu = context.bin_numeric(view, gbrl::cuda_detail::generator_kind::uniform, n_bins);
            CHECK(uniform_gpu.thresholds == uniform_cpu.thresholds);
            CHECK(uniform_gpu.bins == uniform_cpu.bins);
        }
    }
}

TEST_CASE("cuda: histograms equal the CPU's within float summation", "[cuda][histogram]") {
    gbrl::rng random(3);
    const index_t rows = 20000;
    const row_matrix x = gaussian(random, rows, 12);
    const gbrl::code_matrix codes = random_codes(random, rows, 2, 7);
    const row_matrix g = gaussian(random, rows, 3);
    gbrl::binned_matrix binned = gbrl::bin_numeric<gbrl::quantile>(gbrl::feature_view::of(x, codes), 64, 1);
    gbrl::bin_categorical(binned, gbrl::feature_view::of(x, codes), g.data(), 3, 1000);
    std::vector<std::int32_t> samples;
    for (index_t i = 0; i < rows; ++i)
        if (random.uniform() < 0.6) samples.push_back(static_cast<std::int32_t>(i));
    gbrl::histogram cpu(binned.total_bins(), 3);
    gbrl::histogram gpu(binned.total_bins(), 3);
    gbrl::cpu::build_histogram(binned, g, samples, cpu, 1);
    gbrl::cuda::build_histogram(binned, g, samples, gpu, 1);
    double worst = 0;
    for (std::size_t k = 0; k < cpu.values().size(); ++k) {
        const double scale = k % 4 == 0 ? 1.0 : std::sqrt(std::max(1.0, cpu.values()[k - k % 4]));
        worst = std::max(worst, std::abs(cpu.values()[k] - gpu.values()[k]) / scale);
    }
    INFO("worst difference over sqrt(count): " << worst);
    CHECK(worst < 1e-5);
    for (std::size_t k = 0; k < cpu.values().size(); k += 4) CHECK(cpu.values()[k] == gpu.values()[k]); // counts
}

namespace {

/// Categories "c0" .. of each categorical feature in both ensembles, so that codes 0 .. n - 1 are theirs.
template <class Cpu, class Gpu> void encode_categories(Cpu& cpu, Gpu& gpu, int n_categorical, int n_categories) {
    for (int c = 0; c < n_categorical; ++c)
        for (int k = 0; k < n_categories; ++k) {
            cpu.categories().encode(c, gbrl_test::label("c", k), gbrl::unseen_category::add);
            gpu.categories().encode(c, gbrl_test::label("c", k), gbrl::unseen_category::add);
        }
}

template <class Learner, class Generator>
void check_trees(int n_outputs, index_t rows, int n_numeric, int n_categorical, int depth, int n_bins, int steps,
                 index_t min_data_in_leaf = 0, bool spread_gradients = false, index_t max_categorical = 0,
                 int n_categories = 6) {
    gbrl::rng random(1000 + rows + n_numeric * 7 + depth);
    auto settings = settings_of(n_outputs, n_numeric, n_categorical, depth);
    settings.tree.n_bins = n_bins;
    settings.tree.min_data_in_leaf = min_data_in_leaf;
    settings.tree.max_categorical_candidates = max_categorical;
    cpu_ensemble<Learner, Generator> cpu(settings);
    cuda_ensemble<Learner, Generator> gpu(settings);
    encode_categories(cpu, gpu, n_categorical, n_categories);
    for (int t = 0; t < steps; ++t) {
        const row_matrix x = gaussian(random, rows, n_numeric);
        const gbrl::code_matrix codes = random_codes(random, rows, n_categorical, n_categories);
        // Both kinds of feature carry structure, so that both kinds of split are chosen.
        row_matrix g = n_numeric > 0 ? gradients_of(random, x, n_outputs) : gradients_of(random, codes, n_outputs);
        if (n_numeric > 0 && n_categorical > 0) g += gradients_of(random, codes, n_outputs);
        if (spread_gradients) // magnitudes from 1e-6 to 1e3: the device's sums round unlike the CPU's
            for (index_t i = 0; i < g.rows(); ++i)
                g.row(i) *= static_cast<float>(std::pow(10.0, 9 * random.uniform() - 6));
        cpu.step(x, codes, g);
        gpu.step(x, codes, g);
    }
    const auto cpu_conditions = gbrl_test::all_conditions(cpu.forest());
    const auto gpu_conditions = gbrl_test::all_conditions(gpu.forest());
    INFO(Learner::name << " " << Learner::criterion::name << " " << Generator::name << ", rows " << rows << ", depth "
                       << depth);
    REQUIRE(cpu_conditions.size() == gpu_conditions.size());
    for (std::size_t k = 0; k < cpu_conditions.size(); ++k) {
        INFO("condition " << k);
        CHECK(cpu_conditions[k] == gpu_conditions[k]);
    }
    if (n_categorical > 0) // the categorical path was taken
        CHECK(std::any_of(gpu_conditions.begin(), gpu_conditions.end(),
                          [&](const gbrl::split_condition& c) { return c.feature >= n_numeric; }));
    const auto& a = cpu.forest().leaf_values();
    const auto& b = gpu.forest().leaf_values();
    REQUIRE(a.size() == b.size());
    double worst = 0;
    for (std::size_t k = 0; k < a.size(); ++k)
        worst = std::max(worst, std::abs(double(a[k]) - b[k]) / std::max(1e-3, std::abs(double(a[k]))));
    CHECK(worst <= 1e-5);
    // Growth statistics (covers exact; gains from double histograms summed in another order).
    constexpr bool greedy = std::is_same_v<typename Learner::tree_type, gbrl::greedy_tree>;
    const auto covers = [&](const auto& forest) {
        if constexpr (requires { forest.covers(); })
            return forest.covers();
        else
            return forest.leaf_covers();
    };
    const auto gains = [&](const auto& forest) {
        if constexpr (requires { forest.gains(); })
            return forest.gains();
        else
            return forest.level_gains();
    };
    CHECK(covers(cpu.forest()) == covers(gpu.forest()));
    const std::vector<float> cpu_gains = gains(cpu.forest());
    const std::vector<float> gpu_gains = gains(gpu.forest());
    REQUIRE(cpu_gains.size() == gpu_gains.size());
    double worst_gain = 0;
    for (std::size_t k = 0; k < cpu_gains.size(); ++k)
        worst_gain = std::max(worst_gain, std::abs(double(cpu_gains[k]) - gpu_gains[k]) /
                                              std::max(1e-6, std::abs(double(cpu_gains[k]))));
    CHECK(worst_gain <= 1e-5);
    if constexpr (greedy) {
        // The whole layout: node order, children, leaf numbering.
        const auto& cpu_nodes = cpu.forest().nodes();
        const auto& gpu_nodes = gpu.forest().nodes();
        REQUIRE(cpu_nodes.size() == gpu_nodes.size());
        for (std::size_t k = 0; k < cpu_nodes.size(); ++k) {
            INFO("node " << k);
            CHECK(cpu_nodes[k] == gpu_nodes[k]);
        }
        CHECK(cpu.forest().node_begin() == gpu.forest().node_begin());
    }
    const row_matrix probe = gaussian(random, 1000, n_numeric);
    const gbrl::code_matrix probe_codes = random_codes(random, 1000, n_categorical, n_categories);
    CHECK(relative_error(gpu.predict(probe, probe_codes), cpu.predict(probe, probe_codes)) <= 1e-5);
}

/// Steps on rows of a cache (the trainers' minibatches) and the cache's updates, on both backends:
/// the same trees, the cache equal to a full predict bit for bit, and a copied cache independent.
template <class Learner> void check_cache_steps(int n_outputs, int n_numeric, int depth, int n_categorical = 0) {
    gbrl::rng random(77 + n_outputs + depth + n_categorical);
    const auto settings = settings_of(n_outputs, n_numeric, n_categorical, depth);
    cpu_ensemble<Learner> cpu(settings);
    cuda_ensemble<Learner> gpu(settings);
    encode_categories(cpu, gpu, n_categorical, 6);
    const row_matrix rollout = gaussian(random, 3000, n_numeric);
    const gbrl::code_matrix rollout_codes = random_codes(random, 3000, n_categorical, 6);
    auto cpu_cache = cpu.make_cache(rollout, rollout_codes);
    auto gpu_cache = gpu.make_cache(rollout, rollout_codes);
    gbrl::prediction_cache copied;
    for (int t = 0; t < 12; ++t) {
        std::vector<std::int32_t> rows;
        for (std::int32_t i = 0; i < 3000; ++i)
            if (random.uniform() < 0.2) rows.push_back(i);
        row_matrix gathered(static_cast<index_t>(rows.size()), n_numeric);
        for (std::size_t k = 0; k < rows.size(); ++k) gathered.row(static_cast<index_t>(k)) = rollout.row(rows[k]);
        row_matrix g = gradients_of(random, gathered, n_outputs);
        if (n_categorical > 0) { // structure in the rows' codes too, so that categorical splits are chosen
            gbrl::code_matrix gathered_codes(static_cast<index_t>(rows.size()), n_categorical);
            for (std::size_t k = 0; k < rows.size(); ++k)
                gathered_codes.row(static_cast<index_t>(k)) = rollout_codes.row(rows[k]);
            g += gradients_of(random, gathered_codes, n_outputs);
        }
        cpu.step(cpu_cache, rows, g);
        gpu.step(gpu_cache, rows, g);
        cpu.update(cpu_cache);
        gpu.update(gpu_cache);
        if (t == 5) copied = gpu_cache; // starts without device data: uploads its own at its update
        if (t > 5) gpu.update(copied);
    }
    INFO(Learner::name << " " << Learner::criterion::name << ", depth " << depth << ", outputs " << n_outputs);
    const auto conditions = gbrl_test::all_conditions(gpu.forest());
    CHECK(gbrl_test::all_conditions(cpu.forest()) == conditions);
    if (n_categorical > 0)
        CHECK(std::any_of(conditions.begin(), conditions.end(),
                          [&](const gbrl::split_condition& c) { return c.feature >= n_numeric; }));
    const row_matrix full = gpu.predict(rollout, rollout_codes);
    CHECK(gbrl_test::n_different(gpu_cache.predictions(), full) == 0);
    CHECK(gbrl_test::n_different(copied.predictions(), full) == 0);
    CHECK(relative_error(gpu_cache.predictions(), cpu_cache.predictions()) <= 1e-5);
}

} // namespace

TEST_CASE("cuda: oblivious trees grown on the device equal the CPU's", "[cuda][grow]") {
    check_trees<gbrl::oblivious<gbrl::cosine>, gbrl::quantile>(3, 5000, 8, 0, 4, 256, 5);
    check_trees<gbrl::oblivious<gbrl::l2>, gbrl::quantile>(3, 5000, 8, 0, 4, 256, 5);
    check_trees<gbrl::oblivious<gbrl::cosine>, gbrl::uniform>(2, 3000, 6, 0, 5, 64, 4);
    check_trees<gbrl::oblivious<gbrl::l2>, gbrl::uniform>(1, 3000, 6, 0, 3, 32, 4);
    check_trees<gbrl::oblivious<gbrl::l2>, gbrl::quantile>(3, 70000, 16, 0, 6, 256, 2); // slot groups
    check_trees<gbrl::oblivious<gbrl::cosine>, gbrl::quantile>(4, 2000, 5, 0, 4, 1000,
                                                               2); // wide bins: a feature a block
    // 1,001 bins x 8 doubles = 64 KB a feature, more than a block's shared budget: global sums.
    check_trees<gbrl::oblivious<gbrl::cosine>, gbrl::quantile>(7, 2000, 5, 0, 4, 1000, 2);
    check_trees<gbrl::oblivious<gbrl::cosine>, gbrl::quantile>(3, 200, 4, 0, 4, 256, 3, 30); // min_data_in_leaf
    check_trees<gbrl::oblivious<gbrl::cosine>, gbrl::quantile>(3, 5, 2, 0, 4, 256, 2);       // stops early
}

TEST_CASE("cuda: greedy trees grown on the device equal the CPU's", "[cuda][grow][greedy]") {
    check_trees<gbrl::greedy<gbrl::l2>, gbrl::quantile>(3, 5000, 8, 0, 4, 256, 5);
    check_trees<gbrl::greedy<gbrl::cosine>, gbrl::quantile>(3, 5000, 8, 0, 4, 256, 5);
    check_trees<gbrl::greedy<gbrl::cosine>, gbrl::uniform>(2, 3000, 6, 0, 5, 64, 4);
    check_trees<gbrl::greedy<gbrl::l2>, gbrl::uniform>(1, 3000, 6, 0, 3, 32, 4);
    check_trees<gbrl::greedy<gbrl::l2>, gbrl::quantile>(2, 4000, 5, 0, 1, 256, 3);      // a stump
    check_trees<gbrl::greedy<gbrl::l2>, gbrl::quantile>(3, 70000, 16, 0, 6, 256, 2);    // slot groups
    check_trees<gbrl::greedy<gbrl::cosine>, gbrl::quantile>(4, 2000, 5, 0, 4, 1000, 2); // wide bins: a feature a block
    check_trees<gbrl::greedy<gbrl::cosine>, gbrl::quantile>(7, 2000, 5, 0, 4, 1000, 2); // global sums, as above
    check_trees<gbrl::greedy<gbrl::cosine>, gbrl::quantile>(3, 300, 4, 0, 6, 256, 4, 40); // leaves close early
    check_trees<gbrl::greedy<gbrl::l2>, gbrl::quantile>(3, 5, 2, 0, 4, 256, 2);           // stops early
}

TEST_CASE("cuda: candidates after empty bins are never chosen over the ones they repeat", "[cuda][grow]") {
    // Small nodes have many empty bins; gradients of spread magnitudes make the device's block scan
    // round differently from the CPU's running sums, so a repeat scored anew could win by a last bit.
    check_trees<gbrl::greedy<gbrl::l2>, gbrl::quantile>(3, 600, 4, 0, 5, 256, 6, 0, true);
    check_trees<gbrl::greedy<gbrl::cosine>, gbrl::quantile>(2, 600, 4, 0, 5, 256, 6, 0, true);
    check_trees<gbrl::oblivious<gbrl::cosine>, gbrl::quantile>(3, 600, 4, 0, 5, 256, 6, 0, true);
}

TEST_CASE("cuda: trees on categorical features grown on the device equal the CPU's", "[cuda][grow][categorical]") {
    check_trees<gbrl::greedy<gbrl::cosine>, gbrl::quantile>(2, 3000, 6, 2, 5, 64, 3);
    check_trees<gbrl::greedy<gbrl::l2>, gbrl::uniform>(3, 2000, 3, 3, 4, 32, 3);
    check_trees<gbrl::oblivious<gbrl::cosine>, gbrl::quantile>(3, 4000, 5, 3, 4, 256, 3);
    // More categories than bins: every category kept, so the histograms have 7 rows a feature, not 5.
    check_trees<gbrl::oblivious<gbrl::l2>, gbrl::quantile>(2, 2000, 4, 2, 5, 4, 3, 0, false, 12);
    check_trees<gbrl::greedy<gbrl::l2>, gbrl::quantile>(2, 2000, 4, 2, 4, 4, 3, 0, false, 12);
    check_trees<gbrl::greedy<gbrl::l2>, gbrl::quantile>(2, 1500, 0, 3, 4, 256, 3); // categorical only
    check_trees<gbrl::oblivious<gbrl::cosine>, gbrl::quantile>(2, 1500, 0, 2, 3, 256, 3);
    check_trees<gbrl::greedy<gbrl::cosine>, gbrl::quantile>(3, 300, 3, 2, 5, 256, 3, 25); // min_data_in_leaf
    // Two categories a feature, both candidates: bin 0 is empty, so the two candidates mirror each
    // other in every node, and only the exact tie of mirrored_candidates makes the choice the CPU's.
    check_trees<gbrl::greedy<gbrl::l2>, gbrl::quantile>(2, 2000, 3, 2, 4, 64, 3, 0, false, 0, 2);
    check_trees<gbrl::oblivious<gbrl::cosine>, gbrl::quantile>(3, 2000, 3, 2, 4, 64, 3, 0, false, 0, 2);
}

TEST_CASE("cuda: 17 outputs take the host learner with device histograms, equal to the CPU's", "[cuda][grow]") {
    const row_matrix x(10, 5);
    const gbrl::code_matrix codes(10, 1);
    CHECK_FALSE(gbrl::cuda::grows_on_device<gbrl::greedy<gbrl::cosine>, gbrl::quantile, gbrl::mean_gradient>(
        gbrl::feature_view::of(x, codes), settings_of(17, 5, 1, 4).tree, 17));
    CHECK(gbrl::cuda::grows_on_device<gbrl::greedy<gbrl::cosine>, gbrl::quantile, gbrl::mean_gradient>(
        gbrl::feature_view::of(x, codes), settings_of(16, 5, 1, 4).tree, 16));
    check_trees<gbrl::greedy<gbrl::cosine>, gbrl::quantile>(17, 2000, 5, 1, 4, 64, 2);
    check_trees<gbrl::oblivious<gbrl::l2>, gbrl::quantile>(17, 2000, 5, 0, 3, 64, 2);
}

TEST_CASE("cuda: steps on a cache's rows and its updates keep the observations on the device",
          "[cuda][cache][predict]") {
    check_cache_steps<gbrl::oblivious<gbrl::cosine>>(3, 4, 4);
    check_cache_steps<gbrl::greedy<gbrl::l2>>(2, 5, 4);
    check_cache_steps<gbrl::greedy<gbrl::cosine>>(1, 3, 3);
    check_cache_steps<gbrl::oblivious<gbrl::l2>>(2, 3, 4, 2); // categorical codes gathered on the host
    check_cache_steps<gbrl::greedy<gbrl::cosine>>(3, 4, 4, 1);
}

TEST_CASE("cuda: a short PPO run on CartPole learns on the GPU", "[cuda][rl]") {
    using ensemble_type = cuda_ensemble<gbrl::oblivious<gbrl::cosine>>;
    using env_type = gbrl::time_limit<gbrl::cartpole>;
    gbrl::rl::on_policy_config config;
    config.total_steps = 30000;
    config.seed = 1;
    using trainer_type = gbrl::rl::on_policy_trainer<gbrl::rl::shared_actor_critic<ensemble_type>,
                                                     gbrl::rl::categorical, gbrl::rl::ppo, env_type>;
    trainer_type trainer(config,
                         gbrl::rl::shared_actor_critic<ensemble_type>(gbrl::rl::actor_critic_settings_of(config, 4, 2)),
                         gbrl::rl::categorical(2), gbrl::rl::ppo_of(config), env_type{});
    trainer.train();
    const auto& last = trainer.history().back();
    INFO("mean return of the last 100 episodes: " << last.mean_return);
    WARN("PPO CartPole 30k steps on the GPU: mean return " << last.mean_return << " in " << trainer.seconds() << " s");
    // The CPU run of this seed reaches 143.25 (tests/rl/trainers); a random policy averages about 22.
    CHECK(last.mean_return > 80);
}
