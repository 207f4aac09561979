// Action distributions: closed-form derivatives against central finite differences, log-probabilities
// and entropies against the textbook formulas, sampling against the distribution, modes, and bad
// discrete actions.
//
// Finite differences are exact in their inputs: every float parameter is a multiple of 2^-10 in
// [-4, 4] and the step is 2^-16, so x +- h is a float with at most 19 significant bits and the
// perturbed point is exactly the one intended; log_prob and entropy then evaluate in double. The
// central difference's error is h^2 / 6 |f'''| (h^2 / 6 = 3.9e-11; |f'''| is below 1 for log-softmax,
// a few for the entropy, 0 for the Gaussian in its mean and 4 z^2 <= 100 in its log std) plus
// rounding of about 1e-16 |f| / h <= 1e-9, so 1e-7 (1 + |g|) leaves a margin of 25 or more.

#include <catch2/catch.hpp>
#include <gbrl/core/error.hpp>
#include <gbrl/core/rng.hpp>
#include <gbrl/rl/distributions/categorical.hpp>
#include <gbrl/rl/distributions/diag_gaussian.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include "support/test_support.hpp"

namespace {

using gbrl_test::fd_close;
using gbrl_test::k_fd_step;
using gbrl_test::on_grid;

std::vector<float> grid_vector(gbrl::rng& random, int n, int lo, int hi) {
    std::vector<float> out(static_cast<std::size_t>(n));
    for (float& x : out) x = on_grid(random, lo, hi);
    return out;
}

/// (f(x + h e_k) - f(x - h e_k)) / 2h with the float parameter k perturbed exactly.
template <class F> double central_difference(std::vector<float> params, std::size_t k, F&& f) {
    const float x = params[k];
    params[k] = x + k_fd_step;
    REQUIRE(static_cast<double>(params[k]) - static_cast<double>(x) == static_cast<double>(k_fd_step));
    const double up = f(params.data());
    params[k] = x - k_fd_step;
    REQUIRE(static_cast<double>(x) - static_cast<double>(params[k]) == static_cast<double>(k_fd_step));
    const double down = f(params.data());
    return (up - down) / (2.0 * static_cast<double>(k_fd_step));
}

/// softmax(z)_a computed the obvious way (logits are small, so no shift is needed).
double softmax(const std::vector<float>& logits, int a) {
    double sum = 0;
    for (const float z : logits) sum += std::exp(static_cast<double>(z));
    return std::exp(static_cast<double>(logits[static_cast<std::size_t>(a)])) / sum;
}

} // namespace

TEST_CASE("categorical log-prob and entropy gradients equal finite differences", "[rl][distributions][categorical]") {
    gbrl::rng random(11);
    for (const int k_actions : {2, 3, 6}) {
        const gbrl::rl::categorical dist(k_actions);
        std::vector<double> analytic(static_cast<std::size_t>(k_actions));
        for (int trial = 0; trial < 20; ++trial) {
            const std::vector<float> logits = grid_vector(random, k_actions, -4, 4);
            for (int a = 0; a < k_actions; ++a) {
                const float action = static_cast<float>(a);
                dist.log_prob_gradient(logits.data(), &action, analytic.data());
                for (std::size_t k = 0; k < analytic.size(); ++k) {
                    const double fd =
                        central_difference(logits, k, [&](const float* z) { return dist.log_prob(z, &action); });
                    INFO("K = " << k_actions << ", action " << a << ", logit " << k);
                    CHECK(fd_close(analytic[k], fd));
                }
            }
            dist.entropy_gradient(logits.data(), analytic.data());
            for (std::size_t k = 0; k < analytic.size(); ++k) {
                const double fd = central_difference(logits, k, [&](const float* z) { return dist.entropy(z); });
                INFO("K = " << k_actions << ", logit " << k);
                CHECK(fd_close(analytic[k], fd));
            }
        }
    }
}

TEST_CASE("gaussian log-prob gradients in the mean and the log std equal finite differences",
          "[rl][distributions][gaussian]") {
    gbrl::rng random(12);
    for (const int dims : {1, 3}) {
        for (const double log_std : {-2.0, -0.5, 0.0, 0.7}) {
            gbrl::rl::diag_gaussian dist(dims, log_std);
            // Distinct log stds per dimension, so a mix-up of dimensions shows.
            for (int k = 0; k < dims; ++k) dist.log_std()[static_cast<std::size_t>(k)] = log_std + 0.25 * k;
            std::vector<double> analytic(static_cast<std::size_t>(dims));
            for (int trial = 0; trial < 20; ++trial) {
                const std::vector<float> mean = grid_vector(random, dims, -2, 2);
                // Actions within about 3 standard deviations, also on the grid.
                std::vector<float> action(static_cast<std::size_t>(dims));
                for (std::size_t k = 0; k < action.size(); ++k) {
                    const double sigma = std::exp(dist.log_std()[k]);
                    const double offset = std::round((6 * random.uniform() - 3) * sigma * 1024) / 1024;
                    action[k] = mean[k] + static_cast<float>(offset);
                }
                INFO("dims " << dims << ", log_std " << log_std << ", trial " << trial);

                dist.log_prob_gradient(mean.data(), action.data(), analytic.data());
                for (std::size_t k = 0; k < analytic.size(); ++k) {
                    const double fd =
                        central_difference(mean, k, [&](const float* mu) { return dist.log_prob(mu, action.data()); });
                    CHECK(fd_close(analytic[k], fd));
                }

                // The entropy does not depend on the mean: its gradient there is 0, as is the difference.
                dist.entropy_gradient(mean.data(), analytic.data());
                for (std::size_t k = 0; k < analytic.size(); ++k) {
                    CHECK(analytic[k] == 0.0);
                    CHECK(central_difference(mean, k, [&](const float* mu) { return dist.entropy(mu); }) == 0.0);
                }

                // log_std is a double parameter vector: perturb a copy of the distribution.
                dist.log_prob_parameter_gradient(mean.data(), action.data(), analytic.data());
                const double h = k_fd_step;
                for (std::size_t k = 0; k < analytic.size(); ++k) {
                    gbrl::rl::diag_gaussian up = dist;
                    gbrl::rl::diag_gaussian down = dist;
                    up.log_std()[k] += h;
                    down.log_std()[k] -= h;
                    const double fd =
                        (up.log_prob(mean.data(), action.data()) - down.log_prob(mean.data(), action.data())) /
                        (up.log_std()[k] - down.log_std()[k]);
                    CHECK(fd_close(analytic[k], fd));
                    // The loss relies on d entropy / d log_std_k = 1.
                    const double fd_entropy =
                        (up.entropy(mean.data()) - down.entropy(mean.data())) / (up.log_std()[k] - down.log_std()[k]);
                    CHECK(fd_entropy == Approx(1.0).epsilon(1e-9));
                }
            }
        }
    }
}

TEST_CASE("categorical log-prob is the log of the softmax and its probabilities sum to one",
          "[rl][distributions][categorical]") {
    gbrl::rng random(13);
    for (const int k_actions : {2, 3, 6}) {
        const gbrl::rl::categorical dist(k_actions);
        for (int trial = 0; trial < 50; ++trial) {
            const std::vector<float> logits = grid_vector(random, k_actions, -4, 4);
            double total = 0;
            double entropy = 0;
            for (int a = 0; a < k_actions; ++a) {
                const float action = static_cast<float>(a);
                const double p = softmax(logits, a);
                CHECK(dist.log_prob(logits.data(), &action) == Approx(std::log(p)).epsilon(1e-12).margin(1e-14));
                total += std::exp(dist.log_prob(logits.data(), &action));
                entropy -= p * std::log(p);
            }
            CHECK(total == Approx(1.0).epsilon(1e-12));
            CHECK(dist.entropy(logits.data()) == Approx(entropy).epsilon(1e-12).margin(1e-14));
        }
        // Large logits must not overflow (log-sum-exp is shifted by the maximum).
        std::vector<float> big(static_cast<std::size_t>(k_actions), 0.0f);
        big[0] = 1000.0f;
        const float zero = 0.0f;
        const float one = 1.0f;
        CHECK(dist.log_prob(big.data(), &zero) == Approx(0.0).margin(1e-12));
        CHECK(dist.log_prob(big.data(), &one) == Approx(-1000.0).epsilon(1e-12));
    }
}

TEST_CASE("gaussian log-prob is the log of the normal density and its entropy the closed form",
          "[rl][distributions][gaussian]") {
    gbrl::rng random(14);
    for (const int dims : {1, 3}) {
        for (const double log_std : {-2.0, -0.5, 0.0, 0.7}) {
            gbrl::rl::diag_gaussian dist(dims, log_std);
            for (int k = 0; k < dims; ++k) dist.log_std()[static_cast<std::size_t>(k)] = log_std - 0.3 * k;
            for (int trial = 0; trial < 20; ++trial) {
                const std::vector<float> mean = grid_vector(random, dims, -2, 2);
                // Within 4 standard deviations, so the density does not underflow.
                std::vector<float> action(mean);
                for (std::size_t k = 0; k < action.size(); ++k)
                    action[k] += static_cast<float>((8 * random.uniform() - 4) * std::exp(dist.log_std()[k]));
                double density = 1;
                double entropy = 0;
                for (std::size_t k = 0; k < mean.size(); ++k) {
                    const double sigma = std::exp(dist.log_std()[k]);
                    const double d = static_cast<double>(action[k]) - mean[k];
                    density *= std::exp(-d * d / (2 * sigma * sigma)) / (sigma * std::sqrt(2 * std::numbers::pi));
                    entropy += 0.5 * std::log(2 * std::numbers::pi * std::numbers::e * sigma * sigma);
                }
                INFO("dims " << dims << ", log_std " << log_std << ", trial " << trial);
                CHECK(dist.log_prob(mean.data(), action.data()) == Approx(std::log(density)).epsilon(1e-12));
                CHECK(dist.entropy(mean.data()) == Approx(entropy).epsilon(1e-12).margin(1e-14));
            }
        }
    }
}

TEST_CASE("categorical sampling frequencies match the softmax probabilities", "[rl][distributions][categorical]") {
    gbrl::rng random(15);
    constexpr int k_draws = 20000;
    for (const int k_actions : {2, 3, 6}) {
        const gbrl::rl::categorical dist(k_actions);
        const std::vector<float> logits = grid_vector(random, k_actions, -2, 2);
        std::vector<int> counts(static_cast<std::size_t>(k_actions), 0);
        gbrl::rng sampler(100 + static_cast<std::uint64_t>(k_actions));
        for (int draw = 0; draw < k_draws; ++draw) {
            float action = -1;
            dist.sample(logits.data(), sampler, &action);
            const int a = static_cast<int>(action);
            REQUIRE(static_cast<float>(a) == action);
            REQUIRE(a >= 0);
            REQUIRE(a < k_actions);
            ++counts[static_cast<std::size_t>(a)];
        }
        for (int a = 0; a < k_actions; ++a) {
            const double p = softmax(logits, a);
            const double frequency = counts[static_cast<std::size_t>(a)] / static_cast<double>(k_draws);
            const double standard_error = std::sqrt(p * (1 - p) / k_draws);
            INFO("K = " << k_actions << ", action " << a << ": p " << p << ", frequency " << frequency);
            CHECK(std::abs(frequency - p) <= 4 * standard_error);
        }
    }
}

TEST_CASE("gaussian samples have the distribution's mean and standard deviation", "[rl][distributions][gaussian]") {
    constexpr int k_draws = 20000;
    gbrl::rl::diag_gaussian dist(3, 0.0);
    dist.log_std() = {-1.0, 0.0, 0.5};
    const std::vector<float> mean{0.5f, -1.0f, 2.0f};
    gbrl::rng sampler(16);
    std::vector<double> sum(3, 0.0);
    std::vector<double> sum_squares(3, 0.0);
    std::vector<float> action(3);
    for (int draw = 0; draw < k_draws; ++draw) {
        dist.sample(mean.data(), sampler, action.data());
        for (std::size_t k = 0; k < 3; ++k) {
            sum[k] += action[k];
            sum_squares[k] += static_cast<double>(action[k]) * action[k];
        }
    }
    for (std::size_t k = 0; k < 3; ++k) {
        const double sigma = std::exp(dist.log_std()[k]);
        const double sample_mean = sum[k] / k_draws;
        const double sample_std = std::sqrt(sum_squares[k] / k_draws - sample_mean * sample_mean);
        INFO("dimension " << k << ": mean " << sample_mean << ", std " << sample_std);
        CHECK(std::abs(sample_mean - mean[k]) <= 4 * sigma / std::sqrt(k_draws));
        CHECK(std::abs(sample_std - sigma) <= 4 * sigma / std::sqrt(2.0 * k_draws));
    }
}

TEST_CASE("the mode is the argmax of the logits and the gaussian mean", "[rl][distributions]") {
    gbrl::rng random(17);
    for (const int k_actions : {2, 3, 6}) {
        const gbrl::rl::categorical dist(k_actions);
        for (int trial = 0; trial < 30; ++trial) {
            std::vector<float> logits = grid_vector(random, k_actions, -4, 4);
            const auto best = static_cast<std::size_t>(random.below(static_cast<std::uint64_t>(k_actions)));
            logits[best] = 4.5f; // above every other logit
            float action = -1;
            dist.mode(logits.data(), &action);
            CHECK(action == static_cast<float>(best));
        }
    }
    gbrl::rl::diag_gaussian gaussian(3, -1.0);
    const std::vector<float> mean{0.25f, -3.5f, 7.0f};
    std::vector<float> action(3, 0.0f);
    gaussian.mode(mean.data(), action.data());
    CHECK(action == mean);
}

TEST_CASE("a categorical action outside 0..K-1 or not an integer throws value_error",
          "[rl][distributions][categorical]") {
    const gbrl::rl::categorical dist(3);
    const std::vector<float> logits{0.5f, -1.0f, 2.0f};
    std::vector<double> gradient(3);
    for (const float bad : {-1.0f, 3.0f, 4.0f, 1.5f, 0.5f, -0.5f, 2.999f, 1e10f, -1e10f,
                            std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN()}) {
        INFO("action " << bad);
        CHECK_THROWS_AS(dist.log_prob(logits.data(), &bad), gbrl::value_error);
        CHECK_THROWS_AS(dist.log_prob_gradient(logits.data(), &bad, gradient.data()), gbrl::value_error);
    }
    for (const float good : {0.0f, 1.0f, 2.0f}) CHECK_NOTHROW(dist.log_prob(logits.data(), &good));
    CHECK_THROWS_AS(gbrl::rl::categorical(1), gbrl::value_error);
    CHECK_THROWS_AS(gbrl::rl::diag_gaussian(0, 0.0), gbrl::value_error);
    CHECK_THROWS_AS(gbrl::rl::diag_gaussian(2, std::numeric_limits<double>::quiet_NaN()), gbrl::value_error);
}

TEST_CASE("categorical evaluate gives the separate calls' numbers bit for bit", "[rl][distributions][categorical]") {
    gbrl::rng random(17);
    for (int trial = 0; trial < 200; ++trial) {
        const int k = 2 + static_cast<int>(random.below(9));
        const gbrl::rl::categorical dist(k);
        std::vector<float> logits(static_cast<std::size_t>(k));
        for (float& z : logits) z = static_cast<float>(20.0 * random.uniform() - 10.0);
        const float action = static_cast<float>(random.below(static_cast<std::uint64_t>(k)));
        std::vector<double> d_log_prob(logits.size()), d_entropy(logits.size());
        std::vector<double> separate_log_prob(logits.size()), separate_entropy(logits.size());
        double log_prob = 0, entropy = 0;
        dist.evaluate(logits.data(), &action, log_prob, entropy, d_log_prob.data(), d_entropy.data());
        dist.log_prob_gradient(logits.data(), &action, separate_log_prob.data());
        dist.entropy_gradient(logits.data(), separate_entropy.data());
        CHECK(log_prob == dist.log_prob(logits.data(), &action));
        CHECK(entropy == dist.entropy(logits.data()));
        CHECK(d_log_prob == separate_log_prob);
        CHECK(d_entropy == separate_entropy);
    }
    const gbrl::rl::categorical dist(3);
    const float logits[3] = {0, 0, 0};
    const float bad = 3;
    double log_prob = 0, entropy = 0, a[3], b[3];
    CHECK_THROWS_AS(dist.evaluate(logits, &bad, log_prob, entropy, a, b), gbrl::value_error);
}
