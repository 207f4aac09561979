// The small RL pieces: per-sample gradient clipping, Adam, running moments and reward normalisation.

#include <catch2/catch.hpp>
#include <gbrl/core/rng.hpp>
#include <gbrl/data/matrix.hpp>
#include <gbrl/rl/adam.hpp>
#include <gbrl/rl/gradient_clipping.hpp>
#include <gbrl/rl/trainers/reward_normalizer.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "support/test_support.hpp"

namespace {

using gbrl::index_t;
using gbrl_test::row_norm;

/// Mean and variance of the values together with running_moments' prior: a pseudo-sample of weight
/// 1e-4 with mean 0 and variance 1. Its second moment about the pooled mean m is 1e-4 (1 + m^2).
struct pooled {
    double mean;
    double variance;
};
pooled pooled_with_prior(const std::vector<double>& values) {
    constexpr double k_prior = 1e-4;
    const double count = k_prior + static_cast<double>(values.size());
    double sum = 0;
    for (const double v : values) sum += v;
    const double mean = sum / count;
    double squares = k_prior * (1 + mean * mean);
    for (const double v : values) squares += (v - mean) * (v - mean);
    return {mean, squares / count};
}

} // namespace

TEST_CASE("clip_rows scales rows above the bound to the bound and leaves the others alone", "[rl][clipping]") {
    gbrl::rng random(41);
    constexpr double k_bound = 5.0;
    gbrl::row_matrix g(40, 3);
    for (index_t i = 0; i < g.rows(); ++i)
        for (index_t j = 0; j < 3; ++j)
            g(i, j) = static_cast<float>((2 * random.uniform() - 1) * (i % 2 == 0 ? 2 : 50));
    g.row(0) << 3.0f, 4.0f, 0.0f;     // norm exactly 5: not above the bound
    g.row(1) << 6.0f, 8.0f, 0.0f;     // norm 10: halved
    g.row(2) << 0.0f, 0.0f, 0.0f;     // zero row
    g.row(3) << 1e30f, -1e30f, 1e30f; // huge gradient
    const gbrl::row_matrix original = g;

    gbrl::rl::clip_rows(g, k_bound);
    int n_scaled = 0;
    for (index_t i = 0; i < g.rows(); ++i) {
        const double norm = row_norm(original, i);
        INFO("row " << i << ", norm before " << norm << ", after " << row_norm(g, i));
        if (norm <= k_bound) {
            CHECK(g.row(i) == original.row(i));
            continue;
        }
        ++n_scaled;
        // Each element is the original times bound / norm, rounded once or twice to float: relative
        // error below 2^-23, so the norm is the bound to within 2^-22.
        CHECK(std::abs(row_norm(g, i) - k_bound) <= 0x1p-22 * k_bound);
        for (index_t j = 0; j < 3; ++j) {
            const double expected = original(i, j) * (k_bound / norm);
            CHECK(std::abs(g(i, j) - expected) <= 0x1p-23 * std::abs(expected));
        }
    }
    CHECK(n_scaled > 10);
    CHECK(g.row(1) == (gbrl::row_matrix(1, 3) << 3.0f, 4.0f, 0.0f).finished());

    // A bound of 0 means no clipping.
    gbrl::row_matrix unclipped = original;
    gbrl::rl::clip_rows(unclipped, 0.0);
    CHECK(unclipped == original);

    // One column: the elementwise clamp, up to the rounding of the scale (x * float(1.5 / |x|) may be
    // an ulp away from 1.5).
    gbrl::row_matrix column = original.col(0);
    std::vector<float> values(static_cast<std::size_t>(original.rows()));
    for (index_t i = 0; i < original.rows(); ++i) values[static_cast<std::size_t>(i)] = original(i, 0);
    gbrl::rl::clip_rows(column, 1.5);
    gbrl::rl::clip_values(values, 1.5);
    for (index_t i = 0; i < original.rows(); ++i)
        CHECK(column(i, 0) == Approx(values[static_cast<std::size_t>(i)]).epsilon(0x1p-23));
}

TEST_CASE("clip_values clamps to the bound and does nothing with bound 0", "[rl][clipping]") {
    std::vector<float> g{-5.0f, -1.0f, -0.5f, 0.0f, 0.7f, 1.0f, 3.0f, 1e30f};
    gbrl::rl::clip_values(g, 1.0);
    CHECK(g == std::vector<float>{-1.0f, -1.0f, -0.5f, 0.0f, 0.7f, 1.0f, 1.0f, 1.0f});
    std::vector<float> untouched{-5.0f, 3.0f};
    gbrl::rl::clip_values(untouched, 0.0);
    CHECK(untouched == std::vector<float>{-5.0f, 3.0f});
}

TEST_CASE("adam's first two steps match a hand computation", "[rl][adam]") {
    // beta1 0.9, beta2 0.999, epsilon 1e-8, lr 0.01; parameters (1, -2).
    const gbrl::rl::adam optimizer;
    gbrl::rl::adam_state state;
    std::vector<double> params{1.0, -2.0};

    // Step 1, gradient (0.5, -0.1): m = (0.05, -0.01), v = (2.5e-4, 1e-5); the bias corrections 0.1
    // and 0.001 give m_hat = g and v_hat = g^2, so each parameter moves by lr |g| / (|g| + 1e-8):
    // 1 - 0.01 * 0.5 / 0.50000001 = 0.9900000002 and -2 + 0.01 * 0.1 / 0.10000001 = -1.990000001.
    optimizer.step(params, {0.5, -0.1}, 0.01, state);
    CHECK(state.steps == 1);
    CHECK(state.first_moment[0] == Approx(0.05).epsilon(1e-14));
    CHECK(state.first_moment[1] == Approx(-0.01).epsilon(1e-14));
    CHECK(state.second_moment[0] == Approx(2.5e-4).epsilon(1e-14));
    CHECK(state.second_moment[1] == Approx(1e-5).epsilon(1e-14));
    CHECK(params[0] == Approx(0.9900000002).epsilon(1e-14));
    CHECK(params[1] == Approx(-1.990000001).epsilon(1e-14));

    // Step 2, gradient (-0.3, 0.2): m = 0.9 m + 0.1 g = (0.015, 0.011); v = 0.999 v + 0.001 g^2 =
    // (3.3975e-4, 4.999e-5); corrections 1 - 0.81 = 0.19 and 1 - 0.998001 = 0.001999:
    //   m_hat = (0.0789473684211, 0.0578947368421), v_hat = (0.16995997999, 0.0250075037519),
    //   sqrt(v_hat) = (0.412262028315, 0.158137610175),
    //   step = 0.01 m_hat / (sqrt(v_hat) + 1e-8) = (0.00191498030582, 0.00366103503885),
    //   params = (0.9900000002 - 0.00191498030582, -1.990000001 - 0.00366103503885)
    //          = (0.988085019894, -1.993661036039).
    optimizer.step(params, {-0.3, 0.2}, 0.01, state);
    CHECK(state.steps == 2);
    CHECK(state.first_moment[0] == Approx(0.015).epsilon(1e-13));
    CHECK(state.first_moment[1] == Approx(0.011).epsilon(1e-13));
    CHECK(state.second_moment[0] == Approx(3.3975e-4).epsilon(1e-13));
    CHECK(state.second_moment[1] == Approx(4.999e-5).epsilon(1e-13));
    CHECK(params[0] == Approx(0.988085019894).epsilon(1e-11));
    CHECK(params[1] == Approx(-1.993661036039).epsilon(1e-11));
}

TEST_CASE("running_moments equals the mean and variance of every value seen, with its prior", "[rl][normalizer]") {
    gbrl::rng random(42);
    gbrl::rl::running_moments moments;
    std::vector<double> seen;
    for (const int size : {1, 7, 100, 500, 3, 1000}) {
        std::vector<double> batch;
        for (int k = 0; k < size; ++k) batch.push_back(3 + 4 * (random.uniform() - 0.5) + (size == 3 ? 20 : 0));
        moments.add_batch(batch);
        seen.insert(seen.end(), batch.begin(), batch.end());
        const pooled expected = pooled_with_prior(seen);
        INFO(seen.size() << " values seen");
        CHECK(moments.count == Approx(1e-4 + static_cast<double>(seen.size())).epsilon(1e-14));
        CHECK(moments.mean == Approx(expected.mean).epsilon(1e-11));
        CHECK(moments.variance == Approx(expected.variance).epsilon(1e-11));
        if (seen.size() >= 100) {
            // The prior's weight is 1e-4 / n of the total, so the plain moments agree to about 1e-6
            // relative (the variance also carries the prior's 1 + mean^2 ~ 10 against its ~ 10).
            double mean = 0;
            for (const double v : seen) mean += v;
            mean /= static_cast<double>(seen.size());
            double variance = 0;
            for (const double v : seen) variance += (v - mean) * (v - mean);
            variance /= static_cast<double>(seen.size());
            CHECK(moments.mean == Approx(mean).epsilon(1e-5));
            CHECK(moments.variance == Approx(variance).epsilon(1e-5));
        }
    }
    // An empty batch changes nothing.
    const gbrl::rl::running_moments before = moments;
    moments.add_batch(std::span<const double>{});
    CHECK(moments.count == before.count);
    CHECK(moments.mean == before.mean);
    CHECK(moments.variance == before.variance);
}

TEST_CASE("reward_normalizer scales by the running discounted-return std and resets the return on done",
          "[rl][normalizer]") {
    gbrl::rng random(43);
    constexpr int k_envs = 3;
    constexpr double k_gamma = 0.9;
    gbrl::rl::reward_normalizer normalizer;
    normalizer.gamma = k_gamma;
    normalizer.clip = 10;
    std::vector<double> discounted(k_envs, 0.0);
    std::vector<double> seen; // every discounted return fed to the running moments
    int n_done = 0;
    for (int step = 0; step < 60; ++step) {
        std::vector<double> rewards(k_envs);
        std::vector<std::uint8_t> done(k_envs);
        for (int e = 0; e < k_envs; ++e) {
            rewards[static_cast<std::size_t>(e)] = 3 * random.uniform() - 1;
            done[static_cast<std::size_t>(e)] = random.uniform() < 0.15 ? 1 : 0;
        }
        const std::vector<double> raw = rewards;
        normalizer.normalize(rewards, done);

        for (std::size_t e = 0; e < k_envs; ++e) {
            discounted[e] = k_gamma * discounted[e] + raw[e];
            seen.push_back(discounted[e]);
        }
        const double variance = pooled_with_prior(seen).variance;
        INFO("step " << step);
        CHECK(normalizer.returns.variance == Approx(variance).epsilon(1e-10));
        for (std::size_t e = 0; e < k_envs; ++e) {
            const double expected = std::clamp(raw[e] / std::sqrt(variance + 1e-8), -10.0, 10.0);
            CHECK(rewards[e] == Approx(expected).epsilon(1e-10));
            if (done[e]) {
                ++n_done;
                discounted[e] = 0;
                CHECK(normalizer.discounted[e] == 0.0);
            } else {
                CHECK(normalizer.discounted[e] == Approx(discounted[e]).epsilon(1e-12));
            }
        }
    }
    CHECK(n_done > 5);
}

TEST_CASE("reward_normalizer clips scaled rewards", "[rl][normalizer]") {
    // First batch (100, 100): mean 2 * 100 / 2.0001, variance (1e-4 + 1e4 * 2e-4 / 2.0001) / 2.0001 ~ 0.5,
    // so the scale is about sqrt(2) and 100 becomes 141, clipped to 10.
    gbrl::rl::reward_normalizer normalizer;
    std::vector<double> rewards{100.0, 100.0};
    const std::vector<std::uint8_t> done{0, 0};
    normalizer.normalize(rewards, done);
    CHECK(normalizer.returns.variance == Approx(0.5).epsilon(1e-3));
    CHECK(rewards == std::vector<double>{10.0, 10.0});
    gbrl::rl::reward_normalizer other;
    std::vector<double> negative{-100.0, -100.0};
    other.normalize(negative, done);
    CHECK(negative == std::vector<double>{-10.0, -10.0});
    std::vector<double> small{0.01, -0.02};
    normalizer.normalize(small, done);
    const double scale = 1 / std::sqrt(normalizer.returns.variance + 1e-8);
    CHECK(small[0] == Approx(0.01 * scale).epsilon(1e-12));
    CHECK(small[1] == Approx(-0.02 * scale).epsilon(1e-12));
}
