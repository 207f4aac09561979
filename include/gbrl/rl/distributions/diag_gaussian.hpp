#pragma once
// A diagonal Gaussian whose mean comes from the trees and whose log standard deviation is a
// state-independent parameter vector (GBRL's continuous-action policy), trained by Adam.

#include "gbrl/core/error.hpp"
#include "gbrl/rl/distributions/distribution.hpp"

#include <cmath>
#include <numbers>
#include <string_view>
#include <vector>

namespace gbrl::rl {

/// Models distribution. For mean mu (the policy outputs) and log_std s:
/// log p(a) = sum_k -(a_k - mu_k)^2 / (2 sigma_k^2) - s_k - log(2 pi) / 2;
/// d log p / d mu_k = (a_k - mu_k) / sigma_k^2; d log p / d s_k = (a_k - mu_k)^2 / sigma_k^2 - 1;
/// H = sum_k s_k + (1 + log(2 pi)) / 2, independent of mu.
class diag_gaussian {
  public:
    static constexpr std::string_view name = "diag_gaussian";

    diag_gaussian(int action_dim, double log_std_init) : log_std_(static_cast<std::size_t>(action_dim), log_std_init) {
        detail::require(action_dim >= 1, "a Gaussian policy needs at least 1 action dimension, got ", action_dim);
        detail::require(std::isfinite(log_std_init), "log_std_init must be finite, got ", log_std_init);
    }

    [[nodiscard]] int n_params() const { return static_cast<int>(log_std_.size()); }
    [[nodiscard]] int action_dim() const { return static_cast<int>(log_std_.size()); }
    [[nodiscard]] const std::vector<double>& log_std() const { return log_std_; }
    std::vector<double>& log_std() { return log_std_; }

    [[nodiscard]] double log_prob(const float* mean, const float* action) const {
        double total = 0;
        for (std::size_t k = 0; k < log_std_.size(); ++k) {
            const double z = (action[k] - mean[k]) * std::exp(-log_std_[k]);
            total += -0.5 * z * z - log_std_[k] - k_half_log_two_pi;
        }
        return total;
    }
    [[nodiscard]] double entropy(const float*) const {
        double total = 0;
        for (const double s : log_std_) total += s + 0.5 + k_half_log_two_pi;
        return total;
    }
    void sample(const float* mean, rng& random, float* action) const {
        for (std::size_t k = 0; k < log_std_.size(); ++k)
            action[k] = static_cast<float>(mean[k] + std::exp(log_std_[k]) * standard_normal(random));
    }
    void mode(const float* mean, float* action) const {
        for (std::size_t k = 0; k < log_std_.size(); ++k) action[k] = mean[k];
    }
    void log_prob_gradient(const float* mean, const float* action, double* out) const {
        for (std::size_t k = 0; k < log_std_.size(); ++k) out[k] = (action[k] - mean[k]) * std::exp(-2 * log_std_[k]);
    }
    void entropy_gradient(const float*, double* out) const {
        for (std::size_t k = 0; k < log_std_.size(); ++k) out[k] = 0;
    }
    // Its trainable parameters (parameterized_distribution): log_std.
    static constexpr std::string_view parameters_name = "log_std";
    [[nodiscard]] const std::vector<double>& parameters() const { return log_std_; }
    std::vector<double>& parameters() { return log_std_; }
    /// d log p / d log_std, action_dim() values.
    void log_prob_parameter_gradient(const float* mean, const float* action, double* out) const {
        for (std::size_t k = 0; k < log_std_.size(); ++k) {
            const double z = (action[k] - mean[k]) * std::exp(-log_std_[k]);
            out[k] = z * z - 1;
        }
    }
    /// d entropy / d log_std_k = 1 for every k.
    void entropy_parameter_gradient(const float*, double* out) const {
        for (std::size_t k = 0; k < log_std_.size(); ++k) out[k] = 1;
    }
    /// Box-Muller on gbrl::rng, so samples are the same on every platform.
    static double standard_normal(rng& random) {
        const double u1 = 1.0 - random.uniform(); // in (0, 1]
        const double u2 = random.uniform();
        return std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
    }

  private:
    static constexpr double k_half_log_two_pi = 0.91893853320467274178; // log(2 pi) / 2
    std::vector<double> log_std_;
};

static_assert(parameterized_distribution<diag_gaussian>);

} // namespace gbrl::rl
