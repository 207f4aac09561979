// The environments one by one: hand-checked steps of Acrobot and MountainCarContinuous (which have no
// reference trajectories), reset distributions, time limits, the registry, and every bad-input path.

#include <catch2/catch.hpp>
#include <gbrl/rl/envs/envs.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <type_traits>
#include <vector>

namespace {

constexpr double k_pi = std::numbers::pi;

using all_environments =
    std::tuple<gbrl::cartpole, gbrl::acrobot, gbrl::mountain_car, gbrl::mountain_car_continuous, gbrl::pendulum>;

static_assert(gbrl::environment<gbrl::cartpole>);
static_assert(gbrl::environment<gbrl::acrobot>);
static_assert(gbrl::environment<gbrl::mountain_car>);
static_assert(gbrl::environment<gbrl::mountain_car_continuous>);
static_assert(gbrl::environment<gbrl::pendulum>);
static_assert(gbrl::environment<gbrl::time_limit<gbrl::pendulum>>);
static_assert(gbrl::has_discrete_actions<gbrl::acrobot> && !gbrl::has_discrete_actions<gbrl::pendulum>);
static_assert(gbrl::observation_size<gbrl::acrobot> == 6 && gbrl::observation_size<gbrl::pendulum> == 3);

/// Everything an environment needs but set_state(): an environment, but not a settable one.
struct no_set_state {
    static constexpr std::string_view k_id = "NoSetState-v0";
    using action_type = int;
    using state_type = std::array<double, 1>;
    using observation_type = std::array<float, 1>;
    static gbrl::discrete_space action_space() { return {2}; }
    static gbrl::box_space observation_space() { return {{0}, {1}, {1}}; }
    observation_type reset(std::uint64_t) { return {}; }
    observation_type reset() { return {}; }
    gbrl::step_result<observation_type> step(int) { return {}; }
    state_type state() const { return {}; }
};
static_assert(gbrl::environment<no_set_state> && !gbrl::settable_environment<no_set_state>);
static_assert(gbrl::settable_environment<gbrl::cartpole> &&
              gbrl::settable_environment<gbrl::time_limit<gbrl::cartpole>>);

/// Everything an environment needs but step(): not an environment.
struct no_step {
    static constexpr std::string_view k_id = "NoStep-v0";
    using action_type = int;
    using observation_type = std::array<float, 1>;
    static gbrl::discrete_space action_space() { return {2}; }
    static gbrl::box_space observation_space() { return {{0}, {1}, {1}}; }
    observation_type reset(std::uint64_t) { return {}; }
    observation_type reset() { return {}; }
};
static_assert(!gbrl::environment<no_step>);

/// Categorical columns without categorical_space(): not an environment.
struct mixed_without_space {
    static constexpr std::string_view k_id = "MixedWithoutSpace-v0";
    using action_type = int;
    using observation_type = gbrl::mixed_observation<1, 2>;
    static gbrl::discrete_space action_space() { return {2}; }
    static gbrl::box_space observation_space() { return {{0}, {1}, {1}}; }
    observation_type reset(std::uint64_t) { return {}; }
    observation_type reset() { return {}; }
    gbrl::step_result<observation_type> step(int) { return {}; }
};
static_assert(!gbrl::environment<mixed_without_space>);
static_assert(!gbrl::environment<int>);

/// The acrobot written independently of Gymnasium's elimination: the manipulator equation
/// M(q) q'' + c(q, q') + g(q) = (0, tau) solved by Cramer's rule (Spong 1995, "The swing up control
/// problem for the Acrobot"), with a textbook RK4 step.
struct acrobot_model {
    static std::array<double, 4> derivatives(const std::array<double, 4>& s, double tau) {
        const double m1 = 1, m2 = 1, l1 = 1, lc1 = 0.5, lc2 = 0.5, i1 = 1, i2 = 1, g = 9.8;
        const auto [q1, q2, dq1, dq2] = s;
        const double m11 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * std::cos(q2)) + i1 + i2;
        const double m12 = m2 * (lc2 * lc2 + l1 * lc2 * std::cos(q2)) + i2;
        const double m22 = m2 * lc2 * lc2 + i2;
        const double h = m2 * l1 * lc2 * std::sin(q2);
        const double b1 = h * dq2 * dq2 + 2 * h * dq1 * dq2 - (m1 * lc1 + m2 * l1) * g * std::sin(q1) -
                          m2 * lc2 * g * std::sin(q1 + q2);
        const double b2 = tau - h * dq1 * dq1 - m2 * lc2 * g * std::sin(q1 + q2);
        const double det = m11 * m22 - m12 * m12;
        return {dq1, dq2, (b1 * m22 - m12 * b2) / det, (m11 * b2 - m12 * b1) / det};
    }

    /// One 0.2 s step, the angles wrapped into [-pi, pi) and the velocities clipped.
    static std::array<double, 4> step(const std::array<double, 4>& s, double tau) {
        const double h = 0.2;
        auto plus = [&](const std::array<double, 4>& k, double f) {
            std::array<double, 4> y{};
            for (int i = 0; i < 4; ++i) y[i] = s[i] + f * k[i];
            return y;
        };
        const auto k1 = derivatives(s, tau);
        const auto k2 = derivatives(plus(k1, h / 2), tau);
        const auto k3 = derivatives(plus(k2, h / 2), tau);
        const auto k4 = derivatives(plus(k3, h), tau);
        std::array<double, 4> y{};
        for (int i = 0; i < 4; ++i) y[i] = s[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
        for (int i = 0; i < 2; ++i) y[i] -= 2 * k_pi * std::floor((y[i] + k_pi) / (2 * k_pi));
        y[2] = std::clamp(y[2], -4 * k_pi, 4 * k_pi);
        y[3] = std::clamp(y[3], -9 * k_pi, 9 * k_pi);
        return y;
    }
};

template <std::size_t N> bool is_float_valued(const std::array<double, N>& state) {
    for (double x : state)
        if (double{static_cast<float>(x)} != x) return false;
    return true;
}

} // namespace

// ---------------------------------------------------------------------------------------------- Acrobot

TEST_CASE("Acrobot follows the manipulator equations of the two-link arm for several steps", "[rl][envs][acrobot]") {
    gbrl::acrobot env;
    std::array<double, 4> expected = {0.3, -0.2, 0.5, -1.0};
    env.set_state(expected);
    const std::array<int, 10> actions = {2, 2, 0, 1, 2, 0, 0, 1, 2, 2};
    for (int action : actions) {
        const auto result = env.step(action);
        expected = acrobot_model::step(expected, action - 1.0);
        for (int i = 0; i < 4; ++i) CHECK(env.state()[i] == Approx(expected[i]).margin(1e-9));
        const std::array<double, 6> observed = {std::cos(expected[0]), std::sin(expected[0]), std::cos(expected[1]),
                                                std::sin(expected[1]), expected[2],           expected[3]};
        for (int i = 0; i < 6; ++i) CHECK(result.observation[i] == Approx(observed[i]).margin(1e-6));
        const bool up = -std::cos(expected[0]) - std::cos(expected[0] + expected[1]) > 1;
        CHECK(result.terminated == up);
        CHECK(result.reward == (up ? 0.0 : -1.0));
        CHECK_FALSE(result.truncated);
        if (up) break;
    }
}

TEST_CASE("Acrobot hanging at rest without torque stays at rest", "[rl][envs][acrobot]") {
    gbrl::acrobot env;
    const auto first = env.set_state({0, 0, 0, 0});
    CHECK(first == gbrl::acrobot::observation_type{1, 0, 1, 0, 0, 0});
    const auto result = env.step(1);
    // Gymnasium writes sin(theta) as cos(theta - pi / 2), which is 6e-17 at theta = 0, not 0: the arm
    // drifts by that much, as it does in Gymnasium.
    const gbrl::acrobot::observation_type rest = {1, 0, 1, 0, 0, 0};
    for (std::size_t i = 0; i < rest.size(); ++i) CHECK(result.observation[i] == Approx(rest[i]).margin(1e-14));
    CHECK(result.reward == -1.0);
    CHECK_FALSE(result.terminated);
    // A torque moves the second link one way and the first the other.
    env.step(2);
    CHECK(env.state()[3] > 1e-3);
    CHECK(env.state()[2] < -1e-3);
}

TEST_CASE("Acrobot wraps its angles and clips its velocities as Gymnasium does", "[rl][envs][acrobot]") {
    gbrl::acrobot env;
    SECTION("an angle that passes pi comes back from -pi") {
        const std::array<double, 4> start = {3.0, 0.0, 3.0, 0.0};
        env.set_state(start);
        env.step(1);
        CHECK(env.state()[0] < 0);
        CHECK(env.state()[0] >= -k_pi);
        CHECK(env.state()[0] == Approx(acrobot_model::step(start, 0)[0]).margin(1e-9));
    }
    SECTION("velocities beyond 4 pi and 9 pi are clipped to exactly those bounds") {
        const std::array<double, 4> start = {0.0, 0.0, 20.0, -40.0};
        // Without the clip the model would be past both bounds; the clip is what the check sees.
        auto unclipped = acrobot_model::derivatives(start, 0);
        REQUIRE(start[2] + 0.2 * unclipped[2] > 4 * k_pi);
        const auto result = env.set_state(start);
        CHECK(result[4] == 20.0f);
        const auto r = env.step(1);
        CHECK(env.state()[2] == gbrl::acrobot::k_max_velocity_1);
        CHECK(env.state()[3] == -gbrl::acrobot::k_max_velocity_2);
        CHECK(gbrl::acrobot::observation_space().contains(r.observation));
    }
}

TEST_CASE("Acrobot terminates with reward 0 once the tip is above the bar", "[rl][envs][acrobot]") {
    gbrl::acrobot env;
    env.set_state({k_pi - 0.01, 0, 0, 0}); // standing straight up: the tip two lengths above the joint
    const auto result = env.step(1);
    CHECK(result.terminated);
    CHECK(result.reward == 0.0);
    CHECK_THROWS_AS(env.step(1), gbrl::value_error);
}

TEST_CASE("Acrobot resets uniformly between -0.1 and 0.1 rounded to float", "[rl][envs][acrobot][reset]") {
    gbrl::acrobot env;
    double sum = 0, low = 1, high = -1;
    const int n = 2000;
    for (int seed = 0; seed < n; ++seed) {
        const auto obs = env.reset(static_cast<std::uint64_t>(seed));
        REQUIRE(gbrl::acrobot::observation_space().contains(obs));
        REQUIRE(is_float_valued(env.state()));
        for (double x : env.state()) {
            REQUIRE(std::abs(x) <= 0.1);
            sum += x;
            low = std::min(low, x);
            high = std::max(high, x);
        }
    }
    CHECK(std::abs(sum / (4 * n)) < 0.005);
    CHECK(low < -0.099);
    CHECK(high > 0.099);
}

// ------------------------------------------------------------------------------ MountainCarContinuous

TEST_CASE("MountainCarContinuous steps by hand from rest at the valley floor", "[rl][envs][mountain_car_continuous]") {
    gbrl::mountain_car_continuous env;
    env.set_state({-0.5, 0.0});

    // Step 1: from the double state given.
    double velocity = 0.5 * 0.0015 - 0.0025 * std::cos(3 * -0.5);
    double position = -0.5 + velocity;
    auto r = env.step(std::array<float, 1>{0.5f});
    CHECK(r.observation == std::array<float, 2>{static_cast<float>(position), static_cast<float>(velocity)});
    CHECK(r.reward == Approx(-0.025).margin(1e-15));
    CHECK_FALSE(r.terminated);
    // Gymnasium keeps the state as float32 after a step.
    CHECK(env.state() == std::array<double, 2>{static_cast<float>(position), static_cast<float>(velocity)});

    // Step 2: from the rounded state, a push of -1.
    position = static_cast<float>(position);
    velocity = static_cast<float>(velocity);
    velocity += -1.0 * 0.0015 - 0.0025 * std::cos(3 * position);
    position += velocity;
    r = env.step(std::array<float, 1>{-1.0f});
    CHECK(r.observation == std::array<float, 2>{static_cast<float>(position), static_cast<float>(velocity)});
    CHECK(r.reward == Approx(-0.1).margin(1e-15));
}

TEST_CASE("MountainCarContinuous clips the force but charges the action as given",
          "[rl][envs][mountain_car_continuous]") {
    gbrl::mountain_car_continuous clipped, bounded;
    clipped.set_state({-0.3, 0.01});
    bounded.set_state({-0.3, 0.01});
    const auto r = clipped.step(std::array<float, 1>{2.0f});
    const auto b = bounded.step(std::array<float, 1>{1.0f});
    CHECK(r.observation == b.observation);
    CHECK(r.reward == Approx(-0.4).margin(1e-15));
    CHECK(b.reward == Approx(-0.1).margin(1e-15));
    const double velocity = 0.01 + 1.0 * 0.0015 - 0.0025 * std::cos(3 * -0.3);
    CHECK(r.observation[1] == static_cast<float>(velocity));
}

TEST_CASE("MountainCarContinuous pays 100 at the flag and stops at the walls", "[rl][envs][mountain_car_continuous]") {
    gbrl::mountain_car_continuous env;
    SECTION("reaching position 0.45 with velocity >= 0 terminates with 100 minus the action cost") {
        env.set_state({0.44, 0.02});
        const auto r = env.step(std::array<float, 1>{0.5f});
        CHECK(r.terminated);
        CHECK(r.reward == Approx(100.0 - 0.025).margin(1e-12));
        CHECK_THROWS_AS(env.step(std::array<float, 1>{0.0f}), gbrl::value_error);
    }
    SECTION("the left wall clips the position and zeroes a leftward velocity") {
        env.set_state({-1.19, -0.05});
        const auto r = env.step(std::array<float, 1>{-1.0f});
        CHECK(r.observation == std::array<float, 2>{-1.2f, 0.0f});
        CHECK_FALSE(r.terminated);
    }
    SECTION("the speed is clipped to 0.07") {
        env.set_state({-0.9, 0.0699}); // downhill: 0.0699 + 0.0015 - 0.0025 cos(-2.7) > 0.07
        const auto r = env.step(std::array<float, 1>{1.0f});
        CHECK(r.observation[1] == 0.07f);
        CHECK(r.observation[0] == static_cast<float>(-0.9 + 0.07));
    }
}

TEST_CASE("MountainCarContinuous resets its position uniformly between -0.6 and -0.4 at rest",
          "[rl][envs][mountain_car_continuous][reset]") {
    gbrl::mountain_car_continuous env;
    double sum = 0;
    const int n = 2000;
    for (int seed = 0; seed < n; ++seed) {
        env.reset(static_cast<std::uint64_t>(seed));
        REQUIRE(env.state()[0] >= -0.6);
        REQUIRE(env.state()[0] < -0.4);
        REQUIRE(env.state()[1] == 0.0);
        sum += env.state()[0];
    }
    CHECK(sum / n == Approx(-0.5).margin(0.005));
}

// -------------------------------------------------------------------------- the other three, briefly

TEST_CASE("CartPole, MountainCar and Pendulum reset inside Gymnasium's bounds", "[rl][envs][reset]") {
    const int n = 2000;
    SECTION("CartPole: every component uniform in [-0.05, 0.05]") {
        gbrl::cartpole env;
        double sum = 0, low = 1, high = -1;
        for (int seed = 0; seed < n; ++seed) {
            REQUIRE(gbrl::cartpole::observation_space().contains(env.reset(static_cast<std::uint64_t>(seed))));
            for (double x : env.state()) {
                REQUIRE(std::abs(x) <= 0.05);
                sum += x;
                low = std::min(low, x);
                high = std::max(high, x);
            }
        }
        CHECK(std::abs(sum / (4 * n)) < 0.0025);
        CHECK(low < -0.049);
        CHECK(high > 0.049);
    }
    SECTION("MountainCar: position uniform in [-0.6, -0.4], velocity 0") {
        gbrl::mountain_car env;
        double sum = 0;
        for (int seed = 0; seed < n; ++seed) {
            env.reset(static_cast<std::uint64_t>(seed));
            REQUIRE(env.state()[0] >= -0.6);
            REQUIRE(env.state()[0] < -0.4);
            REQUIRE(env.state()[1] == 0.0);
            sum += env.state()[0];
        }
        CHECK(sum / n == Approx(-0.5).margin(0.005));
    }
    SECTION("Pendulum: theta uniform in [-pi, pi], theta_dot in [-1, 1]") {
        gbrl::pendulum env;
        double theta_low = 0, theta_high = 0, speed_sum = 0;
        for (int seed = 0; seed < n; ++seed) {
            REQUIRE(gbrl::pendulum::observation_space().contains(env.reset(static_cast<std::uint64_t>(seed))));
            const auto [theta, theta_dot] = env.state();
            REQUIRE(std::abs(theta) <= k_pi);
            REQUIRE(std::abs(theta_dot) <= 1.0);
            theta_low = std::min(theta_low, theta);
            theta_high = std::max(theta_high, theta);
            speed_sum += theta_dot;
        }
        CHECK(theta_low < -3.0);
        CHECK(theta_high > 3.0);
        CHECK(std::abs(speed_sum / n) < 0.05);
    }
}

TEST_CASE("a seed fixes the reset and reset() continues the stream", "[rl][envs][reset]") {
    gbrl::cartpole a, b;
    CHECK(a.reset(3) == b.reset(3));
    CHECK(a.reset() == b.reset());
    CHECK(a.reset(3) != a.reset(4));
    const auto first = a.reset(5);
    CHECK(a.reset() != first);
    // A seed given at construction seeds the stream that reset() draws from.
    CHECK(gbrl::pendulum(9).reset() == gbrl::pendulum().reset(9));
    CHECK(gbrl::pendulum(9).reset() != gbrl::pendulum().reset());
}

TEST_CASE("Pendulum clips the torque to plus or minus 2 and charges the clipped torque", "[rl][envs][pendulum]") {
    gbrl::pendulum clipped, bounded;
    clipped.set_state({1.0, 0.5});
    bounded.set_state({1.0, 0.5});
    const auto r = clipped.step(std::array<float, 1>{-7.5f});
    const auto b = bounded.step(std::array<float, 1>{-2.0f});
    CHECK(r.observation == b.observation);
    CHECK(r.reward == b.reward);
    CHECK(r.reward == Approx(-(1.0 + 0.1 * 0.25 + 0.001 * 4)).margin(1e-12));
    // theta_dot = 0.5 + (15 sin 1 - 6) 0.05, theta = 1 + 0.05 theta_dot
    const double theta_dot = 0.5 + (15 * std::sin(1.0) - 6) * 0.05;
    CHECK(r.observation[2] == Approx(theta_dot).margin(1e-6));
    CHECK(r.observation[0] == Approx(std::cos(1.0 + 0.05 * theta_dot)).margin(1e-6));
}

TEST_CASE("Pendulum normalises the angle of its cost into -pi..pi", "[rl][envs][pendulum]") {
    gbrl::pendulum turned, plain;
    turned.set_state({0.5 + 4 * k_pi, 0.0});
    plain.set_state({0.5, 0.0});
    const auto a = turned.step(std::array<float, 1>{0.0f});
    const auto b = plain.step(std::array<float, 1>{0.0f});
    CHECK(a.reward == Approx(-0.25).margin(1e-12));
    CHECK(a.reward == Approx(b.reward).margin(1e-12));
    turned.set_state({-0.5 - 2 * k_pi, 0.0});
    CHECK(turned.step(std::array<float, 1>{0.0f}).reward == Approx(-0.25).margin(1e-12));
}

// --------------------------------------------------------------------------------------- time limits

TEST_CASE("time_limit truncates at the registered step of every environment", "[rl][envs][time_limit]") {
    SECTION("Pendulum-v1 at 200") {
        gbrl::time_limit<gbrl::pendulum> env;
        CHECK(env.max_episode_steps() == 200);
        env.reset(1);
        for (int t = 1; t < 200; ++t) REQUIRE_FALSE(env.step(std::array<float, 1>{0.0f}).truncated);
        const auto last = env.step(std::array<float, 1>{0.0f});
        CHECK(last.truncated);
        CHECK_FALSE(last.terminated);
        CHECK(env.elapsed_steps() == 200);
    }
    SECTION("MountainCar-v0 at 200, coasting") {
        gbrl::time_limit<gbrl::mountain_car> env;
        CHECK(env.max_episode_steps() == 200);
        env.reset(2);
        for (int t = 1; t < 200; ++t) REQUIRE_FALSE(env.step(1).truncated);
        CHECK(env.step(1).truncated);
    }
    SECTION("MountainCarContinuous-v0 at 999, coasting") {
        gbrl::time_limit<gbrl::mountain_car_continuous> env;
        CHECK(env.max_episode_steps() == 999);
        env.reset(3);
        for (int t = 1; t < 999; ++t) REQUIRE_FALSE(env.step(std::array<float, 1>{0.0f}).truncated);
        CHECK(env.step(std::array<float, 1>{0.0f}).truncated);
    }
    SECTION("Acrobot-v1 at 500, without torque") {
        gbrl::time_limit<gbrl::acrobot> env;
        CHECK(env.max_episode_steps() == 500);
        env.reset(4);
        for (int t = 1; t < 500; ++t) REQUIRE_FALSE(env.step(1).truncated);
        CHECK(env.step(1).truncated);
    }
    SECTION("CartPole-v1 at 500, balanced by a PD rule") {
        gbrl::time_limit<gbrl::cartpole> env;
        CHECK(env.max_episode_steps() == 500);
        auto obs = env.reset(5);
        int steps = 0;
        for (;;) {
            const auto r = env.step(obs[2] + 0.5f * obs[3] + 0.01f * obs[0] + 0.1f * obs[1] > 0 ? 1 : 0);
            ++steps;
            REQUIRE_FALSE(r.terminated);
            obs = r.observation;
            if (r.truncated) break;
        }
        CHECK(steps == 500);
    }
}

TEST_CASE("time_limit reports a termination on the last step as both terminated and truncated",
          "[rl][envs][time_limit]") {
    gbrl::time_limit<gbrl::cartpole> env(gbrl::cartpole{}, 1);
    env.set_state({2.39, 1.0, 0.0, 0.0}); // x passes 2.4 in one step
    const auto r = env.step(1);
    CHECK(r.terminated);
    CHECK(r.truncated);
}

TEST_CASE("time_limit refuses to step a finished episode until reset or set_state", "[rl][envs][time_limit]") {
    gbrl::time_limit<gbrl::pendulum> env(gbrl::pendulum{}, 3);
    const std::array<float, 1> zero{0.0f};
    CHECK_THROWS_AS(env.step(zero), gbrl::value_error);
    env.reset(0);
    env.step(zero);
    env.step(zero);
    CHECK(env.step(zero).truncated);
    CHECK_THROWS_AS(env.step(zero), gbrl::value_error);
    env.reset();
    CHECK(env.elapsed_steps() == 0);
    CHECK_FALSE(env.step(zero).truncated);
    env.set_state({0.1, 0.0});
    CHECK(env.elapsed_steps() == 0);
    env.step(zero);
    env.step(zero);
    CHECK(env.step(zero).truncated);
    CHECK_THROWS_AS((gbrl::time_limit<gbrl::pendulum>(gbrl::pendulum{}, 0)), gbrl::value_error);
}

// ---------------------------------------------------------------------------------------- bad inputs

TEMPLATE_LIST_TEST_CASE("an environment refuses to step before reset or after its episode ended", "[rl][envs][errors]",
                        all_environments) {
    TestType env;
    typename TestType::action_type action{};
    CHECK_THROWS_AS(env.step(action), gbrl::value_error);
    typename TestType::state_type nan_state{};
    nan_state[0] = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_AS(env.set_state(nan_state), gbrl::value_error);
    CHECK_THROWS_AS(env.step(action), gbrl::value_error); // a refused state starts nothing

    // A time limit of one step ends every episode after one step, whatever the environment.
    gbrl::time_limit<TestType> limited(TestType{}, 1);
    limited.reset(0);
    limited.step(action);
    CHECK_THROWS_AS(limited.step(action), gbrl::value_error);
}

TEST_CASE("discrete environments refuse actions outside {0, ..., n - 1}", "[rl][envs][errors]") {
    gbrl::cartpole cartpole;
    gbrl::acrobot acrobot;
    gbrl::mountain_car mountain_car;
    cartpole.reset(0);
    acrobot.reset(0);
    mountain_car.reset(0);
    const auto before = cartpole.state();
    CHECK_THROWS_AS(cartpole.step(2), gbrl::value_error);
    CHECK_THROWS_AS(cartpole.step(-1), gbrl::value_error);
    CHECK(cartpole.state() == before); // a refused action changes nothing
    CHECK_NOTHROW(cartpole.step(1));
    CHECK_THROWS_AS(acrobot.step(3), gbrl::value_error);
    CHECK_NOTHROW(acrobot.step(2));
    CHECK_THROWS_AS(mountain_car.step(3), gbrl::value_error);
    CHECK_THROWS_AS(mountain_car.step(-1), gbrl::value_error);
    CHECK_NOTHROW(mountain_car.step(0));
}

TEMPLATE_TEST_CASE("box environments refuse actions of the wrong length or with NaN or infinite components",
                   "[rl][envs][errors]", gbrl::pendulum, gbrl::mountain_car_continuous) {
    TestType env;
    env.reset(0);
    const auto before = env.state();
    const std::vector<float> two = {0.0f, 0.0f};
    const std::vector<float> none;
    CHECK_THROWS_AS(env.step(two), gbrl::value_error);
    CHECK_THROWS_AS(env.step(none), gbrl::value_error);
    CHECK_THROWS_AS(env.step(std::array<float, 1>{std::numeric_limits<float>::quiet_NaN()}), gbrl::value_error);
    CHECK_THROWS_AS(env.step(std::array<float, 1>{std::numeric_limits<float>::infinity()}), gbrl::value_error);
    CHECK(env.state() == before);
    CHECK_NOTHROW(env.step(std::array<float, 1>{100.0f})); // outside the bounds is clipped, not refused
}

// ------------------------------------------------------------------------------------ spaces, registry

TEST_CASE("spaces contain exactly their members", "[rl][envs][spaces]") {
    const gbrl::discrete_space discrete{3};
    CHECK(discrete.contains(0));
    CHECK(discrete.contains(2));
    CHECK_FALSE(discrete.contains(3));
    CHECK_FALSE(discrete.contains(-1));

    const gbrl::box_space box = gbrl::pendulum::observation_space();
    CHECK(box.size() == 3);
    CHECK(box.contains(std::array<float, 3>{1, -1, 8}));
    CHECK_FALSE(box.contains(std::array<float, 3>{1, -1, 8.5f}));
    CHECK_FALSE(box.contains(std::array<float, 2>{1, -1}));
    CHECK_FALSE(box.contains(std::array<float, 3>{std::numeric_limits<float>::quiet_NaN(), 0, 0}));
    CHECK(gbrl::mountain_car_continuous::action_space().contains(std::array<float, 1>{1.0f}));
    CHECK_FALSE(gbrl::mountain_car_continuous::action_space().contains(std::array<float, 1>{1.5f}));
}

TEST_CASE("the registry maps every Gymnasium id to its environment type", "[rl][envs][registry]") {
#if defined(GBRL_HAS_BOX2D)
    CHECK(gbrl::environment_ids().size() == 7); // and LunarLander-v2, LunarLanderContinuous-v2
#else
    CHECK(gbrl::environment_ids().size() == 5);
    CHECK_THROWS_WITH(gbrl::visit_environment("LunarLander-v2", [](auto) { return 0; }),
                      Catch::Contains("built without Box2D"));
#endif
    for (const auto id : gbrl::environment_ids()) {
        const auto found = gbrl::visit_environment(id, []<class Env>(std::type_identity<Env>) {
            // The registered form: gym.make(id) is time_limit<Env>{}.
            return std::pair<std::string_view, gbrl::index_t>(Env::k_id, gbrl::time_limit<Env>{}.max_episode_steps());
        });
        CHECK(found.first == id);
        CHECK(found.second > 0);
    }
    const auto limit_of = [](std::string_view id) {
        return gbrl::visit_environment(id, []<class Env>(std::type_identity<Env>) { return Env::k_max_episode_steps; });
    };
    CHECK(limit_of("CartPole-v1") == 500);
    CHECK(limit_of("Acrobot-v1") == 500);
    CHECK(limit_of("MountainCar-v0") == 200);
    CHECK(limit_of("MountainCarContinuous-v0") == 999);
    CHECK(limit_of("Pendulum-v1") == 200);
    CHECK_THROWS_AS(limit_of("CartPole-v0"), gbrl::value_error);
    CHECK_THROWS_AS(limit_of(""), gbrl::value_error);
}
