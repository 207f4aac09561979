#pragma once
// The things a MiniGrid cell can hold, as Minigrid 2.3.1 encodes them (minigrid/core/constants.py), and
// how each behaves (minigrid/core/world_object.py).
//
// Minigrid keeps Python objects in its cells and None for an empty one; we keep a small value per cell
// whose kind is `empty` where Minigrid has None, so that a grid is a flat array that copies with memcpy.

#include <array>
#include <cstdint>
#include <string_view>

namespace gbrl::minigrid {

/// Object kinds with Minigrid's indices (OBJECT_TO_IDX). `unseen` appears only in observations;
/// `agent` is never drawn in an observation (the agent's cell shows what it carries), but it has an index.
enum class object_kind : std::uint8_t { unseen = 0, empty, wall, floor, door, key, ball, box, goal, lava, agent };
inline constexpr int k_object_kinds = 11;

/// Colors with Minigrid's indices (COLOR_TO_IDX); COLOR_NAMES lists them in this order.
enum class color_id : std::uint8_t { red = 0, green, blue, purple, yellow, grey };
inline constexpr int k_colors = 6;

/// Door states with Minigrid's indices; every other object encodes state 0 (the name "open").
enum class door_state : std::uint8_t { open = 0, closed, locked };
inline constexpr int k_door_states = 3;

inline constexpr std::array<std::string_view, k_object_kinds> k_object_names = {
    "unseen", "empty", "wall", "floor", "door", "key", "ball", "box", "goal", "lava", "agent"};
inline constexpr std::array<std::string_view, k_colors> k_color_names = {"red",    "green",  "blue",
                                                                         "purple", "yellow", "grey"};
inline constexpr std::array<std::string_view, k_door_states> k_state_names = {"open", "closed", "locked"};

/// One cell's content: (kind, color, state) exactly as Minigrid's encode() gives it, plus the content of
/// a box. Minigrid's boxes may hold any object; ours hold one object without contents of its own (no
/// registered task nests boxes, and a nested box would only lose its inner contents when toggled open).
struct world_object {
    object_kind kind = object_kind::empty;
    color_id color = color_id::red;
    door_state state = door_state::open;
    object_kind contents_kind = object_kind::empty;
    color_id contents_color = color_id::red;
    door_state contents_state = door_state::open;

    [[nodiscard]] constexpr bool is_empty() const { return kind == object_kind::empty; }
    /// What toggling a box leaves in its cell (an empty cell for a box without contents).
    [[nodiscard]] constexpr world_object contents() const { return {contents_kind, contents_color, contents_state}; }

    friend constexpr bool operator==(const world_object&, const world_object&) = default;
};

/// Minigrid's constructors with their default colors (Wall() is grey, Goal() green, Lava() red).
constexpr world_object make_wall(color_id color = color_id::grey) { return {object_kind::wall, color}; }
constexpr world_object make_goal() { return {object_kind::goal, color_id::green}; }
constexpr world_object make_lava() { return {object_kind::lava, color_id::red}; }
constexpr world_object make_door(color_id color, door_state state) { return {object_kind::door, color, state}; }
constexpr world_object make_object(object_kind kind, color_id color) { return {kind, color}; }
constexpr world_object make_box(color_id color, world_object contents = {}) {
    return {object_kind::box, color, door_state::open, contents.kind, contents.color, contents.state};
}

/// May the agent stand on it (Minigrid: `cell is None or cell.can_overlap()`)? Goal, floor and lava
/// may be walked onto; a door only while open.
constexpr bool can_enter(const world_object& object) {
    switch (object.kind) {
    case object_kind::empty:
    case object_kind::floor:
    case object_kind::goal:
    case object_kind::lava:
        return true;
    case object_kind::door:
        return object.state == door_state::open;
    default:
        return false;
    }
}

/// Keys, balls and boxes can be picked up.
constexpr bool can_pickup(const world_object& object) {
    return object.kind == object_kind::key || object.kind == object_kind::ball || object.kind == object_kind::box;
}

/// Walls and doors that are not open block the view (process_vis); everything else lets it through.
constexpr bool see_behind(const world_object& object) {
    if (object.kind == object_kind::wall) return false;
    if (object.kind == object_kind::door) return object.state == door_state::open;
    return true;
}

} // namespace gbrl::minigrid
