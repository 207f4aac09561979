#pragma once
// Every environment header, in one include.

#include "gbrl/rl/envs/acrobot.hpp"
#include "gbrl/rl/envs/cartpole.hpp"
#include "gbrl/rl/envs/environment.hpp"
#include "gbrl/rl/envs/mountain_car.hpp"
#include "gbrl/rl/envs/mountain_car_continuous.hpp"
#include "gbrl/rl/envs/pendulum.hpp"
#include "gbrl/rl/envs/registry.hpp"
#include "gbrl/rl/envs/spaces.hpp"
#include "gbrl/rl/envs/time_limit.hpp"
#include "gbrl/rl/envs/vector_env.hpp"
#if defined(GBRL_HAS_BOX2D)
#include "gbrl/rl/envs/lunar_lander.hpp" // needs Box2D (gbrl::box2d_envs)
#endif
