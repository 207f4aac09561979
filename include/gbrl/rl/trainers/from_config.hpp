#pragma once
// The library types an on_policy_config describes: the actor-critic settings and the losses (each
// loss names its update rule, which reads its own settings from the config).

#include "gbrl/rl/actor_critic.hpp"
#include "gbrl/rl/envs/environment.hpp"
#include "gbrl/rl/losses/a2c.hpp"
#include "gbrl/rl/losses/awr.hpp"
#include "gbrl/rl/losses/ppo.hpp"
#include "gbrl/rl/trainers/on_policy_config.hpp"

namespace gbrl::rl {

/// Actor-critic settings for observations of n_numeric columns and a policy of n_policy_outputs.
inline actor_critic_settings actor_critic_settings_of(const on_policy_config& config, int n_numeric,
                                                      int n_policy_outputs) {
    actor_critic_settings settings;
    settings.n_numeric = n_numeric;
    settings.n_policy_outputs = n_policy_outputs;
    settings.tree.max_depth = config.max_depth;
    settings.tree.n_bins = config.n_bins;
    settings.policy_lr = {schedule_kind::constant, config.policy_lr, config.policy_lr, 0};
    settings.value_lr = {schedule_kind::constant, config.value_lr, config.value_lr, 0};
    settings.max_policy_grad_norm = config.max_policy_grad_norm;
    settings.max_value_grad_norm = config.max_value_grad_norm;
    settings.n_threads = config.n_threads;
    return settings;
}

/// Actor-critic settings for an environment's observations: its numeric columns, and its categorical
/// columns with their vocabularies (which seed the ensembles' dictionaries).
template <environment Env>
actor_critic_settings actor_critic_settings_for(const on_policy_config& config, const Env& prototype,
                                                int n_policy_outputs) {
    actor_critic_settings settings =
        actor_critic_settings_of(config, static_cast<int>(prototype.observation_space().size()), n_policy_outputs);
    const categorical_space space = categorical_space_of(prototype);
    settings.n_categorical = static_cast<int>(space.size());
    for (const categorical_column& column : space.columns) settings.categories.push_back(column.vocabulary);
    return settings;
}

inline ppo ppo_of(const on_policy_config& config) {
    ppo loss;
    loss.clip_range = config.clip_range;
    loss.clip_range_vf = config.clip_range_vf;
    loss.ent_coef = config.ent_coef;
    loss.vf_coef = config.vf_coef;
    loss.validate();
    return loss;
}

inline a2c a2c_of(const on_policy_config& config) {
    a2c loss;
    loss.ent_coef = config.ent_coef;
    loss.vf_coef = config.vf_coef;
    loss.validate();
    return loss;
}

inline awr awr_of(const on_policy_config& config) {
    awr loss;
    loss.beta = config.awr_beta;
    loss.weights_max = config.weights_max;
    loss.ent_coef = config.ent_coef;
    loss.vf_coef = config.vf_coef;
    loss.validate();
    return loss;
}

} // namespace gbrl::rl
