#pragma once
// A categorical distribution over K actions parameterised by logits.

#include "gbrl/core/error.hpp"
#include "gbrl/rl/distributions/distribution.hpp"

#include <algorithm>
#include <cmath>
#include <string_view>
#include <vector>

namespace gbrl::rl {

/// Models distribution. p = softmax(z); log p_a = z_a - logsumexp(z); d log p_a / dz = onehot(a) - p;
/// H = -sum p log p, dH/dz_j = -p_j (log p_j + H).
class categorical {
  public:
    static constexpr std::string_view name = "categorical";

    explicit categorical(int n_actions) : n_actions_(n_actions) {
        detail::require(n_actions >= 2, "a categorical distribution needs at least 2 actions, got ", n_actions);
    }

    [[nodiscard]] int n_params() const { return n_actions_; }
    [[nodiscard]] int action_dim() const { return 1; }
    [[nodiscard]] int n_actions() const { return n_actions_; }

    [[nodiscard]] double log_prob(const float* logits, const float* action) const {
        return logits[index_of(action)] - log_sum_exp(logits);
    }
    [[nodiscard]] double entropy(const float* logits) const {
        const double lse = log_sum_exp(logits);
        double h = 0;
        for (int k = 0; k < n_actions_; ++k) {
            const double log_p = logits[k] - lse;
            h -= std::exp(log_p) * log_p;
        }
        return h;
    }
    void sample(const float* logits, rng& random, float* action) const {
        const double lse = log_sum_exp(logits);
        const double u = random.uniform();
        double cumulative = 0;
        for (int k = 0; k < n_actions_; ++k) {
            cumulative += std::exp(logits[k] - lse);
            if (u < cumulative) {
                action[0] = static_cast<float>(k);
                return;
            }
        }
        action[0] = static_cast<float>(n_actions_ - 1); // u beyond the rounded total
    }
    void mode(const float* logits, float* action) const {
        action[0] = static_cast<float>(std::max_element(logits, logits + n_actions_) - logits);
    }
    void log_prob_gradient(const float* logits, const float* action, double* out) const {
        const double lse = log_sum_exp(logits);
        for (int k = 0; k < n_actions_; ++k) out[k] = -std::exp(logits[k] - lse);
        out[index_of(action)] += 1.0;
    }
    void entropy_gradient(const float* logits, double* out) const {
        const double lse = log_sum_exp(logits);
        const double h = entropy(logits);
        for (int k = 0; k < n_actions_; ++k) {
            const double log_p = logits[k] - lse;
            out[k] = -std::exp(log_p) * (log_p + h);
        }
    }

    /// log_prob, entropy, log_prob_gradient and entropy_gradient of one sample from one softmax (the
    /// separate calls take six): the same operations in the same order, so the same numbers.
    void evaluate(const float* logits, const float* action, double& log_prob_out, double& entropy_out,
                  double* d_log_prob, double* d_entropy) const {
        const double lse = log_sum_exp(logits);
        const int chosen = index_of(action);
        double h = 0;
        for (int k = 0; k < n_actions_; ++k) {
            const double log_p = logits[k] - lse;
            const double p = std::exp(log_p);
            h -= p * log_p;
            d_log_prob[k] = -p;
            d_entropy[k] = p;
        }
        d_log_prob[chosen] += 1.0;
        for (int k = 0; k < n_actions_; ++k) d_entropy[k] = -d_entropy[k] * ((logits[k] - lse) + h);
        log_prob_out = logits[chosen] - lse;
        entropy_out = h;
    }

  private:
    [[nodiscard]] double log_sum_exp(const float* logits) const {
        const double top = *std::max_element(logits, logits + n_actions_);
        double sum = 0;
        for (int k = 0; k < n_actions_; ++k) sum += std::exp(logits[k] - top);
        return top + std::log(sum);
    }
    [[nodiscard]] int index_of(const float* action) const {
        // Range-checked as a float first: converting NaN or a float beyond int's range is undefined.
        const float a = action[0];
        detail::require(a >= 0 && a < static_cast<float>(n_actions_) && std::floor(a) == a, "action ", a,
                        " is not one of the ", n_actions_, " discrete actions");
        return static_cast<int>(a);
    }

    int n_actions_;
};

static_assert(distribution<categorical>);

} // namespace gbrl::rl
