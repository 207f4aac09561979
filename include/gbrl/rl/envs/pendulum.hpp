#pragma once
// Pendulum-v1.

#include "gbrl/core/rng.hpp"
#include "gbrl/rl/envs/env_state.hpp"
#include "gbrl/rl/envs/environment.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <numbers>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace gbrl {

/// Swing a pendulum up and keep it upright with a bounded torque. Gymnasium 0.29.1's Pendulum-v1 (g = 10),
/// the classic swing-up problem of control theory (Gymnasium cites no paper; Doya, "Reinforcement learning
/// in continuous time and space", 2000, is an early RL treatment), semi-implicit Euler steps of 0.05 s.
///
/// - state: [theta, theta_dot], theta 0 upright; observation: [cos theta, sin theta, theta_dot] as floats.
/// - action: [torque], clipped to [-2, 2]; theta_dot is clipped to [-8, 8] after each step.
/// - reward -(angle^2 + 0.1 theta_dot^2 + 0.001 torque^2), the angle normalised into [-pi, pi) and the
///   clipped torque, both of the state before the step; never terminates.
/// - reset: theta uniform in [-pi, pi), theta_dot uniform in [-1, 1), drawn with gbrl::rng. Seeds give
///   Gymnasium's law, not numpy's numbers.
/// - registered limit: 200 steps (time_limit).
class pendulum {
  public:
    static constexpr std::string_view k_id = "Pendulum-v1";
    static constexpr index_t k_max_episode_steps = 200;

    static constexpr double k_max_speed = 8;
    static constexpr double k_max_torque = 2.0;
    static constexpr double k_dt = 0.05;
    static constexpr double k_gravity = 10.0;
    static constexpr double k_mass = 1.0;
    static constexpr double k_length = 1.0;
    static constexpr double k_reset_theta = std::numbers::pi;
    static constexpr double k_reset_theta_dot = 1.0;

    using action_type = std::array<float, 1>;
    using state_type = std::array<double, 2>;
    using observation_type = std::array<float, 3>;

    pendulum() = default;
    /// Seeds the generator that reset() without a seed draws from (a default-made one has seed 0).
    explicit pendulum(std::uint64_t seed) : random_(seed) {}

    /// Gymnasium's names of the observation columns and actions.
    [[nodiscard]] static std::vector<std::string> observation_names() {
        return {"cos theta", "sin theta", "angular velocity"};
    }
    [[nodiscard]] static std::vector<std::string> action_names() { return {"torque"}; }
    [[nodiscard]] static box_space action_space() { return {{-k_max_torque}, {k_max_torque}, {1}}; }
    [[nodiscard]] static box_space observation_space() { return {{-1, -1, -k_max_speed}, {1, 1, k_max_speed}, {3}}; }

    observation_type reset(std::uint64_t seed) {
        random_.reseed(seed);
        return reset();
    }
    observation_type reset() {
        // numpy draws the components in order, theta first.
        const double theta = detail::uniform(random_, -k_reset_theta, k_reset_theta);
        const double theta_dot = detail::uniform(random_, -k_reset_theta_dot, k_reset_theta_dot);
        state_ = {theta, theta_dot};
        phase_ = detail::episode_phase::running;
        return observe();
    }

    /// Starts an episode from [theta, theta_dot] (Gymnasium's env.unwrapped.state).
    observation_type set_state(const state_type& state) {
        detail::check_state(state, k_id);
        state_ = state;
        phase_ = detail::episode_phase::running;
        return observe();
    }
    [[nodiscard]] const state_type& state() const { return state_; }

    /// Everything the next steps depend on, as portable JSON (checkpoints): {"format":
    /// "gbrl.classic_control", "version": 1, "id", "phase", "state": Gymnasium's state (null before the
    /// first episode), "rng": the generator's four words}.
    [[nodiscard]] nlohmann::json save_state() const {
        return detail::classic_state_to_json(k_id, phase_, state_, random_);
    }
    /// Loads what save_state() wrote: finite state components (never "finished": only a time limit ends its episodes);
    /// gbrl::value_error naming the field otherwise, and nothing changes.
    void load_state(const nlohmann::json& saved) {
        detail::classic_state_from_json(saved, k_id, false, phase_, state_, random_);
    }

    step_result<observation_type> step(std::span<const float> action) {
        detail::require_running(phase_, k_id);
        detail::check_action(action_space(), action, k_id);
        const auto [theta, theta_dot] = state_;
        const double u = std::clamp(double{action[0]}, -k_max_torque, k_max_torque);
        const double angle = normalize_angle(theta);
        const double cost = angle * angle + 0.1 * (theta_dot * theta_dot) + 0.001 * (u * u);

        double new_theta_dot =
            theta_dot +
            (3 * k_gravity / (2 * k_length) * std::sin(theta) + 3.0 / (k_mass * (k_length * k_length)) * u) * k_dt;
        new_theta_dot = std::clamp(new_theta_dot, -k_max_speed, k_max_speed);
        const double new_theta = theta + new_theta_dot * k_dt;
        state_ = {new_theta, new_theta_dot};
        return {observe(), -cost, false, false};
    }

  private:
    /// Gymnasium's angle_normalize: ((x + pi) % (2 pi)) - pi with numpy's floored remainder.
    static double normalize_angle(double x) {
        constexpr double pi = std::numbers::pi;
        return detail::python_mod(x + pi, 2 * pi) - pi;
    }

    observation_type observe() const {
        return detail::to_float(std::array<double, 3>{std::cos(state_[0]), std::sin(state_[0]), state_[1]});
    }

    state_type state_{};
    rng random_;
    detail::episode_phase phase_ = detail::episode_phase::not_started;
};

} // namespace gbrl
