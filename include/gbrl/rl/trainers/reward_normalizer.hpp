#pragma once
// Reward scaling by the running standard deviation of the discounted return, as Stable-Baselines3's
// VecNormalize(norm_reward=True) does (the paper uses it for Pendulum).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <vector>

namespace gbrl::rl {

/// Running mean and variance of a scalar stream, merged batch by batch (Chan et al.'s parallel
/// update), starting from a pseudo-count of 1e-4 as SB3 does.
struct running_moments {
    double mean = 0;
    double variance = 1;
    double count = 1e-4;

    void add_batch(std::span<const double> values) {
        if (values.empty()) return;
        double batch_mean = 0;
        for (const double v : values) batch_mean += v;
        batch_mean /= static_cast<double>(values.size());
        double batch_variance = 0;
        for (const double v : values) batch_variance += (v - batch_mean) * (v - batch_mean);
        batch_variance /= static_cast<double>(values.size());
        const auto batch_count = static_cast<double>(values.size());
        const double delta = batch_mean - mean;
        const double total = count + batch_count;
        mean += delta * batch_count / total;
        variance =
            (variance * count + batch_variance * batch_count + delta * delta * count * batch_count / total) / total;
        count = total;
    }
    NLOHMANN_DEFINE_TYPE_INTRUSIVE(running_moments, mean, variance, count)
};

/// reward / sqrt(var(discounted return) + 1e-8), clipped to +-clip.
struct reward_normalizer {
    double gamma = 0.99;
    double clip = 10;
    running_moments returns;
    std::vector<double> discounted; ///< one running discounted return per environment

    /// Normalises one vectorised step's rewards in place; done marks episodes that ended this step.
    void normalize(std::span<double> rewards, std::span<const std::uint8_t> done) {
        discounted.resize(rewards.size(), 0.0);
        for (std::size_t e = 0; e < rewards.size(); ++e) discounted[e] = discounted[e] * gamma + rewards[e];
        returns.add_batch(discounted);
        const double scale = 1.0 / std::sqrt(returns.variance + 1e-8);
        for (std::size_t e = 0; e < rewards.size(); ++e) {
            rewards[e] = std::clamp(rewards[e] * scale, -clip, clip);
            if (done[e]) discounted[e] = 0;
        }
    }
    NLOHMANN_DEFINE_TYPE_INTRUSIVE(reward_normalizer, gamma, clip, returns, discounted)
};

} // namespace gbrl::rl
