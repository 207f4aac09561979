#pragma once
// The registered MiniGrid tasks: their ids and size parameters as Minigrid 2.3.1 registers them
// (minigrid/__init__.py), the settings each task's constructor passes to MiniGridEnv, and every mission
// string each task can produce (its mission vocabulary).

#include "gbrl/core/error.hpp"
#include "gbrl/rl/envs/minigrid/vocabulary.hpp"
#include "gbrl/rl/envs/minigrid/world_object.hpp"
#include "gbrl/rl/envs/observation.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace gbrl::minigrid {

/// The task families: one layout generator and one step rule each.
enum class task_family : std::uint8_t { door_key, empty, fetch, four_rooms, go_to_door, put_near };
inline constexpr int k_task_families = 6;

/// One registered id and what its constructor fixes.
struct task_spec {
    std::string_view id;
    task_family family;
    /// Grid width = height (Minigrid's `size`; FourRooms is always 19).
    int size;
    /// Fetch and PutNear: how many objects are generated (`numObjs`).
    int objects;
    /// Empty: the Random variants place the agent anywhere (`agent_start_pos=None`), the others at (1, 1)
    /// facing right.
    bool random_start;
    /// Minigrid's own step limit, applied inside step().
    int max_steps;
    /// Empty, Fetch, GoToDoor and PutNear pass see_through_walls=True "for maximum speed": their views
    /// show what lies behind walls. DoorKey and FourRooms keep Minigrid's default (False).
    bool see_through_walls;
};

namespace detail {
constexpr task_spec door_key(std::string_view id, int size) {
    return {id, task_family::door_key, size, 0, false, 10 * size * size, false};
}
constexpr task_spec empty_room(std::string_view id, int size, bool random_start) {
    return {id, task_family::empty, size, 0, random_start, 4 * size * size, true};
}
constexpr task_spec fetch(std::string_view id, int size, int objects) {
    return {id, task_family::fetch, size, objects, false, 5 * size * size, true};
}
// GoToDoor's limit is 4 * size^2 in 2.3.1 (100 steps recorded for 5x5); later versions use 5 * size^2.
constexpr task_spec go_to_door(std::string_view id, int size) {
    return {id, task_family::go_to_door, size, 0, false, 4 * size * size, true};
}
constexpr task_spec put_near(std::string_view id, int size, int objects) {
    return {id, task_family::put_near, size, objects, false, 5 * size, true};
}
} // namespace detail

/// Every registered id, in Minigrid's registration order.
inline constexpr std::array<task_spec, 19> k_tasks = {
    detail::door_key("MiniGrid-DoorKey-5x5-v0", 5),
    detail::door_key("MiniGrid-DoorKey-6x6-v0", 6),
    detail::door_key("MiniGrid-DoorKey-8x8-v0", 8),
    detail::door_key("MiniGrid-DoorKey-16x16-v0", 16),
    detail::empty_room("MiniGrid-Empty-5x5-v0", 5, false),
    detail::empty_room("MiniGrid-Empty-Random-5x5-v0", 5, true),
    detail::empty_room("MiniGrid-Empty-6x6-v0", 6, false),
    detail::empty_room("MiniGrid-Empty-Random-6x6-v0", 6, true),
    detail::empty_room("MiniGrid-Empty-8x8-v0", 8, false),
    detail::empty_room("MiniGrid-Empty-16x16-v0", 16, false),
    detail::fetch("MiniGrid-Fetch-5x5-N2-v0", 5, 2),
    detail::fetch("MiniGrid-Fetch-6x6-N2-v0", 6, 2),
    detail::fetch("MiniGrid-Fetch-8x8-N3-v0", 8, 3),
    task_spec{"MiniGrid-FourRooms-v0", task_family::four_rooms, 19, 0, false, 100, false},
    detail::go_to_door("MiniGrid-GoToDoor-5x5-v0", 5),
    detail::go_to_door("MiniGrid-GoToDoor-6x6-v0", 6),
    detail::go_to_door("MiniGrid-GoToDoor-8x8-v0", 8),
    detail::put_near("MiniGrid-PutNear-6x6-N2-v0", 6, 2),
    detail::put_near("MiniGrid-PutNear-8x8-N3-v0", 8, 3),
};

/// The spec of a registered id; value_error listing the known ids otherwise.
inline const task_spec& find_task(std::string_view id) {
    for (const auto& task : k_tasks)
        if (task.id == id) return task;
    std::string known;
    for (const auto& task : k_tasks) {
        if (!known.empty()) known += ", ";
        known += task.id;
    }
    throw value_error(gbrl::detail::concat("minigrid_env: unknown id \"", id, "\"; known ids: ", known));
}

/// Fetch's objects and its five phrasings (FetchEnv: "get a", ..., "you must fetch a").
inline constexpr std::array<object_kind, 2> k_fetch_kinds = {object_kind::key, object_kind::ball};
inline constexpr std::array<std::string_view, 5> k_fetch_syntax = {"get a", "go get a", "fetch a", "go fetch a",
                                                                   "you must fetch a"};
/// PutNear's objects (PutNearEnv's `types`).
inline constexpr std::array<object_kind, 3> k_put_near_kinds = {object_kind::key, object_kind::ball, object_kind::box};

/// Index of a kind in a task's list of kinds (-1 when absent).
template <std::size_t N> constexpr int kind_index(const std::array<object_kind, N>& kinds, object_kind kind) {
    for (std::size_t i = 0; i < N; ++i)
        if (kinds[i] == kind) return static_cast<int>(i);
    return -1;
}

/// Mission codes, computed from the task's choices at reset instead of looking the string up. The orders
/// are those of the missions() lists below (Minigrid's ordered placeholders, first one outermost).
constexpr std::int32_t fetch_mission_code(int syntax, color_id color, object_kind kind) {
    return (syntax * k_colors + static_cast<int>(color)) * static_cast<int>(k_fetch_kinds.size()) +
           kind_index(k_fetch_kinds, kind);
}
constexpr std::int32_t go_to_door_mission_code(color_id color) { return static_cast<std::int32_t>(color); }
/// PutNear never asks to put an object near itself (the target is another object and the objects are
/// distinct), so those 18 pairs are left out of its vocabulary: 18 x 17 = 306 missions.
constexpr std::int32_t put_near_mission_code(color_id move_color, object_kind move_kind, color_id target_color,
                                             object_kind target_kind) {
    constexpr int n_kinds = static_cast<int>(k_put_near_kinds.size());
    const int move = static_cast<int>(move_color) * n_kinds + kind_index(k_put_near_kinds, move_kind);
    const int target = static_cast<int>(target_color) * n_kinds + kind_index(k_put_near_kinds, target_kind);
    return move * (k_colors * n_kinds - 1) + (target < move ? target : target - 1);
}

/// Every mission string of a family, in code order.
inline std::vector<std::string> missions(task_family family) {
    std::vector<std::string> out;
    auto word = [](std::string_view text) { return std::string(text); };
    switch (family) {
    case task_family::door_key:
        out.push_back("use the key to open the door and then get to the goal");
        break;
    case task_family::empty:
        out.push_back("get to the green goal square");
        break;
    case task_family::four_rooms:
        out.push_back("reach the goal");
        break;
    case task_family::fetch:
        for (const auto syntax : k_fetch_syntax)
            for (const auto color : k_color_names)
                for (const auto kind : k_fetch_kinds)
                    out.push_back(word(syntax) + " " + word(color) + " " +
                                  word(k_object_names[static_cast<std::size_t>(kind)]));
        break;
    case task_family::go_to_door:
        for (const auto color : k_color_names) out.push_back("go to the " + word(color) + " door");
        break;
    case task_family::put_near:
        for (const auto move_color : k_color_names)
            for (const auto move_kind : k_put_near_kinds)
                for (const auto target_color : k_color_names)
                    for (const auto target_kind : k_put_near_kinds) {
                        if (move_color == target_color && move_kind == target_kind) continue;
                        out.push_back("put the " + word(move_color) + " " +
                                      word(k_object_names[static_cast<std::size_t>(move_kind)]) + " near the " +
                                      word(target_color) + " " +
                                      word(k_object_names[static_cast<std::size_t>(target_kind)]));
                    }
        break;
    }
    return out;
}

inline constexpr int k_view_size = 7; // Minigrid's agent_view_size
inline constexpr int k_view_cells = k_view_size * k_view_size;
inline constexpr int k_direction_feature = k_view_cells;   // feature 49
inline constexpr int k_mission_feature = k_view_cells + 1; // feature 50
inline constexpr int k_features = k_view_cells + 2;

/// The 51 closed categorical columns of a family's observations: "view i,j" (feature i * 7 + j, view cell
/// image[i][j]), "direction" and "mission". Built once per family and shared by every environment.
inline const categorical_space& family_categorical_space(task_family family) {
    static const std::array<categorical_space, k_task_families> spaces = [] {
        std::array<categorical_space, k_task_families> all;
        const std::vector<std::string> cells = cell_vocabulary();
        for (int f = 0; f < k_task_families; ++f) {
            auto& space = all[static_cast<std::size_t>(f)];
            space.columns.reserve(k_features);
            for (int i = 0; i < k_view_size; ++i)
                for (int j = 0; j < k_view_size; ++j)
                    space.columns.push_back({"view " + std::to_string(i) + "," + std::to_string(j), cells, false});
            space.columns.push_back({"direction", direction_vocabulary(), false});
            space.columns.push_back({"mission", missions(static_cast<task_family>(f)), false});
        }
        return all;
    }();
    return spaces[static_cast<std::size_t>(family)];
}

} // namespace gbrl::minigrid
