#pragma once
// The MiniGrid tasks (Minigrid 2.3.1) behind one run-time-chosen environment type, gbrl::minigrid_env.

#include "gbrl/rl/envs/minigrid/minigrid_env.hpp"
