#pragma once
// CartPole-v1.

#include "gbrl/core/rng.hpp"
#include "gbrl/rl/envs/env_state.hpp"
#include "gbrl/rl/envs/environment.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

namespace gbrl {

/// A pole hinged on a cart that moves along a frictionless track; push the cart left (action 0) or right
/// (action 1) to keep the pole upright. Gymnasium 0.29.1's CartPole-v1 (Euler integrator), after Barto,
/// Sutton & Anderson, "Neuronlike adaptive elements that can solve difficult learning control problems"
/// (1983).
///
/// - state: [x, x_dot, theta, theta_dot]; observation: the same, as floats.
/// - reward 1 for every step, the terminating one included; terminated when |x| > 2.4 or
///   |theta| > 12 degrees. Gymnasium rewards a step after termination with 0 and warns; we throw.
/// - reset: each state component uniform in [-0.05, 0.05), drawn with gbrl::rng. Seeds give Gymnasium's
///   law, not the numbers numpy would draw.
/// - registered limit: 500 steps (time_limit).
class cartpole {
  public:
    static constexpr std::string_view k_id = "CartPole-v1";
    static constexpr index_t k_max_episode_steps = 500;

    static constexpr double k_gravity = 9.8;
    static constexpr double k_cart_mass = 1.0;
    static constexpr double k_pole_mass = 0.1;
    static constexpr double k_total_mass = k_pole_mass + k_cart_mass;
    static constexpr double k_half_pole_length = 0.5;
    static constexpr double k_pole_mass_length = k_pole_mass * k_half_pole_length;
    static constexpr double k_force = 10.0;
    static constexpr double k_tau = 0.02; // seconds per step
    // Gymnasium computes 12 * 2 * pi / 360 in this order; the same order gives the same double.
    static constexpr double k_theta_threshold = 12 * 2 * std::numbers::pi / 360;
    static constexpr double k_x_threshold = 2.4;
    static constexpr double k_reset_bound = 0.05;

    using action_type = int;
    using state_type = std::array<double, 4>;
    using observation_type = std::array<float, 4>;

    cartpole() = default;
    /// Seeds the generator that reset() without a seed draws from (a default-made one has seed 0).
    explicit cartpole(std::uint64_t seed) : random_(seed) {}

    /// Gymnasium's names of the observation columns and actions.
    [[nodiscard]] static std::vector<std::string> observation_names() {
        return {"cart position", "cart velocity", "pole angle", "pole angular velocity"};
    }
    [[nodiscard]] static std::vector<std::string> action_names() { return {"push left", "push right"}; }
    [[nodiscard]] static discrete_space action_space() { return {2}; }
    [[nodiscard]] static box_space observation_space() {
        constexpr double big = std::numeric_limits<float>::max();
        const double x = static_cast<float>(k_x_threshold * 2);
        const double theta = static_cast<float>(k_theta_threshold * 2);
        return {{-x, -big, -theta, -big}, {x, big, theta, big}, {4}};
    }

    observation_type reset(std::uint64_t seed) {
        random_.reseed(seed);
        return reset();
    }
    observation_type reset() {
        for (auto& component : state_) component = detail::uniform(random_, -k_reset_bound, k_reset_bound);
        phase_ = detail::episode_phase::running;
        return detail::to_float(state_);
    }

    /// Starts an episode from [x, x_dot, theta, theta_dot] (Gymnasium's env.unwrapped.state).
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
        auto [x, x_dot, theta, theta_dot] = state_;
        const double force = action == 1 ? k_force : -k_force;
        const double cos_theta = std::cos(theta);
        const double sin_theta = std::sin(theta);
        // The frictionless equations of motion (Florian 2007, "Correct equations for the dynamics of the
        // cart-pole system"), grouped as Gymnasium groups them so that every double rounds the same way.
        const double temp = (force + k_pole_mass_length * (theta_dot * theta_dot) * sin_theta) / k_total_mass;
        const double theta_acc =
            (k_gravity * sin_theta - cos_theta * temp) /
            (k_half_pole_length * (4.0 / 3.0 - k_pole_mass * (cos_theta * cos_theta) / k_total_mass));
        const double x_acc = temp - k_pole_mass_length * theta_acc * cos_theta / k_total_mass;
        x = x + k_tau * x_dot;
        x_dot = x_dot + k_tau * x_acc;
        theta = theta + k_tau * theta_dot;
        theta_dot = theta_dot + k_tau * theta_acc;
        state_ = {x, x_dot, theta, theta_dot};

        const bool terminated =
            x < -k_x_threshold || x > k_x_threshold || theta < -k_theta_threshold || theta > k_theta_threshold;
        if (terminated) phase_ = detail::episode_phase::finished;
        return {detail::to_float(state_), 1.0, terminated, false};
    }

  private:
    state_type state_{};
    rng random_;
    detail::episode_phase phase_ = detail::episode_phase::not_started;
};

} // namespace gbrl
