// The vectorised environment: per-copy seeds, automatic resets, and which observation is reported where.

#include <catch2/catch.hpp>
#include <gbrl/rl/envs/envs.hpp>

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "support/nan_env.hpp"

namespace {

template <class Observation>
bool row_equals(const gbrl::row_matrix& matrix, gbrl::index_t row, const Observation& observation) {
    if (matrix.cols() != static_cast<gbrl::index_t>(observation.size())) return false;
    for (gbrl::index_t j = 0; j < matrix.cols(); ++j)
        if (matrix(row, j) != observation[static_cast<std::size_t>(j)]) return false;
    return true;
}

} // namespace

TEST_CASE("vector_env seeds copy i with seed + i", "[rl][envs][vector_env]") {
    gbrl::vector_env<gbrl::cartpole> envs(4);
    CHECK(envs.size() == 4);
    const gbrl::row_matrix& obs = envs.reset(7);
    REQUIRE(obs.rows() == 4);
    REQUIRE(obs.cols() == 4);
    for (gbrl::index_t i = 0; i < 4; ++i) {
        gbrl::cartpole single;
        CHECK(row_equals(obs, i, single.reset(7 + static_cast<std::uint64_t>(i))));
    }
    CHECK(obs.row(0) != obs.row(1));
}

TEST_CASE("vector_env matches copies stepped one by one, resets included", "[rl][envs][vector_env]") {
    // Always pushing right topples every pole within a few dozen steps, so copies terminate at
    // different times and each is reset several times.
    using env_type = gbrl::time_limit<gbrl::cartpole>;
    const gbrl::index_t n = 3;
    gbrl::vector_env<env_type> envs(n);
    envs.reset(11);
    std::vector<env_type> singles(static_cast<std::size_t>(n));
    for (gbrl::index_t i = 0; i < n; ++i)
        singles[static_cast<std::size_t>(i)].reset(11 + static_cast<std::uint64_t>(i));

    std::vector<int> actions(static_cast<std::size_t>(n));
    std::vector<double> returns(static_cast<std::size_t>(n), 0.0);
    int resets = 0;
    for (int t = 0; t < 100; ++t) {
        for (gbrl::index_t i = 0; i < n; ++i)
            actions[static_cast<std::size_t>(i)] = (t + static_cast<int>(i)) % 5 == 0 ? 0 : 1;
        const auto& r = envs.step(std::span<const int>(actions));
        std::size_t finished = 0;
        for (gbrl::index_t i = 0; i < n; ++i) {
            auto& single = singles[static_cast<std::size_t>(i)];
            const auto expected = single.step(actions[static_cast<std::size_t>(i)]);
            returns[static_cast<std::size_t>(i)] += expected.reward;
            REQUIRE(r.rewards(i) == expected.reward);
            REQUIRE(r.terminated(i) == expected.terminated);
            REQUIRE(r.truncated(i) == expected.truncated);
            // The step's own observation is always the final one ...
            REQUIRE(row_equals(r.final_observations, i, expected.observation));
            if (expected.terminated || expected.truncated) {
                // ... and a finished copy continues from a fresh episode drawn from its own stream.
                REQUIRE(r.done(i));
                REQUIRE(row_equals(r.observations, i, single.reset()));
                REQUIRE(finished < r.finished.size());
                CHECK(r.finished[finished].env == i);
                CHECK(r.finished[finished].episode_return == returns[static_cast<std::size_t>(i)]);
                CHECK(r.finished[finished].length == static_cast<gbrl::index_t>(returns[static_cast<std::size_t>(i)]));
                returns[static_cast<std::size_t>(i)] = 0;
                ++finished;
                ++resets;
            } else {
                REQUIRE_FALSE(r.done(i));
                REQUIRE(row_equals(r.observations, i, expected.observation));
            }
        }
        CHECK(r.finished.size() == finished);
    }
    CHECK(resets >= 3 * n);
}

TEST_CASE("vector_env keeps the final observation of truncated episodes", "[rl][envs][vector_env]") {
    using env_type = gbrl::time_limit<gbrl::pendulum>;
    gbrl::vector_env<env_type> envs(2, env_type(gbrl::pendulum{}, 3));
    envs.reset(0);
    env_type single(gbrl::pendulum{}, 3);
    single.reset(1); // copy 1's seed
    const std::vector<std::array<float, 1>> actions = {{0.5f}, {-0.5f}};
    double episode_return = 0;
    for (int t = 0; t < 3; ++t) {
        const auto& r = envs.step(actions);
        const auto expected = single.step(actions[1]);
        episode_return += expected.reward;
        CHECK(r.truncated.all() == (t == 2));
        CHECK_FALSE(r.terminated.any());
        CHECK(row_equals(r.final_observations, 1, expected.observation));
        if (t < 2) {
            CHECK(r.finished.empty());
            CHECK(r.observations == r.final_observations);
            continue;
        }
        // The truncated episode's last observation, for bootstrapping, next to the new episode's first.
        const auto next_first = single.reset();
        CHECK(row_equals(r.observations, 1, next_first));
        CHECK(r.observations.row(1) != r.final_observations.row(1));
        REQUIRE(r.finished.size() == 2);
        CHECK(r.finished[1].env == 1);
        CHECK(r.finished[1].length == 3);
        CHECK(r.finished[1].truncated);
        CHECK_FALSE(r.finished[1].terminated);
        CHECK(r.finished[1].episode_return == Approx(episode_return).epsilon(1e-15));
    }
    // The new episodes run: the next step is the first of three again.
    CHECK_FALSE(envs.step(actions).truncated.any());
    CHECK(envs.env(0).elapsed_steps() == 1);
}

TEST_CASE("vector_env resets a terminated copy and leaves the others running", "[rl][envs][vector_env]") {
    gbrl::vector_env<gbrl::time_limit<gbrl::cartpole>> envs(2);
    envs.reset(3);
    envs.set_state(0, {2.39, 1.0, 0.0, 0.0}); // leaves the track in one step
    const std::vector<int> actions = {1, 1};
    const auto& r = envs.step(actions);
    CHECK(r.terminated(0));
    CHECK_FALSE(r.truncated(0));
    CHECK_FALSE(r.done(1));
    CHECK(r.final_observations(0, 0) == static_cast<float>(2.39 + 0.02 * 1.0));
    CHECK(std::abs(r.observations(0, 0)) <= 0.05f); // a fresh reset
    CHECK(r.observations.row(1) == r.final_observations.row(1));
    REQUIRE(r.finished.size() == 1);
    CHECK(r.finished[0].env == 0);
    CHECK(r.finished[0].length == 1);
    CHECK(r.finished[0].episode_return == 1.0);
    CHECK(r.finished[0].terminated);
    CHECK(envs.env(0).elapsed_steps() == 0);
    CHECK(envs.env(1).elapsed_steps() == 1);
}

TEST_CASE("vector_env takes actions as a matrix, one row per copy", "[rl][envs][vector_env]") {
    SECTION("discrete actions as integer values in one column") {
        gbrl::vector_env<gbrl::mountain_car> by_matrix(3), by_span(3);
        by_matrix.reset(5);
        by_span.reset(5);
        gbrl::row_matrix actions(3, 1);
        actions << 0, 1, 2;
        const std::vector<int> same = {0, 1, 2};
        const auto& a = by_matrix.step(actions);
        const auto& b = by_span.step(same);
        CHECK(a.observations == b.observations);
        CHECK(a.rewards == b.rewards);
    }
    SECTION("box actions as rows of components") {
        gbrl::vector_env<gbrl::pendulum> by_matrix(2), by_span(2);
        by_matrix.reset(5);
        by_span.reset(5);
        gbrl::row_matrix actions(2, 1);
        actions << 1.5f, -3.0f;
        const std::vector<std::array<float, 1>> same = {{1.5f}, {-3.0f}};
        const auto& a = by_matrix.step(actions);
        const auto& b = by_span.step(same);
        CHECK(a.observations == b.observations);
        CHECK(a.rewards == b.rewards);
    }
}

TEST_CASE("vector_env refuses bad input before stepping any copy", "[rl][envs][vector_env][errors]") {
    CHECK_THROWS_AS(gbrl::vector_env<gbrl::cartpole>(0), gbrl::value_error);

    gbrl::vector_env<gbrl::cartpole> envs(3);
    const std::vector<int> good = {0, 1, 0};
    CHECK_THROWS_AS(envs.step(good), gbrl::value_error); // before reset
    envs.reset(0);
    const auto before = envs.observations();
    const auto state_0 = envs.env(0).state();

    const std::vector<int> too_few = {0, 1};
    CHECK_THROWS_AS(envs.step(too_few), gbrl::shape_error);
    const std::vector<int> one_bad = {1, 1, 2}; // the last is outside {0, 1}
    CHECK_THROWS_AS(envs.step(one_bad), gbrl::value_error);
    CHECK(envs.env(0).state() == state_0); // copy 0 did not step
    CHECK(envs.observations() == before);

    gbrl::row_matrix matrix(3, 1);
    matrix << 0, 0.5f, 1;
    CHECK_THROWS_AS(envs.step(matrix), gbrl::value_error); // not an integer
    matrix << 0, 1, std::numeric_limits<float>::quiet_NaN();
    CHECK_THROWS_AS(envs.step(matrix), gbrl::value_error);
    matrix << 0, 1, 1e20f;
    CHECK_THROWS_AS(envs.step(matrix), gbrl::value_error);
    CHECK_THROWS_AS(envs.step(gbrl::row_matrix::Zero(3, 2)), gbrl::value_error);
    CHECK_THROWS_AS(envs.step(gbrl::row_matrix::Zero(2, 1)), gbrl::shape_error);
    CHECK(envs.env(0).state() == state_0);
    CHECK_NOTHROW(envs.step(good));
    CHECK_THROWS_AS(envs.set_state(3, {0, 0, 0, 0}), gbrl::value_error);

    gbrl::vector_env<gbrl::pendulum> boxes(2);
    boxes.reset(0);
    CHECK_THROWS_AS(boxes.step(gbrl::row_matrix::Zero(2, 2)), gbrl::value_error);
    const std::vector<std::array<float, 1>> nan_action = {{0.0f}, {std::numeric_limits<float>::quiet_NaN()}};
    CHECK_THROWS_AS(boxes.step(nan_action), gbrl::value_error);
}

TEST_CASE("vector_env names the copy, the column and the step of a non-finite observation", "[rl][envs][vector_env]") {
    gbrl_test::nan_env bad_at_step;
    bad_at_step.bad_seed = 11; // copy 1 of reset(10)
    bad_at_step.bad_step = 3;
    gbrl::vector_env<gbrl_test::nan_env> envs(3, bad_at_step);
    envs.reset(10);
    const std::vector<int> actions = {0, 1, 0};
    envs.step(std::span<const int>(actions));
    envs.step(std::span<const int>(actions));
    CHECK_THROWS_WITH(envs.step(std::span<const int>(actions)),
                      Catch::Contains("NaNAt-v0 (copy 1): observation component 1 is not finite") &&
                          Catch::Contains("returned by step 3 of its episode"));

    gbrl_test::nan_env bad_at_reset;
    bad_at_reset.bad_seed = 12; // copy 2 of reset(10)
    bad_at_reset.bad_step = 0;
    gbrl::vector_env<gbrl_test::nan_env> from_reset(3, bad_at_reset);
    CHECK_THROWS_WITH(from_reset.reset(10), Catch::Contains("(copy 2): observation component 1 is not finite") &&
                                                Catch::Contains("returned by reset()"));
}
