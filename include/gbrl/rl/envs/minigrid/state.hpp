#pragma once
// What a MiniGrid episode consists of: the grid, the agent, what it carries, the step count and the
// task's own fields; its validation and its JSON form (the reference files' initial_state, which
// checkpoints use too).

#include "gbrl/core/error.hpp"
#include "gbrl/io/detail/json_reading.hpp"
#include "gbrl/rl/envs/minigrid/grid.hpp"
#include "gbrl/rl/envs/minigrid/tasks.hpp"
#include "gbrl/rl/envs/minigrid/world_object.hpp"

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace gbrl {
namespace minigrid {

/// The task's own fields, the attributes Minigrid's task classes set in _gen_grid.
struct task_fields {
    /// Fetch: the kind and color to pick up (targetType, targetColor). GoToDoor: the door (its color).
    /// PutNear: the object to put the moved one near (target_type, target_color).
    world_object target{};
    /// GoToDoor: the target door's cell. PutNear: where the target object was placed.
    position target_pos{-1, -1};
    /// PutNear: the object to move (move_type, moveColor) and where it was placed.
    world_object move{};
    position move_pos{-1, -1};

    friend bool operator==(const task_fields&, const task_fields&) = default;
};

/// The episode as the environment keeps it: a plain value with no pointers or strings (the mission is
/// its code in the task's mission vocabulary).
struct world {
    grid cells;
    position agent_pos{};
    int agent_dir = 0;
    /// An empty object when nothing is carried (Minigrid's carrying = None).
    world_object carrying{};
    int step_count = 0;
    int max_steps = 1;
    std::int32_t mission = 0;
    task_fields task{};

    friend bool operator==(const world&, const world&) = default;
};

} // namespace minigrid

/// A MiniGrid episode as data: what set_state() starts from and state() returns, with the mission as
/// its string. Read one from a reference file's initial_state with minigrid_state_from_json().
struct minigrid_state {
    minigrid::grid cells;
    minigrid::position agent_pos{};
    int agent_dir = 0;
    minigrid::world_object carrying{};
    std::string mission;
    int max_steps = 1;
    int step_count = 0;
    minigrid::task_fields task{};

    friend bool operator==(const minigrid_state&, const minigrid_state&) = default;
};

namespace minigrid::detail {

using nlohmann::json;

template <class Enum> Enum enum_from_index(const json& value, int count, std::string_view what) {
    const int index = gbrl::detail::read_value<int>(value, what);
    gbrl::detail::require(index >= 0 && index < count, what, " index ", index, " is outside 0..", count - 1);
    return static_cast<Enum>(index);
}

template <class Enum, std::size_t N>
Enum enum_from_name(const json& value, const std::array<std::string_view, N>& names, std::string_view what) {
    const auto name = value.get<std::string>();
    for (std::size_t i = 0; i < N; ++i)
        if (names[i] == name) return static_cast<Enum>(i);
    throw value_error(gbrl::detail::concat("unknown ", what, " \"", name, "\""));
}

inline position position_from_json(const json& value, std::string_view what) {
    gbrl::detail::require(value.is_array() && value.size() == 2, what, " must be [x, y], got ", value.dump());
    return {gbrl::detail::read_value<int>(value[0], what, 0), gbrl::detail::read_value<int>(value[1], what, 1)};
}

/// A cell: [object, color, state], or for a box with contents six numbers, the contents' three after.
inline world_object object_from_json(const json& value) {
    gbrl::detail::require(value.is_array() && (value.size() == 3 || value.size() == 6),
                          "a cell must be [object, color, state] (six numbers for a box with contents), got ",
                          value.dump());
    world_object object{enum_from_index<object_kind>(value[0], k_object_kinds, "object"),
                        enum_from_index<color_id>(value[1], k_colors, "color"),
                        enum_from_index<door_state>(value[2], k_door_states, "door state")};
    if (value.size() == 6) {
        gbrl::detail::require(object.kind == object_kind::box, "only a box has contents, got ", value.dump());
        object.contents_kind = enum_from_index<object_kind>(value[3], k_object_kinds, "object");
        object.contents_color = enum_from_index<color_id>(value[4], k_colors, "color");
        object.contents_state = enum_from_index<door_state>(value[5], k_door_states, "door state");
    }
    return object;
}

inline json object_to_json(const world_object& object) {
    json out =
        json::array({static_cast<int>(object.kind), static_cast<int>(object.color), static_cast<int>(object.state)});
    if (object.kind == object_kind::box && !object.contents().is_empty()) {
        out.push_back(static_cast<int>(object.contents_kind));
        out.push_back(static_cast<int>(object.contents_color));
        out.push_back(static_cast<int>(object.contents_state));
    }
    return out;
}

/// Carried objects: null, [type, color] names as the reference steps record them, or a cell's numbers.
inline world_object carrying_from_json(const json& value) {
    if (value.is_null()) return {};
    if (value.is_array() && value.size() == 2 && value[0].is_string())
        return make_object(enum_from_name<object_kind>(value[0], k_object_names, "object"),
                           enum_from_name<color_id>(value[1], k_color_names, "color"));
    return object_from_json(value);
}

inline json name_of(object_kind kind) { return std::string(k_object_names[static_cast<std::size_t>(kind)]); }
inline json name_of(color_id color) { return std::string(k_color_names[static_cast<std::size_t>(color)]); }
inline json position_to_json(position p) { return json::array({p.x, p.y}); }

} // namespace minigrid::detail

/// A state from its JSON form: the reference files' initial_state (width, height, grid[x][y], agent_pos,
/// agent_dir, mission, max_steps, carrying, task with the task's own keys), plus step_count where
/// present. Throws value_error on a malformed object; minigrid_env::set_state() checks the rest.
inline minigrid_state minigrid_state_from_json(const nlohmann::json& value, minigrid::task_family family) {
    using namespace minigrid;
    using minigrid::detail::enum_from_name;
    using minigrid::detail::position_from_json;
    try {
        minigrid_state out;
        using gbrl::detail::read_value;
        const int width = read_value<int>(value.at("width"), "width");
        const int height = read_value<int>(value.at("height"), "height");
        out.cells = grid(width, height);
        const auto& columns = value.at("grid");
        gbrl::detail::require(columns.is_array() && columns.size() == static_cast<std::size_t>(width),
                              "grid must hold ", width, " columns (grid[x][y])");
        for (int x = 0; x < width; ++x) {
            const auto& column = columns[static_cast<std::size_t>(x)];
            gbrl::detail::require(column.is_array() && column.size() == static_cast<std::size_t>(height),
                                  "grid column ", x, " must hold ", height, " cells");
            for (int y = 0; y < height; ++y)
                out.cells.set(x, y, minigrid::detail::object_from_json(column[static_cast<std::size_t>(y)]));
        }
        out.agent_pos = position_from_json(value.at("agent_pos"), "agent_pos");
        out.agent_dir = read_value<int>(value.at("agent_dir"), "agent_dir");
        out.mission = read_value<std::string>(value.at("mission"), "mission");
        out.max_steps = read_value<int>(value.at("max_steps"), "max_steps");
        out.step_count = value.contains("step_count") ? read_value<int>(value.at("step_count"), "step_count") : 0;
        out.carrying = minigrid::detail::carrying_from_json(value.value("carrying", nlohmann::json()));
        const nlohmann::json task = value.value("task", nlohmann::json::object());
        switch (family) {
        case task_family::fetch:
            out.task.target = make_object(enum_from_name<object_kind>(task.at("targetType"), k_object_names, "object"),
                                          enum_from_name<color_id>(task.at("targetColor"), k_color_names, "color"));
            break;
        case task_family::go_to_door:
            out.task.target = make_door(enum_from_name<color_id>(task.at("target_color"), k_color_names, "color"),
                                        door_state::closed);
            out.task.target_pos = position_from_json(task.at("target_pos"), "target_pos");
            break;
        case task_family::put_near:
            out.task.target = make_object(enum_from_name<object_kind>(task.at("target_type"), k_object_names, "object"),
                                          enum_from_name<color_id>(task.at("target_color"), k_color_names, "color"));
            out.task.target_pos = position_from_json(task.at("target_pos"), "target_pos");
            out.task.move = make_object(enum_from_name<object_kind>(task.at("move_type"), k_object_names, "object"),
                                        enum_from_name<color_id>(task.at("moveColor"), k_color_names, "color"));
            out.task.move_pos = position_from_json(task.at("move_pos"), "move_pos");
            break;
        default:
            break;
        }
        return out;
    } catch (const nlohmann::json::exception& bad) {
        throw value_error(gbrl::detail::concat("minigrid state: ", bad.what()));
    } catch (const model_file_error& bad) { // a number that is not exactly an int (read_value)
        throw value_error(gbrl::detail::concat("minigrid state: ", bad.what()));
    }
}

/// The JSON form minigrid_state_from_json() reads, with step_count; the task keys are Minigrid's
/// attribute names, as in the reference files.
inline nlohmann::json minigrid_state_to_json(const minigrid_state& state, minigrid::task_family family) {
    using namespace minigrid;
    using minigrid::detail::name_of;
    using minigrid::detail::position_to_json;
    nlohmann::json columns = nlohmann::json::array();
    for (int x = 0; x < state.cells.width(); ++x) {
        nlohmann::json column = nlohmann::json::array();
        for (int y = 0; y < state.cells.height(); ++y)
            column.push_back(minigrid::detail::object_to_json(state.cells[{x, y}]));
        columns.push_back(std::move(column));
    }
    nlohmann::json task = nlohmann::json::object();
    switch (family) {
    case task_family::fetch:
        task = {{"targetType", name_of(state.task.target.kind)}, {"targetColor", name_of(state.task.target.color)}};
        break;
    case task_family::go_to_door:
        task = {{"target_pos", position_to_json(state.task.target_pos)},
                {"target_color", name_of(state.task.target.color)}};
        break;
    case task_family::put_near:
        task = {{"target_pos", position_to_json(state.task.target_pos)},
                {"target_color", name_of(state.task.target.color)},
                {"target_type", name_of(state.task.target.kind)},
                {"move_pos", position_to_json(state.task.move_pos)},
                {"moveColor", name_of(state.task.move.color)},
                {"move_type", name_of(state.task.move.kind)}};
        break;
    default:
        break;
    }
    return {
        {"width", state.cells.width()},
        {"height", state.cells.height()},
        {"grid", std::move(columns)},
        {"agent_pos", position_to_json(state.agent_pos)},
        {"agent_dir", state.agent_dir},
        {"mission", state.mission},
        {"max_steps", state.max_steps},
        {"step_count", state.step_count},
        {"carrying", state.carrying.is_empty() ? nlohmann::json() : minigrid::detail::object_to_json(state.carrying)},
        {"task", std::move(task)}};
}

} // namespace gbrl
