#pragma once
// The actor-critic loss concept and the one routine that turns any such loss into per-sample
// gradients.
//
// A loss is a sum over samples of policy_term(log_prob) + vf_coef * value_term(V) - ent_coef *
// entropy. A loss policy supplies the two per-sample terms with their derivatives, and names the
// update rule that says what the algorithm does with its data (update_rules.hpp); everything else
// (distribution derivatives, entropy, the distribution's own parameters, statistics) is shared here,
// so PPO, A2C and AWR differ only where their formulas differ.

#include "gbrl/rl/distributions/distribution.hpp"
#include "gbrl/rl/losses/loss_batch.hpp"
#include "gbrl/rl/trainers/update_rules.hpp"

#include <cmath>
#include <concepts>
#include <string_view>
#include <type_traits>
#include <vector>

namespace gbrl::rl {

/// A per-sample term and its derivative with respect to its argument.
struct term {
    double loss = 0;
    double derivative = 0;
};

/// One sample's policy term, with what the statistics need.
struct policy_term_result {
    term value;
    double ratio = 1;
    bool clipped = false;
};

template <class L>
concept actor_critic_loss = requires(const L& loss, double x) {
    { L::name } -> std::convertible_to<std::string_view>;
    { loss.policy_term(x, x, x) } -> std::same_as<policy_term_result>; ///< (log_prob, old_log_prob, advantage)
    { loss.value_term(x, x, x) } -> std::same_as<term>;                ///< (value, old_value, return)
    { loss.ent_coef } -> std::convertible_to<double>;
    { loss.vf_coef } -> std::convertible_to<double>;
    requires update_rule<typename L::update_rule>;
};

/// Per-sample gradients of the loss for a minibatch (see loss_gradients).
template <actor_critic_loss Loss, distribution Dist>
loss_gradients compute_loss_gradients(const Loss& loss, const Dist& dist, const loss_batch& batch) {
    const auto n = static_cast<index_t>(batch.values.size());
    const int n_params = dist.n_params();
    constexpr bool k_own_parameters = parameterized_distribution<Dist>;
    loss_gradients out;
    out.policy.resize(n, n_params);
    out.value.resize(static_cast<std::size_t>(n));
    std::size_t n_own = 0;
    if constexpr (k_own_parameters) n_own = dist.parameters().size();
    out.distribution_parameters.assign(n_own, 0.0);
    std::vector<double> d_log_prob(static_cast<std::size_t>(n_params));
    std::vector<double> d_entropy(static_cast<std::size_t>(n_params));
    std::vector<double> d_own_log_prob(n_own), d_own_entropy(n_own);
    loss_statistics& stats = out.statistics;

    for (index_t i = 0; i < n; ++i) {
        const auto s = static_cast<std::size_t>(i);
        const float* params = batch.policy_params.row(i).data();
        const float* action = batch.actions.row(i).data();
        double log_prob = 0;
        double entropy = 0;
        // A distribution that computes all four at once (categorical: one softmax) says so by having evaluate.
        if constexpr (requires {
                          dist.evaluate(params, action, log_prob, entropy, d_log_prob.data(), d_entropy.data());
                      }) {
            dist.evaluate(params, action, log_prob, entropy, d_log_prob.data(), d_entropy.data());
        } else {
            log_prob = dist.log_prob(params, action);
            entropy = dist.entropy(params);
            dist.log_prob_gradient(params, action, d_log_prob.data());
            dist.entropy_gradient(params, d_entropy.data());
        }
        const policy_term_result policy = loss.policy_term(log_prob, batch.old_log_probs[s], batch.advantages[s]);
        const term value = loss.value_term(batch.values[s], batch.old_values[s], batch.returns[s]);
        for (int k = 0; k < n_params; ++k)
            out.policy(i, k) = static_cast<float>(policy.value.derivative * d_log_prob[static_cast<std::size_t>(k)] -
                                                  loss.ent_coef * d_entropy[static_cast<std::size_t>(k)]);
        out.value[s] = static_cast<float>(loss.vf_coef * value.derivative);
        if constexpr (k_own_parameters) {
            dist.log_prob_parameter_gradient(params, action, d_own_log_prob.data());
            dist.entropy_parameter_gradient(params, d_own_entropy.data());
            for (std::size_t k = 0; k < n_own; ++k)
                out.distribution_parameters[k] +=
                    (policy.value.derivative * d_own_log_prob[k] - loss.ent_coef * d_own_entropy[k]) /
                    static_cast<double>(n);
        }

        stats.policy_loss += policy.value.loss;
        stats.value_loss += value.loss;
        stats.entropy_loss -= entropy;
        stats.approx_kl += (policy.ratio - 1) - std::log(policy.ratio);
        stats.clip_fraction += policy.clipped ? 1.0 : 0.0;
    }
    const double scale = n > 0 ? 1.0 / static_cast<double>(n) : 0.0;
    stats.policy_loss *= scale;
    stats.value_loss *= scale;
    stats.entropy_loss *= scale;
    stats.approx_kl *= scale;
    stats.clip_fraction *= scale;
    return out;
}

} // namespace gbrl::rl
