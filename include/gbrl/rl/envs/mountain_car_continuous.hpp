#pragma once
// MountainCarContinuous-v0.

#include "gbrl/core/rng.hpp"
#include "gbrl/rl/envs/env_state.hpp"
#include "gbrl/rl/envs/environment.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace gbrl {

/// MountainCar with a continuous push in [-1, 1]. Gymnasium 0.29.1's MountainCarContinuous-v0, after
/// Moore (1990) as given by Sutton & Barto, with the goal at 0.45 of Arnaud de Broissia's version.
///
/// - state: [position, velocity]; observation: the same, as floats. Gymnasium stores the state as
///   float32 after every step (the reset state stays double), and so do we: the next step starts from
///   the rounded values.
/// - action: [force]; a force outside [-1, 1] is clipped for the dynamics (power 0.0015, gravity
///   0.0025), but the reward's penalty uses the action as given, as Gymnasium's does.
/// - velocity is clipped to [-0.07, 0.07], position to [-1.2, 0.6]; hitting the left wall stops the car.
/// - reward -0.1 action^2 per step, plus 100 on the terminating step; terminated when position >= 0.45
///   and velocity >= 0.
/// - reset: position uniform in [-0.6, -0.4), velocity 0, drawn with gbrl::rng. Seeds give Gymnasium's
///   law, not numpy's numbers.
/// - registered limit: 999 steps (time_limit).
class mountain_car_continuous {
  public:
    static constexpr std::string_view k_id = "MountainCarContinuous-v0";
    static constexpr index_t k_max_episode_steps = 999;

    static constexpr double k_min_action = -1.0;
    static constexpr double k_max_action = 1.0;
    static constexpr double k_min_position = -1.2;
    static constexpr double k_max_position = 0.6;
    static constexpr double k_max_speed = 0.07;
    static constexpr double k_goal_position = 0.45;
    static constexpr double k_goal_velocity = 0.0;
    static constexpr double k_power = 0.0015;
    static constexpr double k_gravity = 0.0025;
    static constexpr double k_goal_reward = 100.0;
    static constexpr double k_action_cost = 0.1;
    static constexpr double k_reset_low = -0.6;
    static constexpr double k_reset_high = -0.4;

    using action_type = std::array<float, 1>;
    using state_type = std::array<double, 2>;
    using observation_type = std::array<float, 2>;

    mountain_car_continuous() = default;
    /// Seeds the generator that reset() without a seed draws from (a default-made one has seed 0).
    explicit mountain_car_continuous(std::uint64_t seed) : random_(seed) {}

    /// Gymnasium's names of the observation columns and actions.
    [[nodiscard]] static std::vector<std::string> observation_names() { return {"position", "velocity"}; }
    [[nodiscard]] static std::vector<std::string> action_names() { return {"force"}; }
    [[nodiscard]] static box_space action_space() { return {{k_min_action}, {k_max_action}, {1}}; }
    [[nodiscard]] static box_space observation_space() {
        const double low_x = static_cast<float>(k_min_position), high_x = static_cast<float>(k_max_position);
        const double speed = static_cast<float>(k_max_speed);
        return {{low_x, -speed}, {high_x, speed}, {2}};
    }

    observation_type reset(std::uint64_t seed) {
        random_.reseed(seed);
        return reset();
    }
    observation_type reset() {
        state_ = {detail::uniform(random_, k_reset_low, k_reset_high), 0.0};
        phase_ = detail::episode_phase::running;
        return detail::to_float(state_);
    }

    /// Starts an episode from [position, velocity] (Gymnasium's env.unwrapped.state), kept as given.
    observation_type set_state(const state_type& state) {
        detail::check_state(state, k_id);
        state_ = state;
        phase_ = detail::episode_phase::running;
        return detail::to_float(state_);
    }
    [[nodiscard]] const state_type& state() const { return state_; }

    /// Everything the next steps depend on, as portable JSON (checkpoints): {"format":
    /// "gbrl.classic_control", "version": 1, "id", "phase", "state": Gymnasium's state (null before the
    /// first episode), "rng": the generator's four words}.
    [[nodiscard]] nlohmann::json save_state() const {
        return detail::classic_state_to_json(k_id, phase_, state_, random_);
    }
    /// Loads what save_state() wrote: finite state components; gbrl::value_error naming the
    /// field otherwise, and nothing changes.
    void load_state(const nlohmann::json& saved) {
        detail::classic_state_from_json(saved, k_id, true, phase_, state_, random_);
    }

    step_result<observation_type> step(std::span<const float> action) {
        detail::require_running(phase_, k_id);
        detail::check_action(action_space(), action, k_id);
        auto [position, velocity] = state_;
        const double push = action[0];
        const double force = std::min(std::max(push, k_min_action), k_max_action);
        velocity += force * k_power - k_gravity * std::cos(3 * position);
        velocity = std::min(std::max(velocity, -k_max_speed), k_max_speed);
        position += velocity;
        position = std::min(std::max(position, k_min_position), k_max_position);
        if (position == k_min_position && velocity < 0) velocity = 0;

        const bool terminated = position >= k_goal_position && velocity >= k_goal_velocity;
        double reward = terminated ? k_goal_reward : 0.0;
        reward -= push * push * k_action_cost;
        state_ = {static_cast<float>(position), static_cast<float>(velocity)};
        if (terminated) phase_ = detail::episode_phase::finished;
        return {detail::to_float(state_), reward, terminated, false};
    }

  private:
    state_type state_{};
    rng random_;
    detail::episode_phase phase_ = detail::episode_phase::not_started;
};

} // namespace gbrl
