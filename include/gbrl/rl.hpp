#pragma once
// Everything of gbrl's reinforcement learning, in one include (the core is in gbrl/gbrl.hpp).

#include "gbrl/gbrl.hpp"

#include "gbrl/rl/actor_critic.hpp"
#include "gbrl/rl/adam.hpp"
#include "gbrl/rl/buffers/gae.hpp"
#include "gbrl/rl/distributions/categorical.hpp"
#include "gbrl/rl/distributions/diag_gaussian.hpp"
#include "gbrl/rl/distributions/distribution.hpp"
#include "gbrl/rl/envs/envs.hpp"
#include "gbrl/rl/gradient_clipping.hpp"
#include "gbrl/rl/losses/a2c.hpp"
#include "gbrl/rl/losses/actor_critic_loss.hpp"
#include "gbrl/rl/losses/loss_batch.hpp"
#include "gbrl/rl/losses/ppo.hpp"
#include "gbrl/rl/trainers/checkpoint.hpp"
#include "gbrl/rl/trainers/from_config.hpp"
#include "gbrl/rl/trainers/learning_curve.hpp"
#include "gbrl/rl/trainers/on_policy_config.hpp"
#include "gbrl/rl/trainers/on_policy_trainer.hpp"
#include "gbrl/rl/trainers/reward_normalizer.hpp"
