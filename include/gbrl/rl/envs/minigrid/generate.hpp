#pragma once
// Layout generation at reset: each task's _gen_grid of Minigrid 2.3.1, drawing from gbrl::rng instead of
// numpy (the same laws, not the same numbers), with MiniGridEnv's place_obj / place_agent rejection
// sampling. Draws happen in Minigrid's order, so the structure of every layout law is Minigrid's.

#include "gbrl/core/error.hpp"
#include "gbrl/core/rng.hpp"
#include "gbrl/rl/envs/minigrid/grid.hpp"
#include "gbrl/rl/envs/minigrid/state.hpp"
#include "gbrl/rl/envs/minigrid/tasks.hpp"
#include "gbrl/rl/envs/minigrid/world_object.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>

namespace gbrl::minigrid {

namespace detail {

/// The layout being generated and the generator it draws from.
class layout_builder {
  public:
    layout_builder(world& w, rng& random) : w_(w), random_(random) {}

    /// _rand_int(low, high): uniform in [low, high).
    int rand_int(int low, int high) {
        return low + static_cast<int>(random_.below(static_cast<std::uint64_t>(high - low)));
    }
    color_id rand_color() { return static_cast<color_id>(rand_int(0, k_colors)); }

    /// place_obj(obj, top, size, reject_fn): uniform positions in the rectangle (clipped to the grid)
    /// until one is an empty cell, not the agent's, and not rejected. Minigrid retries without end; every
    /// registered layout has free cells, so the cap only turns a bug into an error instead of a hang.
    template <class Reject> position place(const world_object& object, position top, position size, Reject reject) {
        top = {std::max(top.x, 0), std::max(top.y, 0)};
        const int x_end = std::min(top.x + size.x, w_.cells.width());
        const int y_end = std::min(top.y + size.y, w_.cells.height());
        for (int tries = 0; tries < 1'000'000; ++tries) {
            const int x = rand_int(top.x, x_end);
            const int y = rand_int(top.y, y_end);
            const position p = {x, y};
            if (!w_.cells[p].is_empty() || p == w_.agent_pos || reject(p)) continue;
            w_.cells[p] = object;
            return p;
        }
        throw value_error("minigrid_env: rejection sampling failed to place an object");
    }
    position place(const world_object& object, position top, position size) {
        return place(object, top, size, [](position) { return false; });
    }
    position place(const world_object& object) { return place(object, {0, 0}, whole()); }

    /// place_agent(top, size): a free cell as for place_obj (nothing is put there), then a uniform direction.
    void place_agent(position top, position size) {
        w_.agent_pos = {-1, -1};
        // place_obj(None, ...) "sets" None on an empty cell: nothing changes but the position.
        w_.agent_pos = place(world_object{}, top, size);
        w_.agent_dir = rand_int(0, k_directions);
    }
    void place_agent() { place_agent({0, 0}, whole()); }

    [[nodiscard]] position whole() const { return {w_.cells.width(), w_.cells.height()}; }

  private:
    world& w_;
    rng& random_;
};

/// DoorKeyEnv: a vertical wall at a random column splits the room; the agent and a yellow key are on the
/// left, the goal in the bottom-right corner, and a locked yellow door somewhere in the wall.
inline void generate_door_key(world& w, layout_builder& b, int size) {
    w.cells.wall_rectangle(0, 0, size, size);
    w.cells.set(size - 2, size - 2, make_goal());
    const int split = b.rand_int(2, size - 2);
    w.cells.vertical_wall(split, 0);
    b.place_agent({0, 0}, {split, size});
    // rand_int(1, width - 2): the door is never in the row just above the bottom wall.
    const int door_row = b.rand_int(1, size - 2);
    w.cells.set(split, door_row, make_door(color_id::yellow, door_state::locked));
    b.place(make_object(object_kind::key, color_id::yellow), {0, 0}, {split, size});
    w.mission = 0;
}

/// EmptyEnv: a walled room with the goal in the bottom-right corner; the agent at (1, 1) facing right,
/// or (Random variants) anywhere free with a random direction.
inline void generate_empty(world& w, layout_builder& b, int size, bool random_start) {
    w.cells.wall_rectangle(0, 0, size, size);
    w.cells.set(size - 2, size - 2, make_goal());
    if (random_start) {
        b.place_agent();
    } else {
        w.agent_pos = {1, 1};
        w.agent_dir = 0;
    }
    w.mission = 0;
}

/// FetchEnv: `objects` keys and balls of random colors (repeats allowed) anywhere free, then the agent;
/// one of the objects is the target, named with one of five phrasings.
inline void generate_fetch(world& w, layout_builder& b, int size, int objects) {
    w.cells.wall_rectangle(0, 0, size, size);
    std::array<world_object, 8> placed{};
    for (int n = 0; n < objects; ++n) {
        const object_kind kind = k_fetch_kinds[static_cast<std::size_t>(b.rand_int(0, 2))];
        const color_id color = b.rand_color();
        placed[static_cast<std::size_t>(n)] = make_object(kind, color);
        b.place(placed[static_cast<std::size_t>(n)]);
    }
    b.place_agent();
    const world_object target = placed[static_cast<std::size_t>(b.rand_int(0, objects))];
    w.task.target = target;
    const int syntax = b.rand_int(0, static_cast<int>(k_fetch_syntax.size()));
    w.mission = fetch_mission_code(syntax, target.color, target.kind);
}

/// FourRoomsEnv: a 19 x 19 grid split into four 9 x 9 rooms by walls with one gap each, the agent and
/// then the goal anywhere free.
inline void generate_four_rooms(world& w, layout_builder& b, int size) {
    w.cells.wall_rectangle(0, 0, size, size);
    const int room_w = size / 2;
    const int room_h = size / 2;
    for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 2; ++i) {
            const int left = i * room_w;
            const int top = j * room_h;
            const int right = left + room_w;
            const int bottom = top + room_h;
            if (i + 1 < 2) {
                w.cells.vertical_wall(right, top, room_h);
                w.cells.set(right, b.rand_int(top + 1, bottom), world_object{});
            }
            if (j + 1 < 2) {
                w.cells.horizontal_wall(left, bottom, room_w);
                w.cells.set(b.rand_int(left + 1, right), bottom, world_object{});
            }
        }
    b.place_agent();
    b.place(make_goal());
    w.mission = 0;
}

/// GoToDoorEnv: a room of random width and height (5..size) in the top-left corner of the grid (the
/// cells beyond it stay empty), one closed door of a distinct color on each wall, the agent inside,
/// one door the target.
inline void generate_go_to_door(world& w, layout_builder& b, int size) {
    const int width = b.rand_int(5, size + 1);
    const int height = b.rand_int(5, size + 1);
    w.cells.wall_rectangle(0, 0, width, height);
    const std::array<position, 4> doors = {
        position{b.rand_int(2, width - 2), 0}, position{b.rand_int(2, width - 2), height - 1},
        position{0, b.rand_int(2, height - 2)}, position{width - 1, b.rand_int(2, height - 2)}};
    std::array<color_id, 4> colors{};
    for (int n = 0; n < 4;) {
        const color_id color = b.rand_color();
        if (std::find(colors.begin(), colors.begin() + n, color) != colors.begin() + n) continue;
        colors[static_cast<std::size_t>(n++)] = color;
    }
    for (std::size_t d = 0; d < doors.size(); ++d)
        w.cells.set(doors[d].x, doors[d].y, make_door(colors[d], door_state::closed));
    b.place_agent({0, 0}, {width, height});
    const auto target = static_cast<std::size_t>(b.rand_int(0, 4));
    w.task.target_pos = doors[target];
    w.task.target = make_door(colors[target], door_state::closed);
    w.mission = go_to_door_mission_code(colors[target]);
}

/// PutNearEnv: `objects` distinct (kind, color) keys, balls and boxes (empty boxes), none within one
/// cell of another, then the agent; one object is to be moved, another is the target.
inline void generate_put_near(world& w, layout_builder& b, int size, int objects) {
    w.cells.wall_rectangle(0, 0, size, size);
    std::array<world_object, 8> placed{};
    std::array<position, 8> where{};
    int n = 0;
    while (n < objects) {
        const object_kind kind = k_put_near_kinds[static_cast<std::size_t>(b.rand_int(0, 3))];
        const color_id color = b.rand_color();
        const world_object object = make_object(kind, color);
        if (std::find(placed.begin(), placed.begin() + n, object) != placed.begin() + n) continue;
        const auto near_placed = [&](position p) {
            for (int k = 0; k < n; ++k)
                if (std::abs(p.x - where[static_cast<std::size_t>(k)].x) <= 1 &&
                    std::abs(p.y - where[static_cast<std::size_t>(k)].y) <= 1)
                    return true;
            return false;
        };
        where[static_cast<std::size_t>(n)] = b.place(object, {0, 0}, b.whole(), near_placed);
        placed[static_cast<std::size_t>(n++)] = object;
    }
    b.place_agent();
    const int move = b.rand_int(0, objects);
    int target = move;
    while (target == move) target = b.rand_int(0, objects);
    w.task.move = placed[static_cast<std::size_t>(move)];
    w.task.move_pos = where[static_cast<std::size_t>(move)];
    w.task.target = placed[static_cast<std::size_t>(target)];
    w.task.target_pos = where[static_cast<std::size_t>(target)];
    w.mission = put_near_mission_code(w.task.move.color, w.task.move.kind, w.task.target.color, w.task.target.kind);
}

} // namespace detail

/// A new episode of `task` drawn from `random`: MiniGridEnv.reset (agent_pos (-1, -1) while the layout
/// is built, nothing carried, step count 0) around the task's _gen_grid.
inline world generate(const task_spec& task, rng& random) {
    world w;
    w.cells = grid(task.size, task.size);
    w.agent_pos = {-1, -1};
    w.max_steps = task.max_steps;
    detail::layout_builder b(w, random);
    switch (task.family) {
    case task_family::door_key:
        detail::generate_door_key(w, b, task.size);
        break;
    case task_family::empty:
        detail::generate_empty(w, b, task.size, task.random_start);
        break;
    case task_family::fetch:
        detail::generate_fetch(w, b, task.size, task.objects);
        break;
    case task_family::four_rooms:
        detail::generate_four_rooms(w, b, task.size);
        break;
    case task_family::go_to_door:
        detail::generate_go_to_door(w, b, task.size);
        break;
    case task_family::put_near:
        detail::generate_put_near(w, b, task.size, task.objects);
        break;
    }
    return w;
}

} // namespace gbrl::minigrid
