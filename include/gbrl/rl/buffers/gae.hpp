#pragma once
// Generalised advantage estimation (Schulman et al., 2016) over a rollout stored step-major
// (index step * n_envs + env), with Stable-Baselines3's conventions: episode_starts[t] marks an
// observation that begins an episode, and a truncated episode has already had gamma * V(final
// observation) added to its last reward, so every episode end cuts the recursion.

#include "gbrl/core/error.hpp"

#include <cstdint>
#include <span>

namespace gbrl::rl {

/// Writes advantages and returns (= advantages + values) for n_steps x n_envs transitions.
/// last_values and last_episode_starts describe the observation after the final step.
inline void compute_gae(std::span<const double> rewards, std::span<const double> values,
                        std::span<const std::uint8_t> episode_starts, std::span<const double> last_values,
                        std::span<const std::uint8_t> last_episode_starts, int n_envs, double gamma, double lambda,
                        std::span<double> advantages, std::span<double> returns) {
    const std::size_t total = rewards.size();
    detail::require<shape_error>(n_envs > 0 && total % static_cast<std::size_t>(n_envs) == 0 &&
                                     values.size() == total && episode_starts.size() == total &&
                                     advantages.size() == total && returns.size() == total &&
                                     last_values.size() == static_cast<std::size_t>(n_envs) &&
                                     last_episode_starts.size() == static_cast<std::size_t>(n_envs),
                                 "compute_gae: inconsistent rollout sizes");
    const std::size_t envs = static_cast<std::size_t>(n_envs);
    const std::size_t n_steps = total / envs;
    for (std::size_t e = 0; e < envs; ++e) {
        double running = 0;
        for (std::size_t t = n_steps; t-- > 0;) {
            const std::size_t i = t * envs + e;
            const bool last = t + 1 == n_steps;
            const double next_non_terminal = 1.0 - (last ? last_episode_starts[e] : episode_starts[i + envs]);
            const double next_value = last ? last_values[e] : values[i + envs];
            const double delta = rewards[i] + gamma * next_value * next_non_terminal - values[i];
            running = delta + gamma * lambda * next_non_terminal * running;
            advantages[i] = running;
            returns[i] = running + values[i];
        }
    }
}

} // namespace gbrl::rl
