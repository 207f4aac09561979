#pragma once
// Advantage-weighted regression (Peng et al., 2019), per sample, as GBRL's reference computes it:
// the policy regresses on the log-likelihood of the buffer's actions, each weighted by
// min(exp(A / beta), weights_max); the value on the GAE returns.

#include "gbrl/core/error.hpp"
#include "gbrl/rl/losses/actor_critic_loss.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string_view>

namespace gbrl::rl {

/// Models actor_critic_loss. Policy: -w log p with w = min(exp(A / beta), weights_max), a constant
/// of the sample (derivative -w); value: 0.5 (R - V)^2 (derivative V - R). The ratio to the
/// log-probability at collection is reported for the statistics only.
struct awr {
    static constexpr std::string_view name = "awr";
    using update_rule = replay_sampling;
    double beta = 0.05;
    double weights_max = 20;
    double ent_coef = 0;
    double vf_coef = 0.56;

    void validate() const {
        detail::require(std::isfinite(beta) && beta > 0, "AWR's beta must be > 0, got ", beta);
        detail::require(std::isfinite(weights_max) && weights_max > 0, "AWR's weights_max must be > 0, got ",
                        weights_max);
        detail::require(std::isfinite(ent_coef) && std::isfinite(vf_coef) && vf_coef >= 0,
                        "ent_coef and vf_coef must be finite (vf_coef >= 0)");
    }

    /// The sample's weight. exp overflows to infinity for large advantages, which the bound clips.
    [[nodiscard]] double weight(double advantage) const { return std::min(std::exp(advantage / beta), weights_max); }

    [[nodiscard]] policy_term_result policy_term(double log_prob, double old_log_prob, double advantage) const {
        const double w = weight(advantage);
        return {{-w * log_prob, -w}, std::exp(log_prob - old_log_prob), w >= weights_max};
    }
    [[nodiscard]] term value_term(double value, double, double target) const {
        const double error = value - target;
        return {0.5 * error * error, error};
    }

    NLOHMANN_DEFINE_TYPE_INTRUSIVE_WITH_DEFAULT(awr, beta, weights_max, ent_coef, vf_coef)
};

static_assert(actor_critic_loss<awr>);

} // namespace gbrl::rl
