#pragma once
// The trainer's former name: PPO and A2C were its only algorithms before AWR (off-policy) joined.

#include "gbrl/rl/trainers/actor_critic_trainer.hpp"

namespace gbrl::rl {

template <class ActorCritic, distribution Dist, actor_critic_loss Loss, environment Env>
using on_policy_trainer = actor_critic_trainer<ActorCritic, Dist, Loss, Env>;

} // namespace gbrl::rl
