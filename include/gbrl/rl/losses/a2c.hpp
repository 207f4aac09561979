#pragma once
// Advantage actor-critic (Mnih et al., 2016), per sample, as GBRL's reference computes it.

#include "gbrl/core/error.hpp"
#include "gbrl/rl/losses/actor_critic_loss.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <string_view>

namespace gbrl::rl {

/// Models actor_critic_loss. Policy: -A log p (derivative -A); value: (R - V)^2 without the 1/2
/// (derivative 2 (V - R)), as in the reference.
struct a2c {
    static constexpr std::string_view name = "a2c";
    using update_rule = whole_rollout;
    double ent_coef = 0;
    double vf_coef = 0.5;

    void validate() const {
        detail::require(std::isfinite(ent_coef) && std::isfinite(vf_coef) && vf_coef >= 0,
                        "ent_coef and vf_coef must be finite (vf_coef >= 0)");
    }

    [[nodiscard]] policy_term_result policy_term(double log_prob, double old_log_prob, double advantage) const {
        return {{-advantage * log_prob, -advantage}, std::exp(log_prob - old_log_prob), false};
    }
    [[nodiscard]] term value_term(double value, double, double target) const {
        const double error = value - target;
        return {error * error, 2 * error};
    }

    NLOHMANN_DEFINE_TYPE_INTRUSIVE_WITH_DEFAULT(a2c, ent_coef, vf_coef)
};

static_assert(actor_critic_loss<a2c>);

} // namespace gbrl::rl
