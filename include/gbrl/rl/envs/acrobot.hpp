#pragma once
// Acrobot-v1.

#include "gbrl/core/rng.hpp"
#include "gbrl/rl/envs/env_state.hpp"
#include "gbrl/rl/envs/environment.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

namespace gbrl {

/// Two links hanging from a fixed joint, an actuated joint between them; swing the tip above the bar.
/// Gymnasium 0.29.1's Acrobot-v1: the book dynamics of Sutton & Barto, "Reinforcement Learning: An
/// Introduction" (after Sutton 1996, "Generalization in reinforcement learning: successful examples
/// using sparse coarse coding"), one RK4 step of 0.2 s per action, no torque noise.
///
/// - state: [theta1, theta2, dtheta1, dtheta2], theta1 measured from hanging straight down, theta2
///   relative to link 1; after each step the angles are wrapped into [-pi, pi] and the velocities
///   clipped to [-4 pi, 4 pi] and [-9 pi, 9 pi].
/// - observation: [cos theta1, sin theta1, cos theta2, sin theta2, dtheta1, dtheta2] as floats.
/// - action: torque -1, 0, +1 for actions 0, 1, 2.
/// - reward -1 per step, 0 on the terminating step; terminated when -cos theta1 - cos(theta1 + theta2) > 1
///   (the tip more than one link length above the fixed joint).
/// - reset: each state component uniform in [-0.1, 0.1), drawn with gbrl::rng and rounded to float as
///   Gymnasium does (`.astype(np.float32)`). Seeds give Gymnasium's law, not numpy's numbers.
/// - registered limit: 500 steps (time_limit).
class acrobot {
  public:
    static constexpr std::string_view k_id = "Acrobot-v1";
    static constexpr index_t k_max_episode_steps = 500;

    static constexpr double k_dt = 0.2;
    static constexpr double k_link_length_1 = 1.0;
    static constexpr double k_link_mass_1 = 1.0;
    static constexpr double k_link_mass_2 = 1.0;
    static constexpr double k_link_com_1 = 0.5; // position of the centre of mass along the link
    static constexpr double k_link_com_2 = 0.5;
    static constexpr double k_link_moi = 1.0; // moment of inertia of either link
    static constexpr double k_gravity = 9.8;
    static constexpr double k_max_velocity_1 = 4 * std::numbers::pi;
    static constexpr double k_max_velocity_2 = 9 * std::numbers::pi;
    static constexpr std::array<double, 3> k_torques = {-1.0, 0.0, 1.0};
    static constexpr double k_reset_bound = 0.1;

    using action_type = int;
    using state_type = std::array<double, 4>;
    using observation_type = std::array<float, 6>;

    acrobot() = default;
    /// Seeds the generator that reset() without a seed draws from (a default-made one has seed 0).
    explicit acrobot(std::uint64_t seed) : random_(seed) {}

    /// Gymnasium's names of the observation columns and actions.
    [[nodiscard]] static std::vector<std::string> observation_names() {
        return {"cos theta1", "sin theta1", "cos theta2", "sin theta2", "theta1 velocity", "theta2 velocity"};
    }
    [[nodiscard]] static std::vector<std::string> action_names() { return {"torque -1", "torque 0", "torque +1"}; }
    [[nodiscard]] static discrete_space action_space() { return {3}; }
    [[nodiscard]] static box_space observation_space() {
        const double v1 = static_cast<float>(k_max_velocity_1);
        const double v2 = static_cast<float>(k_max_velocity_2);
        return {{-1, -1, -1, -1, -v1, -v2}, {1, 1, 1, 1, v1, v2}, {6}};
    }

    observation_type reset(std::uint64_t seed) {
        random_.reseed(seed);
        return reset();
    }
    observation_type reset() {
        for (auto& component : state_)
            component = static_cast<float>(detail::uniform(random_, -k_reset_bound, k_reset_bound));
        phase_ = detail::episode_phase::running;
        return observe();
    }

    /// Starts an episode from [theta1, theta2, dtheta1, dtheta2] (Gymnasium's env.unwrapped.state).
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
    /// Loads what save_state() wrote: finite state components; gbrl::value_error naming the
    /// field otherwise, and nothing changes.
    void load_state(const nlohmann::json& saved) {
        detail::classic_state_from_json(saved, k_id, true, phase_, state_, random_);
    }

    step_result<observation_type> step(action_type action) {
        detail::require_running(phase_, k_id);
        detail::check_action(action_space(), action, k_id);
        state_type next = rk4(state_, k_torques[static_cast<std::size_t>(action)]);
        next[0] = wrap(next[0]);
        next[1] = wrap(next[1]);
        next[2] = std::min(std::max(next[2], -k_max_velocity_1), k_max_velocity_1);
        next[3] = std::min(std::max(next[3], -k_max_velocity_2), k_max_velocity_2);
        state_ = next;

        const bool terminated = -std::cos(state_[0]) - std::cos(state_[1] + state_[0]) > 1.0;
        if (terminated) phase_ = detail::episode_phase::finished;
        return {observe(), terminated ? 0.0 : -1.0, terminated, false};
    }

    /// d/dt of the state under a torque: the book's equations, grouped as Gymnasium groups them.
    [[nodiscard]] static state_type derivatives(const state_type& s, double torque) {
        constexpr double m1 = k_link_mass_1, m2 = k_link_mass_2, l1 = k_link_length_1;
        constexpr double lc1 = k_link_com_1, lc2 = k_link_com_2, i1 = k_link_moi, i2 = k_link_moi;
        constexpr double g = k_gravity, pi = std::numbers::pi;
        const auto [theta1, theta2, dtheta1, dtheta2] = s;
        const double d1 = m1 * (lc1 * lc1) + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * std::cos(theta2)) + i1 + i2;
        const double d2 = m2 * (lc2 * lc2 + l1 * lc2 * std::cos(theta2)) + i2;
        const double phi2 = m2 * lc2 * g * std::cos(theta1 + theta2 - pi / 2.0);
        const double phi1 = -m2 * l1 * lc2 * (dtheta2 * dtheta2) * std::sin(theta2) -
                            2 * m2 * l1 * lc2 * dtheta2 * dtheta1 * std::sin(theta2) +
                            (m1 * lc1 + m2 * l1) * g * std::cos(theta1 - pi / 2) + phi2;
        // The book's equation; the NIPS paper's omits the dtheta1^2 term.
        const double ddtheta2 =
            (torque + d2 / d1 * phi1 - m2 * l1 * lc2 * (dtheta1 * dtheta1) * std::sin(theta2) - phi2) /
            (m2 * (lc2 * lc2) + i2 - d2 * d2 / d1);
        const double ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
        return {dtheta1, dtheta2, ddtheta1, ddtheta2};
    }

  private:
    observation_type observe() const {
        const auto& s = state_;
        return detail::to_float(
            std::array<double, 6>{std::cos(s[0]), std::sin(s[0]), std::cos(s[1]), std::sin(s[1]), s[2], s[3]});
    }

    /// One classical Runge-Kutta step of k_dt, as Gymnasium's rk4() over t = [0, dt].
    static state_type rk4(const state_type& y0, double torque) {
        constexpr double dt = k_dt;
        constexpr double dt2 = dt / 2.0;
        auto shifted = [&](const state_type& k, double h) {
            state_type y{};
            for (std::size_t i = 0; i < 4; ++i) y[i] = y0[i] + h * k[i];
            return y;
        };
        const state_type k1 = derivatives(y0, torque);
        const state_type k2 = derivatives(shifted(k1, dt2), torque);
        const state_type k3 = derivatives(shifted(k2, dt2), torque);
        const state_type k4 = derivatives(shifted(k3, dt), torque);
        state_type y{};
        for (std::size_t i = 0; i < 4; ++i) y[i] = y0[i] + dt / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
        return y;
    }

    /// Gymnasium's wrap(x, -pi, pi): add or subtract 2 pi until x is inside.
    static double wrap(double x) {
        constexpr double pi = std::numbers::pi;
        constexpr double diff = pi - -pi;
        // Gymnasium's loop never ends where x - diff == x; only set_state() can lead there, and for
        // such angles the exact remainder is as good an answer as any.
        if (std::abs(x) > 1e6) x = std::remainder(x, diff);
        while (x > pi) x = x - diff;
        while (x < -pi) x = x + diff;
        return x;
    }

    state_type state_{};
    rng random_;
    detail::episode_phase phase_ = detail::episode_phase::not_started;
};

} // namespace gbrl
