// The layouts minigrid_env generates at reset: valid for every registered task (checked with a
// breadth-first search where reachability matters), varied across seeds, and determined by the seed.

#include <catch2/catch.hpp>
#include <gbrl/rl/envs/minigrid.hpp>

#include <cstdlib>
#include <deque>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace {

namespace mg = gbrl::minigrid;
using gbrl::minigrid_env;
using mg::color_id;
using mg::door_state;
using mg::object_kind;

/// Cells reachable from `from` by 4-neighbour moves: through cells the agent can enter, and through
/// objects it can pick up (it carries them away; DoorKey's key may stand in its one-cell corridor).
/// Doors are reached; `doors_open` lets the search pass them (as after unlocking), else only open ones.
std::vector<std::vector<bool>> reachable(const mg::grid& cells, mg::position from, bool doors_open) {
    std::vector<std::vector<bool>> seen(static_cast<std::size_t>(cells.width()),
                                        std::vector<bool>(static_cast<std::size_t>(cells.height()), false));
    std::deque<mg::position> queue{from};
    seen[static_cast<std::size_t>(from.x)][static_cast<std::size_t>(from.y)] = true;
    while (!queue.empty()) {
        const auto p = queue.front();
        queue.pop_front();
        for (int d = 0; d < 4; ++d) {
            const auto q = p + mg::direction_vector(d);
            if (!cells.contains(q) || seen[static_cast<std::size_t>(q.x)][static_cast<std::size_t>(q.y)]) continue;
            const auto& cell = cells[q];
            const bool door = cell.kind == object_kind::door;
            const bool passable = mg::can_enter(cell) || mg::can_pickup(cell) || (doors_open && door);
            if (!passable && !door) continue;
            seen[static_cast<std::size_t>(q.x)][static_cast<std::size_t>(q.y)] = true;
            if (passable) queue.push_back(q);
        }
    }
    return seen;
}

bool at(const std::vector<std::vector<bool>>& seen, mg::position p) {
    return seen[static_cast<std::size_t>(p.x)][static_cast<std::size_t>(p.y)];
}

std::vector<mg::position> find_all(const mg::grid& cells, object_kind kind) {
    std::vector<mg::position> out;
    for (int x = 0; x < cells.width(); ++x)
        for (int y = 0; y < cells.height(); ++y)
            if (cells[{x, y}].kind == kind) out.push_back({x, y});
    return out;
}

bool border_is_walls(const mg::grid& cells, int width, int height, bool doors_allowed) {
    for (int x = 0; x < width; ++x)
        for (int y = 0; y < height; ++y) {
            if (x != 0 && y != 0 && x != width - 1 && y != height - 1) continue;
            const auto kind = cells[{x, y}].kind;
            if (kind != object_kind::wall && !(doors_allowed && kind == object_kind::door)) return false;
        }
    return true;
}

std::string name(const mg::world_object& object) {
    return std::string(mg::k_color_names[static_cast<std::size_t>(object.color)]) + " " +
           std::string(mg::k_object_names[static_cast<std::size_t>(object.kind)]);
}

/// Checks one freshly reset layout of `env`'s task; returns a short text of the layout, for variety.
std::string check_layout(const minigrid_env& env) {
    const auto& w = env.world();
    const auto& task = env.task();
    const auto& cells = w.cells;
    INFO(env.id());
    REQUIRE(cells.width() == task.size);
    REQUIRE(cells.height() == task.size);
    CHECK(w.step_count == 0);
    CHECK(w.max_steps == task.max_steps);
    CHECK(w.carrying.is_empty());
    REQUIRE(cells.contains(w.agent_pos));
    CHECK(cells[w.agent_pos].is_empty());
    CHECK((w.agent_dir >= 0 && w.agent_dir < 4));
    const auto from_agent = reachable(cells, w.agent_pos, false);
    const auto goals = find_all(cells, object_kind::goal);

    switch (task.family) {
    case mg::task_family::door_key: {
        CHECK(border_is_walls(cells, task.size, task.size, false));
        REQUIRE(goals.size() == 1);
        CHECK(goals[0] == mg::position{task.size - 2, task.size - 2});
        const auto doors = find_all(cells, object_kind::door);
        const auto keys = find_all(cells, object_kind::key);
        REQUIRE(doors.size() == 1);
        REQUIRE(keys.size() == 1);
        CHECK(cells[doors[0]] == mg::make_door(color_id::yellow, door_state::locked));
        CHECK(cells[keys[0]] == mg::make_object(object_kind::key, color_id::yellow));
        // The key is reachable without passing the door, the goal is not, and is once the door opens.
        CHECK(at(from_agent, keys[0]));
        CHECK_FALSE(at(from_agent, goals[0]));
        CHECK(at(from_agent, doors[0]));
        CHECK(at(reachable(cells, w.agent_pos, true), goals[0]));
        CHECK(w.agent_pos.x < doors[0].x);
        CHECK(keys[0].x < doors[0].x);
        CHECK(env.mission() == "use the key to open the door and then get to the goal");
        break;
    }
    case mg::task_family::empty:
        CHECK(border_is_walls(cells, task.size, task.size, false));
        REQUIRE(goals.size() == 1);
        CHECK(goals[0] == mg::position{task.size - 2, task.size - 2});
        if (!task.random_start) {
            CHECK(w.agent_pos == mg::position{1, 1});
            CHECK(w.agent_dir == 0);
        }
        CHECK(at(from_agent, goals[0]));
        CHECK(env.mission() == "get to the green goal square");
        break;
    case mg::task_family::four_rooms: {
        CHECK(border_is_walls(cells, task.size, task.size, false));
        REQUIRE(goals.size() == 1);
        CHECK(goals[0] != w.agent_pos);
        CHECK(at(from_agent, goals[0]));
        // The inner walls along x = 9 and y = 9 have exactly four gaps, one per room boundary.
        int gaps = 0;
        for (int i = 1; i < task.size - 1; ++i) {
            if (i != 9) gaps += cells[{9, i}].kind == object_kind::wall ? 0 : 1;
            if (i != 9) gaps += cells[{i, 9}].kind == object_kind::wall ? 0 : 1;
        }
        CHECK(gaps == 4);
        CHECK(env.mission() == "reach the goal");
        break;
    }
    case mg::task_family::fetch: {
        CHECK(border_is_walls(cells, task.size, task.size, false));
        int objects = 0;
        bool target_present = false;
        for (int x = 1; x < task.size - 1; ++x)
            for (int y = 1; y < task.size - 1; ++y) {
                const auto& cell = cells[{x, y}];
                if (cell.is_empty()) continue;
                CHECK((cell.kind == object_kind::key || cell.kind == object_kind::ball));
                ++objects;
                target_present = target_present || cell == w.task.target;
            }
        CHECK(objects == task.objects);
        CHECK(target_present);
        const auto mission = env.mission();
        CHECK(mission.size() > name(w.task.target).size());
        CHECK(mission.substr(mission.size() - name(w.task.target).size()) == name(w.task.target));
        break;
    }
    case mg::task_family::go_to_door: {
        // The room fills the top-left corner; beyond it the grid is empty.
        int width = 0;
        int height = 0;
        while (width < task.size && cells[{width, 0}].kind != object_kind::empty) ++width;
        while (height < task.size && cells[{0, height}].kind != object_kind::empty) ++height;
        CHECK((width >= 5 && width <= task.size && height >= 5 && height <= task.size));
        CHECK(border_is_walls(cells, width, height, true));
        CHECK((w.agent_pos.x > 0 && w.agent_pos.x < width - 1 && w.agent_pos.y > 0 && w.agent_pos.y < height - 1));
        const auto doors = find_all(cells, object_kind::door);
        REQUIRE(doors.size() == 4);
        std::set<color_id> colors;
        int top = 0, bottom = 0, left = 0, right = 0;
        for (const auto& d : doors) {
            CHECK(cells[d].state == door_state::closed);
            colors.insert(cells[d].color);
            top += d.y == 0 ? 1 : 0;
            bottom += d.y == height - 1 ? 1 : 0;
            left += d.x == 0 ? 1 : 0;
            right += d.x == width - 1 ? 1 : 0;
            // Never in a corner or next to one (rand_int(2, width - 2)).
            CHECK(((d.x >= 2 && d.x <= width - 3) || (d.y >= 2 && d.y <= height - 3)));
        }
        CHECK(colors.size() == 4);
        CHECK((top == 1 && bottom == 1 && left == 1 && right == 1));
        REQUIRE(cells.contains(w.task.target_pos));
        CHECK(cells[w.task.target_pos].kind == object_kind::door);
        CHECK(cells[w.task.target_pos].color == w.task.target.color);
        CHECK(env.mission() ==
              "go to the " + std::string(mg::k_color_names[static_cast<std::size_t>(w.task.target.color)]) + " door");
        break;
    }
    case mg::task_family::put_near: {
        CHECK(border_is_walls(cells, task.size, task.size, false));
        std::vector<mg::position> where;
        std::set<std::pair<int, int>> kinds;
        for (int x = 1; x < task.size - 1; ++x)
            for (int y = 1; y < task.size - 1; ++y) {
                const auto& cell = cells[{x, y}];
                if (cell.is_empty()) continue;
                CHECK(mg::can_pickup(cell));
                CHECK(cell.contents().is_empty());
                where.push_back({x, y});
                kinds.insert({static_cast<int>(cell.kind), static_cast<int>(cell.color)});
            }
        CHECK(where.size() == static_cast<std::size_t>(task.objects));
        CHECK(kinds.size() == where.size());
        for (std::size_t a = 0; a < where.size(); ++a)
            for (std::size_t b = a + 1; b < where.size(); ++b)
                CHECK((std::abs(where[a].x - where[b].x) > 1 || std::abs(where[a].y - where[b].y) > 1));
        REQUIRE(cells.contains(w.task.move_pos));
        REQUIRE(cells.contains(w.task.target_pos));
        CHECK(w.task.move_pos != w.task.target_pos);
        CHECK(cells[w.task.move_pos] == w.task.move);
        CHECK(cells[w.task.target_pos] == w.task.target);
        CHECK(env.mission() == "put the " + name(w.task.move) + " near the " + name(w.task.target));
        break;
    }
    }
    std::string text = env.mission() + "|" + std::to_string(w.agent_pos.x) + "," + std::to_string(w.agent_pos.y) + "," +
                       std::to_string(w.agent_dir) + "|";
    for (int x = 0; x < cells.width(); ++x)
        for (int y = 0; y < cells.height(); ++y) text += std::to_string(mg::cell_code(cells[{x, y}])) + ".";
    return text;
}

} // namespace

TEST_CASE("minigrid layouts are valid, varied and determined by the seed", "[rl][envs][minigrid]") {
    constexpr int k_seeds = 200;
    for (const auto id : minigrid_env::ids()) {
        INFO(id);
        std::set<std::string> layouts;
        minigrid_env env(id);
        for (int seed = 0; seed < k_seeds; ++seed) {
            env.reset(static_cast<std::uint64_t>(seed));
            layouts.insert(check_layout(env));
        }
        const auto& task = env.task();
        if (task.family == mg::task_family::empty && !task.random_start) {
            CHECK(layouts.size() == 1); // nothing is random in Empty-NxN
        } else {
            // DoorKey-5x5 has the fewest layouts (48: two door rows, three agent cells and four
            // directions, two key cells); Empty-Random-5x5 has 32.
            CHECK(layouts.size() >= 20);
        }

        // The same seed gives the same layout, in another environment too; reset() goes on from the stream.
        minigrid_env a(id);
        minigrid_env b(id, 99);
        CHECK(a.reset(7) == b.reset(7));
        CHECK(a.state() == b.state());
        CHECK(a.reset() == b.reset());
        CHECK(a.state() == b.state());
        minigrid_env seeded(id, 7);
        minigrid_env reseeded(id);
        CHECK(seeded.reset() == reseeded.reset(7));
    }
}

TEST_CASE("minigrid layouts follow Minigrid's laws", "[rl][envs][minigrid]") {
    // Every value a layout draws can occur: DoorKey-8x8's wall column is any of 2..5 and its door row
    // any of 1..5; Fetch's five phrasings all appear; GoToDoor-8x8's room takes every size 5..8.
    minigrid_env door_key("MiniGrid-DoorKey-8x8-v0", 1);
    std::set<int> columns, rows;
    for (int n = 0; n < 500; ++n) {
        door_key.reset();
        const auto doors = find_all(door_key.world().cells, object_kind::door);
        REQUIRE(doors.size() == 1);
        columns.insert(doors[0].x);
        rows.insert(doors[0].y);
    }
    CHECK(columns == std::set<int>{2, 3, 4, 5});
    CHECK(rows == std::set<int>{1, 2, 3, 4, 5});

    minigrid_env fetch("MiniGrid-Fetch-8x8-N3-v0", 2);
    std::set<std::string> phrasings;
    for (int n = 0; n < 500; ++n) {
        fetch.reset();
        const auto& mission = fetch.mission();
        phrasings.insert(mission.substr(0, mission.find(" a ")));
    }
    CHECK(phrasings == std::set<std::string>{"get", "go get", "fetch", "go fetch", "you must fetch"});

    minigrid_env go_to_door("MiniGrid-GoToDoor-8x8-v0", 3);
    std::set<std::pair<int, int>> sizes;
    for (int n = 0; n < 500; ++n) {
        go_to_door.reset();
        const auto doors = find_all(go_to_door.world().cells, object_kind::door);
        int width = 0, height = 0;
        for (const auto& d : doors) {
            width = std::max(width, d.x + 1);
            height = std::max(height, d.y + 1);
        }
        sizes.insert({width, height});
    }
    CHECK(sizes.size() == 16);

    // Every mission code a reset gives is in the vocabulary and decodes to the mission.
    for (const auto id : minigrid_env::ids()) {
        minigrid_env env(id, 4);
        for (int n = 0; n < 50; ++n) {
            const auto observation = env.reset();
            CHECK(env.decode(observation)[50] == env.mission());
        }
    }
}
