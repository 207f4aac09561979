#pragma once
// Proximal policy optimisation's clipped surrogate (Schulman et al., 2017), per sample.

#include "gbrl/core/error.hpp"
#include "gbrl/rl/losses/actor_critic_loss.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string_view>

namespace gbrl::rl {

/// Models actor_critic_loss. Policy: -min(A r, A clip(r, 1 - eps, 1 + eps)) with r = exp(log p -
/// old log p); its derivative in log p is -A r where the unclipped term is the minimum, else 0.
/// Value: 0.5 (R - V)^2, or with value clipping 0.5 max((R - V)^2, (R - V_clipped)^2) where
/// V_clipped = V_old + clip(V - V_old, -eps_v, eps_v).
struct ppo {
    static constexpr std::string_view name = "ppo";
    using update_rule = shuffled_epochs;
    double clip_range = 0.2;
    double clip_range_vf = 0; ///< 0: no value clipping
    double ent_coef = 0;
    double vf_coef = 0.5;

    void validate() const {
        detail::require(clip_range > 0 && std::isfinite(clip_range), "clip_range must be > 0, got ", clip_range);
        detail::require(clip_range_vf >= 0 && std::isfinite(clip_range_vf), "clip_range_vf must be >= 0, got ",
                        clip_range_vf);
        detail::require(std::isfinite(ent_coef) && std::isfinite(vf_coef) && vf_coef >= 0,
                        "ent_coef and vf_coef must be finite (vf_coef >= 0)");
    }

    [[nodiscard]] policy_term_result policy_term(double log_prob, double old_log_prob, double advantage) const {
        const double ratio = std::exp(log_prob - old_log_prob);
        const double unclipped = advantage * ratio;
        const double clipped = advantage * std::clamp(ratio, 1 - clip_range, 1 + clip_range);
        const bool unclipped_is_min = unclipped <= clipped;
        return {{-std::min(unclipped, clipped), unclipped_is_min ? -unclipped : 0.0},
                ratio,
                std::abs(ratio - 1) > clip_range};
    }

    [[nodiscard]] term value_term(double value, double old_value, double target) const {
        const double error = value - target;
        if (clip_range_vf <= 0) return {0.5 * error * error, error};
        const double change = value - old_value;
        const double clipped_value = old_value + std::clamp(change, -clip_range_vf, clip_range_vf);
        const double clipped_error = clipped_value - target;
        if (error * error >= clipped_error * clipped_error) return {0.5 * error * error, error};
        const bool inside = std::abs(change) < clip_range_vf;
        return {0.5 * clipped_error * clipped_error, inside ? clipped_error : 0.0};
    }

    NLOHMANN_DEFINE_TYPE_INTRUSIVE_WITH_DEFAULT(ppo, clip_range, clip_range_vf, ent_coef, vf_coef)
};

static_assert(actor_critic_loss<ppo>);

} // namespace gbrl::rl
