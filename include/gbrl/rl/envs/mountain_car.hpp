#pragma once
// MountainCar-v0.

#include "gbrl/core/rng.hpp"
#include "gbrl/rl/envs/env_state.hpp"
#include "gbrl/rl/envs/environment.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace gbrl {

/// An underpowered car in a valley must rock back and forth to reach the flag on the right hill.
/// Gymnasium 0.29.1's MountainCar-v0, after Moore, "Efficient memory-based learning for robot control"
/// (PhD thesis, 1990), as given by Sutton & Barto, "Reinforcement Learning: An Introduction".
///
/// - state: [position, velocity]; observation: the same, as floats.
/// - action: 0 push left, 1 no push, 2 push right (force 0.001 times action - 1; gravity 0.0025).
/// - velocity is clipped to [-0.07, 0.07], position to [-1.2, 0.6]; hitting the left wall stops the car.
/// - reward -1 per step; terminated when position >= 0.5 and velocity >= 0.
/// - reset: position uniform in [-0.6, -0.4), velocity 0, drawn with gbrl::rng. Seeds give Gymnasium's
///   law, not numpy's numbers.
/// - registered limit: 200 steps (time_limit).
class mountain_car {
  public:
    static constexpr std::string_view k_id = "MountainCar-v0";
    static constexpr index_t k_max_episode_steps = 200;

    static constexpr double k_min_position = -1.2;
    static constexpr double k_max_position = 0.6;
    static constexpr double k_max_speed = 0.07;
    static constexpr double k_goal_position = 0.5;
    static constexpr double k_goal_velocity = 0.0;
    static constexpr double k_force = 0.001;
    static constexpr double k_gravity = 0.0025;
    static constexpr double k_reset_low = -0.6;
    static constexpr double k_reset_high = -0.4;

    using action_type = int;
    using state_type = std::array<double, 2>;
    using observation_type = std::array<float, 2>;

    mountain_car() = default;
    /// Seeds the generator that reset() without a seed draws from (a default-made one has seed 0).
    explicit mountain_car(std::uint64_t seed) : random_(seed) {}

    /// Gymnasium's names of the observation columns and actions.
    [[nodiscard]] static std::vector<std::string> observation_names() { return {"position", "velocity"}; }
    [[nodiscard]] static std::vector<std::string> action_names() {
        return {"accelerate left", "no acceleration", "accelerate right"};
    }
    [[nodiscard]] static discrete_space action_space() { return {3}; }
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

    /// Starts an episode from [position, velocity] (Gymnasium's env.unwrapped.state).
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

    step_result<observation_type> step(action_type action) {
        detail::require_running(phase_, k_id);
        detail::check_action(action_space(), action, k_id);
        auto [position, velocity] = state_;
        velocity += (action - 1) * k_force + std::cos(3 * position) * -k_gravity;
        velocity = std::clamp(velocity, -k_max_speed, k_max_speed);
        position += velocity;
        position = std::clamp(position, k_min_position, k_max_position);
        if (position == k_min_position && velocity < 0) velocity = 0;
        state_ = {position, velocity};

        const bool terminated = position >= k_goal_position && velocity >= k_goal_velocity;
        if (terminated) phase_ = detail::episode_phase::finished;
        return {detail::to_float(state_), -1.0, terminated, false};
    }

  private:
    state_type state_{};
    rng random_;
    detail::episode_phase phase_ = detail::episode_phase::not_started;
};

} // namespace gbrl
