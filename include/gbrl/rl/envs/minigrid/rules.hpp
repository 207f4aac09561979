#pragma once
// One step of a MiniGrid task: MiniGridEnv.step of Minigrid 2.3.1 (minigrid_env.py), then the task's
// own step override (FetchEnv, GoToDoorEnv, PutNearEnv).

#include "gbrl/rl/envs/minigrid/grid.hpp"
#include "gbrl/rl/envs/minigrid/state.hpp"
#include "gbrl/rl/envs/minigrid/tasks.hpp"
#include "gbrl/rl/envs/minigrid/world_object.hpp"

#include <cstdlib>

namespace gbrl::minigrid {

/// Minigrid's Actions.
enum class action : int { left = 0, right, forward, pickup, drop, toggle, done };
inline constexpr int k_actions = 7;

/// What a step did, for the task overrides and the caller.
struct step_outcome {
    double reward = 0;
    bool terminated = false;
    bool truncated = false;
    /// The carried object was put down in front of the agent (a drop onto an occupied cell does nothing).
    bool dropped = false;
};

/// Minigrid's _reward(): 1 - 0.9 * step_count / max_steps, with the step just taken counted.
inline double success_reward(const world& w) {
    return 1 - 0.9 * (static_cast<double>(w.step_count) / static_cast<double>(w.max_steps));
}

/// Toggle (WorldObj.toggle): a locked door opens only for a carried key of its color; a closed or open
/// door swaps; a box is replaced by its contents (an empty box simply vanishes: toggling the move
/// object of PutNear-v0 when it is a box destroys it, Minigrid's own bug, kept for parity).
inline void toggle(world& w, position p) {
    world_object& object = w.cells[p];
    if (object.kind == object_kind::door) {
        if (object.state == door_state::locked) {
            if (w.carrying.kind == object_kind::key && w.carrying.color == object.color)
                object.state = door_state::open;
        } else {
            object.state = object.state == door_state::open ? door_state::closed : door_state::open;
        }
    } else if (object.kind == object_kind::box) {
        object = object.contents();
    }
}

/// MiniGridEnv.step. The cell in front of an agent standing on the grid's edge (possible only in a
/// hand-made state: every task walls its border) counts as a wall, where Minigrid would fail an assert.
inline step_outcome base_step(world& w, action a) {
    ++w.step_count;
    step_outcome out;
    const position front = w.agent_pos + direction_vector(w.agent_dir);
    const bool inside = w.cells.contains(front);
    const world_object ahead = inside ? w.cells[front] : make_wall();
    switch (a) {
    case action::left:
        w.agent_dir = (w.agent_dir + k_directions - 1) % k_directions;
        break;
    case action::right:
        w.agent_dir = (w.agent_dir + 1) % k_directions;
        break;
    case action::forward:
        if (can_enter(ahead)) w.agent_pos = front;
        if (ahead.kind == object_kind::goal) {
            out.terminated = true;
            out.reward = success_reward(w);
        }
        if (ahead.kind == object_kind::lava) out.terminated = true;
        break;
    case action::pickup:
        if (can_pickup(ahead) && w.carrying.is_empty()) {
            w.carrying = ahead;
            w.cells[front] = world_object{};
        }
        break;
    case action::drop:
        if (inside && ahead.is_empty() && !w.carrying.is_empty()) {
            w.cells[front] = w.carrying;
            w.carrying = world_object{};
            out.dropped = true;
        }
        break;
    case action::toggle:
        if (inside) toggle(w, front);
        break;
    case action::done:
        break;
    }
    // Minigrid's own time limit, inside step(): the step that reaches max_steps is truncated, even when
    // it also terminates.
    out.truncated = w.step_count >= w.max_steps;
    return out;
}

/// The step of a task: the base step, then the family's override.
inline step_outcome task_step(world& w, task_family family, action a) {
    const world_object carried_before = w.carrying;
    step_outcome out = base_step(w, a);
    switch (family) {
    case task_family::fetch:
        // Anything in hand ends the episode, rewarded when it is the wanted kind and color (any copy:
        // Fetch may generate two equal objects).
        if (!w.carrying.is_empty()) {
            const bool wanted = w.carrying.kind == w.task.target.kind && w.carrying.color == w.task.target.color;
            out.reward = wanted ? success_reward(w) : 0.0;
            out.terminated = true;
        }
        break;
    case task_family::go_to_door: {
        // Toggling (opening a door) ends the episode unrewarded; `done` ends it, rewarded when the agent
        // stands next to the target door (4-neighbourhood).
        if (a == action::toggle) out.terminated = true;
        if (a == action::done) {
            const int dx = std::abs(w.agent_pos.x - w.task.target_pos.x);
            const int dy = std::abs(w.agent_pos.y - w.task.target_pos.y);
            if ((dx == 0 && dy == 1) || (dy == 0 && dx == 1)) out.reward = success_reward(w);
            out.terminated = true;
        }
        break;
    }
    case task_family::put_near: {
        // Picking up anything but the object to move ends the episode; so does any drop while carrying,
        // even one onto an occupied cell that leaves the object in hand. A drop that puts the object
        // within one cell (8-neighbourhood) of the target's original position is rewarded.
        if (a == action::pickup && !w.carrying.is_empty() &&
            (w.carrying.kind != w.task.move.kind || w.carrying.color != w.task.move.color))
            out.terminated = true;
        if (a == action::drop && !carried_before.is_empty()) {
            if (out.dropped) {
                const position front = w.agent_pos + direction_vector(w.agent_dir);
                if (std::abs(front.x - w.task.target_pos.x) <= 1 && std::abs(front.y - w.task.target_pos.y) <= 1)
                    out.reward = success_reward(w);
            }
            out.terminated = true;
        }
        break;
    }
    default:
        break;
    }
    return out;
}

} // namespace gbrl::minigrid
