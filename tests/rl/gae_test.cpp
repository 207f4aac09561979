// Generalised advantage estimation: a rollout worked out by hand, the lambda = 1 (discounted return)
// and lambda = 0 (one-step TD error) special cases against direct formulas, and bad sizes.

#include <catch2/catch.hpp>
#include <gbrl/core/error.hpp>
#include <gbrl/core/rng.hpp>
#include <gbrl/rl/buffers/gae.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace {

/// A random rollout, step-major, with episode starts of probability 0.2 (also after the last step).
struct rollout {
    int n_envs = 0;
    int n_steps = 0;
    std::vector<double> rewards;
    std::vector<double> values;
    std::vector<std::uint8_t> episode_starts;
    std::vector<double> last_values;
    std::vector<std::uint8_t> last_episode_starts;

    [[nodiscard]] std::size_t at(int t, int e) const { return static_cast<std::size_t>(t * n_envs + e); }
};

rollout random_rollout(gbrl::rng& random, int n_envs, int n_steps) {
    rollout r;
    r.n_envs = n_envs;
    r.n_steps = n_steps;
    const auto total = static_cast<std::size_t>(n_envs * n_steps);
    for (std::size_t i = 0; i < total; ++i) {
        r.rewards.push_back(4 * random.uniform() - 2);
        r.values.push_back(4 * random.uniform() - 2);
        r.episode_starts.push_back(random.uniform() < 0.2 ? 1 : 0);
    }
    for (int e = 0; e < n_envs; ++e) {
        r.last_values.push_back(4 * random.uniform() - 2);
        r.last_episode_starts.push_back(random.uniform() < 0.2 ? 1 : 0);
    }
    return r;
}

/// Whether the observation after step t of environment e begins a new episode.
bool ends_after(const rollout& r, int t, int e) {
    return t + 1 == r.n_steps ? r.last_episode_starts[static_cast<std::size_t>(e)] != 0
                              : r.episode_starts[r.at(t + 1, e)] != 0;
}

/// V of the observation after step t of environment e.
double next_value(const rollout& r, int t, int e) {
    return t + 1 == r.n_steps ? r.last_values[static_cast<std::size_t>(e)] : r.values[r.at(t + 1, e)];
}

void run_gae(const rollout& r, double gamma, double lambda, std::vector<double>& advantages,
             std::vector<double>& returns) {
    advantages.assign(r.rewards.size(), -1e300);
    returns.assign(r.rewards.size(), -1e300);
    gbrl::rl::compute_gae(r.rewards, r.values, r.episode_starts, r.last_values, r.last_episode_starts, r.n_envs, gamma,
                          lambda, advantages, returns);
}

} // namespace

TEST_CASE("gae matches a rollout computed by hand", "[rl][gae]") {
    // 2 environments x 4 steps, index t * 2 + e; gamma 0.9, lambda 0.8, so gamma * lambda = 0.72.
    // Environment 0 terminates after step 1 (episode_starts marks step 2's observation) and is
    // bootstrapped from last_values[0] = 0.6 after step 3. Environment 1 is truncated at step 3: its
    // reward 2.8 = 1 + 0.9 * V(final observation) with V(final) = 2, and last_episode_starts[1] = 1,
    // so last_values[1] = 5 (the value of the reset observation) must not be used.
    const std::vector<double> rewards{1.0, 0.5, 0.0, 1.0, 2.0, 1.0, 1.0, 2.8};
    const std::vector<double> values{0.5, 1.0, 1.0, 0.8, 0.2, 1.2, 0.4, 1.5};
    const std::vector<std::uint8_t> episode_starts{1, 1, 0, 0, 1, 0, 0, 0};
    const std::vector<double> last_values{0.6, 5.0};
    const std::vector<std::uint8_t> last_episode_starts{0, 1};
    // Environment 0, backwards:
    //   t = 3: delta = 1 + 0.9 * 0.6 - 0.4 = 1.14                  A = 1.14
    //   t = 2: delta = 2 + 0.9 * 0.4 - 0.2 = 2.16                  A = 2.16 + 0.72 * 1.14 = 2.9808
    //   t = 1: episode ends: delta = 0 - 1.0 = -1                   A = -1
    //   t = 0: delta = 1 + 0.9 * 1.0 - 0.5 = 1.4                   A = 1.4 + 0.72 * (-1) = 0.68
    // Environment 1, backwards:
    //   t = 3: episode ends: delta = 2.8 - 1.5 = 1.3                A = 1.3
    //   t = 2: delta = 1 + 0.9 * 1.5 - 1.2 = 1.15                  A = 1.15 + 0.72 * 1.3 = 2.086
    //   t = 1: delta = 1 + 0.9 * 1.2 - 0.8 = 1.28                  A = 1.28 + 0.72 * 2.086 = 2.78192
    //   t = 0: delta = 0.5 + 0.9 * 0.8 - 1.0 = 0.22                A = 0.22 + 0.72 * 2.78192 = 2.2229824
    // Returns are A + V.
    const std::vector<double> expected_advantages{0.68, 2.2229824, -1.0, 2.78192, 2.9808, 2.086, 1.14, 1.3};
    const std::vector<double> expected_returns{1.18, 3.2229824, 0.0, 3.58192, 3.1808, 3.286, 1.54, 2.8};

    std::vector<double> advantages(8, -1e300);
    std::vector<double> returns(8, -1e300);
    gbrl::rl::compute_gae(rewards, values, episode_starts, last_values, last_episode_starts, 2, 0.9, 0.8, advantages,
                          returns);
    for (std::size_t i = 0; i < 8; ++i) {
        INFO("step " << i / 2 << ", environment " << i % 2);
        CHECK(advantages[i] == Approx(expected_advantages[i]).epsilon(1e-12).margin(1e-12));
        CHECK(returns[i] == Approx(expected_returns[i]).epsilon(1e-12).margin(1e-12));
    }
}

TEST_CASE("gae with lambda 1 gives the discounted return within the episode, bootstrapped at the rollout's end",
          "[rl][gae]") {
    gbrl::rng random(31);
    const rollout r = random_rollout(random, 3, 12);
    const double gamma = 0.95;
    std::vector<double> advantages;
    std::vector<double> returns;
    run_gae(r, gamma, 1.0, advantages, returns);
    int n_bootstrapped = 0;
    for (int e = 0; e < r.n_envs; ++e) {
        for (int t = 0; t < r.n_steps; ++t) {
            // sum_k gamma^k r_{t+k} until the episode ends, plus gamma^n V(last) if the rollout ends first.
            double expected = 0;
            double discount = 1;
            int u = t;
            for (;; ++u) {
                expected += discount * r.rewards[r.at(u, e)];
                discount *= gamma;
                if (ends_after(r, u, e)) break;
                if (u + 1 == r.n_steps) {
                    expected += discount * r.last_values[static_cast<std::size_t>(e)];
                    ++n_bootstrapped;
                    break;
                }
            }
            INFO("step " << t << ", environment " << e);
            CHECK(returns[r.at(t, e)] == Approx(expected).epsilon(1e-12).margin(1e-12));
            CHECK(advantages[r.at(t, e)] == Approx(expected - r.values[r.at(t, e)]).epsilon(1e-12).margin(1e-12));
        }
    }
    CHECK(n_bootstrapped > 0);
}

TEST_CASE("gae with lambda 0 gives the one-step TD error", "[rl][gae]") {
    gbrl::rng random(32);
    const rollout r = random_rollout(random, 3, 12);
    const double gamma = 0.9;
    std::vector<double> advantages;
    std::vector<double> returns;
    run_gae(r, gamma, 0.0, advantages, returns);
    int n_ends = 0;
    for (int e = 0; e < r.n_envs; ++e) {
        for (int t = 0; t < r.n_steps; ++t) {
            const bool ends = ends_after(r, t, e);
            n_ends += ends ? 1 : 0;
            const double td = r.rewards[r.at(t, e)] + (ends ? 0.0 : gamma * next_value(r, t, e)) - r.values[r.at(t, e)];
            INFO("step " << t << ", environment " << e);
            CHECK(advantages[r.at(t, e)] == Approx(td).epsilon(1e-12).margin(1e-12));
            CHECK(returns[r.at(t, e)] == Approx(td + r.values[r.at(t, e)]).epsilon(1e-12).margin(1e-12));
        }
    }
    CHECK(n_ends > 0);
}

TEST_CASE("gae rejects inconsistent rollout sizes with shape_error", "[rl][gae]") {
    const std::vector<double> six(6, 0.5);
    const std::vector<double> five(5, 0.5);
    const std::vector<std::uint8_t> starts6(6, 0);
    const std::vector<std::uint8_t> starts5(5, 0);
    const std::vector<double> two(2, 0.0);
    const std::vector<double> three(3, 0.0);
    const std::vector<std::uint8_t> last2(2, 0);
    const std::vector<std::uint8_t> last3(3, 0);
    std::vector<double> out6a(6);
    std::vector<double> out6b(6);
    std::vector<double> out5(5);
    using gbrl::rl::compute_gae;
    // The consistent call (3 steps x 2 environments) works.
    CHECK_NOTHROW(compute_gae(six, six, starts6, two, last2, 2, 0.99, 0.95, out6a, out6b));
    // 6 transitions do not divide into 4 environments; no environments at all.
    CHECK_THROWS_AS(compute_gae(six, six, starts6, std::vector<double>(4), std::vector<std::uint8_t>(4), 4, 0.99, 0.95,
                                out6a, out6b),
                    gbrl::shape_error);
    CHECK_THROWS_AS(compute_gae(six, six, starts6, two, last2, 0, 0.99, 0.95, out6a, out6b), gbrl::shape_error);
    // One array of the wrong length at a time.
    CHECK_THROWS_AS(compute_gae(six, five, starts6, two, last2, 2, 0.99, 0.95, out6a, out6b), gbrl::shape_error);
    CHECK_THROWS_AS(compute_gae(six, six, starts5, two, last2, 2, 0.99, 0.95, out6a, out6b), gbrl::shape_error);
    CHECK_THROWS_AS(compute_gae(six, six, starts6, three, last2, 2, 0.99, 0.95, out6a, out6b), gbrl::shape_error);
    CHECK_THROWS_AS(compute_gae(six, six, starts6, two, last3, 2, 0.99, 0.95, out6a, out6b), gbrl::shape_error);
    CHECK_THROWS_AS(compute_gae(six, six, starts6, two, last2, 2, 0.99, 0.95, out5, out6b), gbrl::shape_error);
    CHECK_THROWS_AS(compute_gae(six, six, starts6, two, last2, 2, 0.99, 0.95, out6a, out5), gbrl::shape_error);
}
