// The rules of gbrl::minigrid_env on hand-made states: what each action does, what the agent sees, how
// each task ends an episode, the errors, and the JSON state.

#include <catch2/catch.hpp>
#include <gbrl/rl/envs/minigrid.hpp>
#include <nlohmann/json.hpp>

#include <set>
#include <string>

namespace {

namespace mg = gbrl::minigrid;
using gbrl::minigrid_env;
using gbrl::minigrid_state;
using mg::color_id;
using mg::door_state;
using mg::object_kind;

enum act : int { left = 0, right = 1, forward = 2, pickup = 3, drop = 4, toggle = 5, done = 6 };

/// A size x size walled room with the agent at `agent` facing `dir`, and the task's first mission.
minigrid_state room(const minigrid_env& env, mg::position agent, int dir) {
    minigrid_state state;
    const int size = env.task().size;
    state.cells = mg::grid(size, size);
    state.cells.wall_rectangle(0, 0, size, size);
    state.agent_pos = agent;
    state.agent_dir = dir;
    state.mission = env.categorical_space().columns[50].vocabulary.front();
    state.max_steps = env.task().max_steps;
    return state;
}

mg::encoded_cell seen(object_kind kind, color_id color = color_id::red, door_state state = door_state::open) {
    return mg::decode_cell(mg::cell_code(kind, color, state));
}
const mg::encoded_cell k_unseen{0, 0, 0};

} // namespace

TEST_CASE("minigrid_env knows the 19 registered ids and rejects others, listing them", "[rl][envs][minigrid]") {
    REQUIRE(minigrid_env::ids().size() == 19);
    std::set<std::string_view> distinct(minigrid_env::ids().begin(), minigrid_env::ids().end());
    CHECK(distinct.size() == 19);
    CHECK(distinct.count("MiniGrid-FourRooms-v0") == 1);
    CHECK(distinct.count("MiniGrid-PutNear-8x8-N3-v0") == 1);
    try {
        minigrid_env env("MiniGrid-DoorKey-7x7-v0");
        FAIL("an unknown id was accepted");
    } catch (const gbrl::value_error& error) {
        const std::string message = error.what();
        CHECK(message.find("MiniGrid-DoorKey-7x7-v0") != std::string::npos);
        CHECK(message.find("MiniGrid-Empty-Random-6x6-v0") != std::string::npos);
    }
}

TEST_CASE("minigrid tasks have Minigrid's sizes, step limits and mission vocabularies", "[rl][envs][minigrid]") {
    const auto limit = [](std::string_view id) { return minigrid_env(id).task().max_steps; };
    CHECK(limit("MiniGrid-DoorKey-5x5-v0") == 250);
    CHECK(limit("MiniGrid-DoorKey-16x16-v0") == 2560);
    CHECK(limit("MiniGrid-Empty-Random-5x5-v0") == 100);
    CHECK(limit("MiniGrid-Empty-8x8-v0") == 256);
    CHECK(limit("MiniGrid-Fetch-5x5-N2-v0") == 125);
    CHECK(limit("MiniGrid-Fetch-8x8-N3-v0") == 320);
    CHECK(limit("MiniGrid-FourRooms-v0") == 100);
    CHECK(limit("MiniGrid-GoToDoor-5x5-v0") == 100);
    CHECK(limit("MiniGrid-PutNear-6x6-N2-v0") == 30);
    CHECK(limit("MiniGrid-PutNear-8x8-N3-v0") == 40);
    CHECK(minigrid_env("MiniGrid-FourRooms-v0").task().size == 19);
    CHECK(minigrid_env("MiniGrid-Fetch-8x8-N3-v0").task().objects == 3);

    const auto missions = [](std::string_view id) {
        return minigrid_env(id).categorical_space().columns[50].vocabulary.size();
    };
    CHECK(missions("MiniGrid-DoorKey-8x8-v0") == 1);
    CHECK(missions("MiniGrid-Fetch-6x6-N2-v0") == 5 * 6 * 2);
    CHECK(missions("MiniGrid-GoToDoor-8x8-v0") == 6);
    CHECK(missions("MiniGrid-PutNear-6x6-N2-v0") == 18 * 17);

    for (const auto id : minigrid_env::ids()) {
        const minigrid_env env(id);
        CHECK(env.id() == id);
        CHECK(minigrid_env::k_id == "MiniGrid");
        CHECK(env.action_space().n == 7);
        CHECK(env.observation_space().size() == 0);
        const auto& space = env.categorical_space();
        REQUIRE(space.size() == 51);
        CHECK(space.n_open() == 0);
        CHECK_NOTHROW(space.validate(id));
        CHECK(space.columns[0].name == "view 0,0");
        CHECK(space.columns[48].name == "view 6,6");
        CHECK(space.columns[49].vocabulary == std::vector<std::string>{"0", "1", "2", "3"});
        CHECK(space.columns[12].vocabulary.size() == 198);
        // One shared object per family: asking again builds nothing.
        CHECK(&minigrid_env(id).categorical_space() == &space);
    }
    const auto& cells = minigrid_env("MiniGrid-DoorKey-5x5-v0").categorical_space().columns[0].vocabulary;
    CHECK(cells[static_cast<std::size_t>(mg::k_unseen_code)] == "unseen,red,open");
    CHECK(cells[static_cast<std::size_t>(mg::cell_code(mg::world_object{}))] == "empty,red,open");
    CHECK(cells[static_cast<std::size_t>(mg::cell_code(object_kind::door, color_id::yellow, door_state::locked))] ==
          "door,yellow,locked");
}

TEST_CASE("minigrid_env refuses steps before reset, after the end, and outside the actions", "[rl][envs][minigrid]") {
    minigrid_env env("MiniGrid-Empty-5x5-v0");
    CHECK_THROWS_AS(env.step(0), gbrl::value_error);
    env.reset(3);
    for (const int bad : {-1, 7, 100}) {
        try {
            env.step(bad);
            FAIL("action " << bad << " was accepted");
        } catch (const gbrl::value_error& error) {
            CHECK(std::string(error.what()).find("MiniGrid-Empty-5x5-v0") != std::string::npos);
        }
    }
    // Empty-5x5 starts at (1, 1) facing right; the goal is at (3, 3).
    for (const int a : {forward, forward, right, forward}) CHECK_FALSE(env.step(a).terminated);
    const auto last = env.step(forward);
    CHECK(last.terminated);
    CHECK_FALSE(last.truncated);
    CHECK(last.reward == Approx(1 - 0.9 * 5 / 100.0));
    CHECK_THROWS_AS(env.step(left), gbrl::value_error);
    CHECK_NOTHROW(env.reset());
}

TEST_CASE("minigrid views: walls and closed doors hide what is behind them, open doors do not",
          "[rl][envs][minigrid]") {
    minigrid_env env("MiniGrid-DoorKey-5x5-v0"); // see_through_walls is False
    auto state = room(env, {1, 3}, 3);           // facing up, in the left column
    state.cells.vertical_wall(2, 0);
    state.cells.set(3, 3, mg::make_goal());
    state.cells.set(2, 3, mg::make_door(color_id::yellow, door_state::locked));
    env.set_state(state);
    // The agent is at view (3, 6) looking up; view (i, 6) is the agent's row, i = 4 the cell on its right.
    auto image = env.image();
    CHECK(image[3][6] == seen(object_kind::empty));
    CHECK(image[4][6] == seen(object_kind::door, color_id::yellow, door_state::locked));
    CHECK(image[5][6] == k_unseen); // the goal, behind the door
    CHECK(image[2][6] == seen(object_kind::wall, color_id::grey));
    CHECK(image[1][6] == k_unseen);                                // outside the grid, behind the border wall
    CHECK(image[3][3] == seen(object_kind::wall, color_id::grey)); // (1, 0): the top wall, three cells ahead
    CHECK(image[3][2] == k_unseen);

    state.cells.set(2, 3, mg::make_door(color_id::yellow, door_state::open));
    env.set_state(state);
    image = env.image();
    CHECK(image[4][6] == seen(object_kind::door, color_id::yellow, door_state::open));
    CHECK(image[5][6] == seen(object_kind::goal, color_id::green));

    // Empty sees through walls: cells outside the grid show as walls.
    minigrid_env open_view("MiniGrid-Empty-5x5-v0");
    open_view.reset(0); // (1, 1) facing right
    const auto all = open_view.image();
    for (const auto& column : all)
        for (const auto& cell : column) CHECK(cell != k_unseen);
    CHECK(all[3][6] == seen(object_kind::empty));
    // Facing right from (1, 1): view (i, j) is world (1 + 6 - j, 1 + i - 3); the goal (3, 3) is view (5, 4).
    CHECK(all[5][4] == seen(object_kind::goal, color_id::green));
}

TEST_CASE("minigrid toggles: a locked door opens only for its key, doors swap, boxes give their contents",
          "[rl][envs][minigrid]") {
    minigrid_env env("MiniGrid-DoorKey-5x5-v0");
    auto state = room(env, {1, 2}, 0); // facing right, door at (2, 2)
    state.cells.vertical_wall(2, 0);
    state.cells.set(2, 2, mg::make_door(color_id::yellow, door_state::locked));
    env.set_state(state);
    const auto door = [&] { return env.world().cells[{2, 2}].state; };
    env.step(toggle);
    CHECK(door() == door_state::locked);
    env.step(forward);
    CHECK(env.world().agent_pos == mg::position{1, 2});

    state.carrying = mg::make_object(object_kind::key, color_id::blue);
    env.set_state(state);
    env.step(toggle);
    CHECK(door() == door_state::locked);

    state.carrying = mg::make_object(object_kind::key, color_id::yellow);
    env.set_state(state);
    env.step(toggle);
    CHECK(door() == door_state::open);
    CHECK(env.image()[3][5] == seen(object_kind::door, color_id::yellow, door_state::open));
    CHECK(env.image()[3][6] == seen(object_kind::key, color_id::yellow)); // what the agent carries
    env.step(toggle);
    CHECK(door() == door_state::closed); // closed, not locked again
    env.step(forward);
    CHECK(env.world().agent_pos == mg::position{1, 2});
    env.step(toggle);
    env.step(forward);
    CHECK(env.world().agent_pos == mg::position{2, 2}); // standing in the open doorway

    auto boxes = room(env, {1, 1}, 0);
    boxes.cells.set(2, 1, mg::make_box(color_id::red, mg::make_object(object_kind::ball, color_id::green)));
    env.set_state(boxes);
    env.step(toggle);
    CHECK(env.world().cells[{2, 1}] == mg::make_object(object_kind::ball, color_id::green));
    boxes.cells.set(2, 1, mg::make_box(color_id::red));
    env.set_state(boxes);
    env.step(toggle);
    CHECK(env.world().cells[{2, 1}].is_empty()); // an empty box vanishes
}

TEST_CASE("minigrid pickup and drop: one object in hand, dropped only on an empty cell", "[rl][envs][minigrid]") {
    minigrid_env env("MiniGrid-DoorKey-6x6-v0");
    auto state = room(env, {1, 1}, 0);
    state.cells.set(2, 1, mg::make_object(object_kind::key, color_id::yellow));
    state.cells.set(1, 2, mg::make_object(object_kind::ball, color_id::blue));
    env.set_state(state);
    env.step(pickup);
    CHECK(env.carrying() == mg::make_object(object_kind::key, color_id::yellow));
    CHECK(env.world().cells[{2, 1}].is_empty());
    env.step(right); // facing the ball
    env.step(pickup);
    CHECK(env.carrying().kind == object_kind::key); // hands full: the ball stays
    CHECK(env.world().cells[{1, 2}].kind == object_kind::ball);
    env.step(drop); // onto the ball: nothing happens
    CHECK(env.carrying().kind == object_kind::key);
    env.step(left);
    env.step(left); // facing up, the wall (1, 0)
    env.step(drop);
    CHECK(env.carrying().kind == object_kind::key);
    env.step(right); // facing right: the empty (2, 1)
    env.step(drop);
    CHECK(env.carrying().is_empty());
    CHECK(env.world().cells[{2, 1}] == mg::make_object(object_kind::key, color_id::yellow));
    env.step(pickup);
    env.step(pickup); // nothing in front now
    CHECK(env.carrying().kind == object_kind::key);
}

TEST_CASE("minigrid truncates at max_steps inside step, and lava ends an episode unrewarded", "[rl][envs][minigrid]") {
    minigrid_env env("MiniGrid-Empty-6x6-v0");
    auto state = room(env, {1, 1}, 0);
    state.max_steps = 3;
    env.set_state(state);
    CHECK_FALSE(env.step(left).truncated);
    CHECK_FALSE(env.step(done).truncated);
    const auto third = env.step(right);
    CHECK(third.truncated);
    CHECK_FALSE(third.terminated);
    CHECK(third.reward == 0);
    CHECK_THROWS_AS(env.step(left), gbrl::value_error);

    // Reaching the goal on the last step is both terminated and truncated, and rewarded.
    state.max_steps = 2;
    state.cells.set(3, 1, mg::make_goal());
    env.set_state(state);
    env.step(forward);
    const auto goal = env.step(forward);
    CHECK(goal.terminated);
    CHECK(goal.truncated);
    CHECK(goal.reward == Approx(0.1));

    state = room(env, {1, 1}, 0);
    state.cells.set(2, 1, mg::make_lava());
    env.set_state(state);
    const auto burnt = env.step(forward);
    CHECK(burnt.terminated);
    CHECK(burnt.reward == 0);
    CHECK(env.world().agent_pos == mg::position{2, 1});
}

TEST_CASE("minigrid task rules: Fetch, GoToDoor and PutNear end episodes as Minigrid does", "[rl][envs][minigrid]") {
    SECTION("Fetch: any pickup ends the episode, rewarded for the wanted object") {
        minigrid_env env("MiniGrid-Fetch-5x5-N2-v0");
        auto state = room(env, {1, 1}, 0);
        state.cells.set(2, 1, mg::make_object(object_kind::ball, color_id::green));
        state.cells.set(1, 2, mg::make_object(object_kind::key, color_id::green));
        state.task.target = mg::make_object(object_kind::ball, color_id::green);
        state.mission = "go fetch a green ball";
        env.set_state(state);
        CHECK(env.mission() == "go fetch a green ball");
        auto r = env.step(pickup);
        CHECK(r.terminated);
        CHECK(r.reward == Approx(1 - 0.9 / 125));
        env.set_state(state);
        env.step(right);
        r = env.step(pickup);
        CHECK(r.terminated);
        CHECK(r.reward == 0);
    }
    SECTION("GoToDoor: done ends the episode, rewarded next to the target door; toggle ends it too") {
        minigrid_env env("MiniGrid-GoToDoor-5x5-v0");
        auto state = room(env, {2, 1}, 3);
        state.cells.set(2, 0, mg::make_door(color_id::red, door_state::closed));
        state.cells.set(0, 2, mg::make_door(color_id::blue, door_state::closed));
        state.task.target = mg::make_door(color_id::red, door_state::closed);
        state.task.target_pos = {2, 0};
        state.mission = "go to the red door";
        env.set_state(state);
        auto r = env.step(done);
        CHECK(r.terminated);
        CHECK(r.reward == Approx(1 - 0.9 / 100));
        state.agent_pos = {1, 1}; // diagonal to the door: not next to it
        env.set_state(state);
        r = env.step(done);
        CHECK(r.terminated);
        CHECK(r.reward == 0);
        state.agent_pos = {2, 1};
        env.set_state(state);
        r = env.step(toggle);
        CHECK(r.terminated);
        CHECK(r.reward == 0);
        CHECK(env.world().cells[{2, 0}].state == door_state::open); // the base step opened it first
    }
    SECTION("PutNear: a wrong pickup or any drop while carrying ends it; a drop near the target pays") {
        minigrid_env env("MiniGrid-PutNear-6x6-N2-v0");
        auto state = room(env, {1, 1}, 0);
        state.cells.set(2, 1, mg::make_object(object_kind::ball, color_id::blue));
        state.cells.set(4, 4, mg::make_box(color_id::green));
        state.task.move = mg::make_object(object_kind::ball, color_id::blue);
        state.task.move_pos = {2, 1};
        state.task.target = mg::make_object(object_kind::box, color_id::green);
        state.task.target_pos = {4, 4};
        state.mission = "put the blue ball near the green box";
        env.set_state(state);
        auto r = env.step(pickup);
        CHECK_FALSE(r.terminated);
        // Carry the ball to (3, 3) and drop it there, diagonal to the box.
        for (const int a : {forward, right, forward}) CHECK_FALSE(env.step(a).terminated); // at (2, 2) facing down
        for (const int a : {left, forward}) CHECK_FALSE(env.step(a).terminated);           // at (3, 2) facing right
        CHECK_FALSE(env.step(right).terminated);                                           // facing (3, 3)
        r = env.step(drop);
        CHECK(r.terminated);
        CHECK(r.reward == Approx(1 - 0.9 * 8 / 30));

        // A drop far from the target ends the episode unrewarded.
        env.set_state(state);
        env.step(pickup);
        r = env.step(drop);
        CHECK(r.terminated);
        CHECK(r.reward == 0);

        // So does a drop that fails (a wall in front): the ball stays in hand.
        env.set_state(state);
        env.step(pickup);
        env.step(left);
        r = env.step(drop);
        CHECK(r.terminated);
        CHECK(r.reward == 0);
        CHECK(env.carrying().kind == object_kind::ball);

        // Picking up the target instead of the object to move ends it.
        state.agent_pos = {4, 3};
        state.agent_dir = 1;
        env.set_state(state);
        r = env.step(pickup);
        CHECK(r.terminated);
        CHECK(r.reward == 0);
    }
}

TEST_CASE("minigrid observations decode to GBRL's 51 strings", "[rl][envs][minigrid]") {
    minigrid_env env("MiniGrid-GoToDoor-6x6-v0", 11);
    const auto observation = env.reset();
    const auto strings = env.decode(observation);
    CHECK(strings[49] == std::to_string(env.world().agent_dir));
    CHECK(strings[50] == env.mission());
    CHECK(strings[50].rfind("go to the ", 0) == 0);
    const auto image = env.image();
    for (int i = 0; i < 7; ++i)
        for (int j = 0; j < 7; ++j) {
            const auto& cell = image[i][j];
            CHECK(strings[static_cast<std::size_t>(i * 7 + j)] == std::string(mg::k_object_names[cell.object]) + "," +
                                                                      std::string(mg::k_color_names[cell.color]) + "," +
                                                                      std::string(mg::k_state_names[cell.state]));
        }
    auto bad = observation;
    bad.codes[50] = 6;
    CHECK_THROWS_AS(env.decode(bad), gbrl::value_error);
    bad = observation;
    bad.codes[3] = -1;
    CHECK_THROWS_AS(env.decode(bad), gbrl::value_error);
}

TEST_CASE("minigrid set_state rejects states that do not fit the task", "[rl][envs][minigrid]") {
    minigrid_env env("MiniGrid-DoorKey-5x5-v0");
    const auto good = room(env, {1, 1}, 0);
    CHECK_NOTHROW(env.set_state(good));
    auto bad = good;
    bad.cells = mg::grid(6, 6);
    CHECK_THROWS_AS(env.set_state(bad), gbrl::value_error);
    bad = good;
    bad.agent_pos = {0, 0}; // in the wall
    CHECK_THROWS_AS(env.set_state(bad), gbrl::value_error);
    bad = good;
    bad.agent_pos = {7, 1};
    CHECK_THROWS_AS(env.set_state(bad), gbrl::value_error);
    bad = good;
    bad.agent_dir = 4;
    CHECK_THROWS_AS(env.set_state(bad), gbrl::value_error);
    bad = good;
    bad.mission = "get to the green goal square"; // Empty's, not DoorKey's
    CHECK_THROWS_AS(env.set_state(bad), gbrl::value_error);
    bad = good;
    bad.carrying = mg::make_wall();
    CHECK_THROWS_AS(env.set_state(bad), gbrl::value_error);
    bad = good;
    bad.cells.set(2, 2, mg::world_object{object_kind::agent});
    CHECK_THROWS_AS(env.set_state(bad), gbrl::value_error);
    bad = good;
    bad.max_steps = 0;
    CHECK_THROWS_AS(env.set_state(bad), gbrl::value_error);
}

TEST_CASE("minigrid JSON states load back and continue identically, and damaged ones are refused",
          "[rl][envs][minigrid]") {
    for (const auto id : {"MiniGrid-DoorKey-6x6-v0", "MiniGrid-Fetch-6x6-N2-v0", "MiniGrid-GoToDoor-8x8-v0",
                          "MiniGrid-PutNear-8x8-N3-v0", "MiniGrid-FourRooms-v0"}) {
        INFO(id);
        minigrid_env a(id, 5);
        gbrl::rng actions(9);
        a.reset();
        for (int t = 0; t < 40; ++t) {
            const auto r = a.step(static_cast<int>(actions.below(7)));
            if (r.terminated || r.truncated) a.reset();
        }
        const nlohmann::json saved = a.save_state();
        minigrid_env b(id, 123);
        b.load_state(nlohmann::json::parse(saved.dump())); // through text, as a checkpoint file
        CHECK(b.save_state() == saved);
        CHECK(b.state() == a.state());
        for (int t = 0; t < 300; ++t) {
            const int action = static_cast<int>(actions.below(7));
            const auto ra = a.step(action);
            const auto rb = b.step(action);
            REQUIRE(ra.observation == rb.observation);
            REQUIRE(ra.reward == rb.reward);
            REQUIRE(ra.terminated == rb.terminated);
            REQUIRE(ra.truncated == rb.truncated);
            if (ra.terminated || ra.truncated) REQUIRE(a.reset() == b.reset()); // the generators agree too
        }
    }

    minigrid_env env("MiniGrid-DoorKey-5x5-v0", 1);
    const auto fresh = env.save_state(); // not started
    CHECK(fresh.at("phase") == "not_started");
    minigrid_env other("MiniGrid-DoorKey-5x5-v0", 2);
    other.load_state(fresh);
    CHECK_THROWS_AS(other.step(0), gbrl::value_error);
    CHECK(other.reset() == minigrid_env("MiniGrid-DoorKey-5x5-v0", 1).reset());

    env.reset();
    const auto saved = env.save_state();
    const auto refused = [&](nlohmann::json damaged) {
        minigrid_env target("MiniGrid-DoorKey-5x5-v0", 3);
        target.reset();
        const auto before = target.save_state();
        CHECK_THROWS_AS(target.load_state(damaged), gbrl::value_error);
        CHECK(target.save_state() == before); // nothing changed
    };
    auto damaged = saved;
    damaged["id"] = "MiniGrid-DoorKey-6x6-v0";
    refused(damaged);
    damaged = saved;
    damaged["format"] = "something else";
    refused(damaged);
    damaged = saved;
    damaged["rng"] = {0, 0, 0, 0};
    refused(damaged);
    damaged = saved;
    damaged["rng"] = {1, 2, 3};
    refused(damaged);
    damaged = saved;
    damaged["phase"] = "halfway";
    refused(damaged);
    damaged = saved;
    damaged["state"]["grid"][1][1] = {12, 0, 0};
    refused(damaged);
    damaged = saved;
    damaged["state"]["grid"][1][1] = "wall";
    refused(damaged);
    damaged = saved;
    damaged["state"]["agent_pos"] = {0, 0};
    refused(damaged);
    damaged = saved;
    damaged["state"]["mission"] = "reach the goal";
    refused(damaged);
    damaged = saved;
    damaged["state"]["step_count"] = 250;
    refused(damaged);
    damaged = saved;
    damaged["state"].erase("grid");
    refused(damaged);
    refused(nlohmann::json::array());
}
