// Portable environment state: every environment's save_state() loads into a fresh environment that
// then steps exactly as the original (bit for bit, generator included), damaged states are refused with
// a value_error naming the environment and the field, and the vector environment's snapshot is built
// from them (an old snapshot with raw bytes is refused, saying why).

#include "../../../examples/inventory/inventory.hpp"

#include <catch2/catch.hpp>
#include <gbrl/rl/envs/envs.hpp>
#include <gbrl/rl/envs/minigrid.hpp>

#include <array>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "support/nan_env.hpp"

namespace {

using Catch::Contains;
using inventory_example::inventory;
using nlohmann::json;

// Every built-in environment, its time-limit wrapper and the inventory example have a JSON state; an
// environment without one (nan_env) is no json_state_environment, and vector_env::snapshot() refuses
// it at compile time.
static_assert(gbrl::json_state_environment<gbrl::cartpole> && gbrl::json_state_environment<gbrl::acrobot> &&
              gbrl::json_state_environment<gbrl::mountain_car> &&
              gbrl::json_state_environment<gbrl::mountain_car_continuous> &&
              gbrl::json_state_environment<gbrl::pendulum> && gbrl::json_state_environment<gbrl::minigrid_env> &&
              gbrl::json_state_environment<inventory>);
static_assert(gbrl::json_state_environment<gbrl::time_limit<gbrl::cartpole>> &&
              gbrl::json_state_environment<gbrl::time_limit<gbrl::pendulum>> &&
              gbrl::json_state_environment<gbrl::time_limit<inventory>>);
static_assert(!gbrl::json_state_environment<gbrl_test::nan_env> &&
              !gbrl::json_state_environment<gbrl::time_limit<gbrl_test::nan_env>>);

template <class T> bool same_bits(const T& a, const T& b) {
    static_assert(std::is_trivially_copyable_v<T>);
    return std::memcmp(&a, &b, sizeof(T)) == 0;
}

template <class Observation> bool same_observation(const Observation& a, const Observation& b) {
    if constexpr (std::is_trivially_copyable_v<Observation>)
        return same_bits(a, b);
    else
        return same_bits(a.numeric, b.numeric) && a.codes == b.codes && a.open_values == b.open_values;
}

/// A random action, box actions partly outside their bounds (the environments clip them).
template <class Env> typename Env::action_type draw_action(const Env& env, gbrl::rng& random) {
    if constexpr (gbrl::has_discrete_actions<Env>) {
        return static_cast<int>(random.below(static_cast<std::uint64_t>(env.action_space().n)));
    } else {
        typename Env::action_type action{};
        for (auto& component : action) component = static_cast<float>(gbrl::detail::uniform(random, -2.5, 2.5));
        return action;
    }
}

/// Steps a and b with the same actions for `steps` steps, resetting both (without a seed, so from
/// their generators) whenever an episode ends; every observation, reward and flag must agree bit for
/// bit. Returns the number of episodes that ended.
template <class Env> int step_alike(Env& a, Env& b, gbrl::rng& actions, int steps) {
    int episodes = 0;
    for (int t = 0; t < steps; ++t) {
        const auto action = draw_action(a, actions);
        const auto ra = a.step(action);
        const auto rb = b.step(action);
        INFO("step " << t);
        REQUIRE(same_observation(ra.observation, rb.observation));
        REQUIRE(same_bits(ra.reward, rb.reward));
        REQUIRE(ra.terminated == rb.terminated);
        REQUIRE(ra.truncated == rb.truncated);
        if (ra.terminated || ra.truncated) {
            ++episodes;
            REQUIRE(same_observation(a.reset(), b.reset()));
        }
    }
    return episodes;
}

/// The state through text (as a JSON checkpoint holds it) and through CBOR (as trainer.cbor does).
std::vector<json> transported(const json& saved) {
    return {saved, json::parse(saved.dump()), json::from_cbor(json::to_cbor(saved))};
}

/// a's state loaded into an environment made with another seed: the same state again, and the same
/// steps from there.
template <class Env, class Make> void check_loads_and_continues(Env& a, const Make& make, gbrl::rng& actions) {
    const json saved = a.save_state();
    for (const json& carried : transported(saved)) {
        Env b = make(987654321);
        b.load_state(carried);
        CHECK(b.save_state() == saved);
    }
    Env b = make(987654321);
    b.load_state(json::from_cbor(json::to_cbor(saved)));
    Env a_copy = a;
    gbrl::rng actions_copy = actions;
    step_alike(a_copy, b, actions_copy, 50);
}

/// Round trips of Env's state before the first episode, in a running episode (many steps and episodes
/// afterwards) and in a finished one (where the environment finishes episodes: `finishes`).
template <class Env, class Make> void check_round_trips(const Make& make, int steps, bool finishes = true) {
    gbrl::rng actions(17);

    // Not started: loading gives an environment that refuses to step and resets as the original would.
    Env fresh = make(5);
    const json unstarted = fresh.save_state();
    CHECK(unstarted.at("phase") == "not_started");
    Env other = make(6);
    other.load_state(unstarted);
    CHECK(other.save_state() == unstarted);
    CHECK_THROWS_AS(other.step(draw_action(other, actions)), gbrl::value_error);
    CHECK(same_observation(other.reset(), make(5).reset()));

    // Running, after some steps: identical for `steps` steps, resets from the generator included.
    Env a = make(5);
    a.reset(11);
    for (int t = 0; t < 37; ++t) {
        const auto r = a.step(draw_action(a, actions));
        if (r.terminated || r.truncated) a.reset();
    }
    CHECK(a.save_state().at("phase") == "running");
    const json saved = a.save_state();
    for (const json& carried : transported(saved)) {
        Env b = make(123);
        b.load_state(carried);
        CHECK(b.save_state() == saved);
    }
    Env b = make(123);
    b.load_state(json::from_cbor(json::to_cbor(saved)));
    const int episodes = step_alike(a, b, actions, steps);
    CHECK((episodes >= 2 || !finishes)); // resets from the generators were compared too
    CHECK(a.save_state() == b.save_state());

    // Finished (terminated or truncated), saved before the reset: both refuse to step, then reset alike.
    bool finished = false;
    for (int t = 0; t < 100000 && !finished; ++t) {
        const auto r = a.step(draw_action(a, actions));
        finished = r.terminated || r.truncated;
    }
    CHECK(finished == finishes);
    if (finished) {
        CHECK(a.save_state().at("phase") == "finished");
        Env c = make(321);
        c.load_state(json::parse(a.save_state().dump()));
        CHECK(c.save_state() == a.save_state());
        CHECK_THROWS_AS(c.step(draw_action(c, actions)), gbrl::value_error);
        CHECK(same_observation(c.reset(), a.reset()));
        check_loads_and_continues(a, make, actions);
    }
}

template <class Env> auto limited(gbrl::index_t limit) {
    return [limit](std::uint64_t seed) { return gbrl::time_limit<Env>(Env(seed), limit); };
}
template <class Env> auto unwrapped() {
    return [](std::uint64_t seed) { return Env(seed); };
}

} // namespace

TEST_CASE("every environment's JSON state loads into a fresh one that steps identically, bit for bit",
          "[rl][envs][env_state]") {
    SECTION("CartPole-v1") {
        check_round_trips<gbrl::time_limit<gbrl::cartpole>>(limited<gbrl::cartpole>(500), 3000);
        check_round_trips<gbrl::cartpole>(unwrapped<gbrl::cartpole>(), 3000);
    }
    SECTION("Acrobot-v1") {
        check_round_trips<gbrl::time_limit<gbrl::acrobot>>(limited<gbrl::acrobot>(100), 1500);
        check_round_trips<gbrl::acrobot>(unwrapped<gbrl::acrobot>(), 6000);
    }
    SECTION("MountainCar-v0") {
        check_round_trips<gbrl::time_limit<gbrl::mountain_car>>(limited<gbrl::mountain_car>(200), 3000);
    }
    SECTION("MountainCarContinuous-v0") {
        check_round_trips<gbrl::time_limit<gbrl::mountain_car_continuous>>(limited<gbrl::mountain_car_continuous>(150),
                                                                           3000);
    }
    SECTION("Pendulum-v1") {
        check_round_trips<gbrl::time_limit<gbrl::pendulum>>(limited<gbrl::pendulum>(200), 3000);
        // Unwrapped, a pendulum never finishes: only the first two cases apply.
        check_round_trips<gbrl::pendulum>(unwrapped<gbrl::pendulum>(), 500, false);
    }
    SECTION("MiniGrid") {
        check_round_trips<gbrl::minigrid_env>(
            [](std::uint64_t seed) { return gbrl::minigrid_env("MiniGrid-DoorKey-5x5-v0", seed); }, 3000);
    }
    SECTION("the inventory example") {
        check_round_trips<gbrl::time_limit<inventory>>(limited<inventory>(inventory::k_max_episode_steps), 3000);
    }
}

TEST_CASE("the saved states' layouts", "[rl][envs][env_state]") {
    gbrl::time_limit<gbrl::cartpole> env;
    env.reset(3);
    (void)env.step(1);
    const json saved = env.save_state();
    CHECK(saved.at("format") == "gbrl.time_limit");
    CHECK(saved.at("version") == 1);
    CHECK(saved.at("id") == "CartPole-v1");
    CHECK(saved.at("max_episode_steps") == 500);
    CHECK(saved.at("elapsed_steps") == 1);
    CHECK(saved.at("phase") == "running");
    const json& inner = saved.at("env");
    CHECK(inner.size() == 6);
    CHECK(inner.at("format") == "gbrl.classic_control");
    CHECK(inner.at("version") == 1);
    CHECK(inner.at("id") == "CartPole-v1");
    CHECK(inner.at("phase") == "running");
    const auto state = env.state();
    CHECK(inner.at("state") == json(std::vector<double>(state.begin(), state.end())));
    const json words = env.unwrapped().save_state().at("rng");
    REQUIRE(words.size() == 4);
    for (const auto& word : words) CHECK(word.is_number_unsigned());
    CHECK(gbrl::pendulum().save_state().at("state").is_null()); // before the first episode
}

namespace {

/// Loads a damaged copy of saved into a started environment made by make: a value_error whose message
/// holds every expected part, and the environment unchanged.
template <class Make>
void check_refused(const Make& make, const json& saved, const std::function<void(json&)>& damage,
                   const std::vector<std::string>& expected) {
    json damaged = saved;
    damage(damaged);
    auto target = make();
    const json before = target.save_state();
    std::string message;
    try {
        target.load_state(damaged);
    } catch (const gbrl::value_error& failure) {
        message = failure.what();
    }
    INFO("message: " << message);
    REQUIRE_FALSE(message.empty());
    for (const auto& part : expected) CHECK_THAT(message, Contains(part));
    CHECK(target.save_state() == before); // nothing changed
}

} // namespace

TEST_CASE("damaged environment states are refused with a value_error naming the environment and the field",
          "[rl][envs][env_state]") {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const auto cartpole = [] {
        gbrl::cartpole env(2);
        env.reset(4);
        return env;
    };
    const json saved = cartpole().save_state();
    const std::string who = "CartPole-v1: saved state: ";
    const std::vector<std::pair<std::vector<std::string>, std::function<void(json&)>>> cases{
        {{who, "missing field \"rng\""}, [](json& s) { s.erase("rng"); }},
        {{who, "missing field \"state\""}, [](json& s) { s.erase("state"); }},
        {{who, "missing field \"version\""}, [](json& s) { s.erase("version"); }},
        {{who, "unknown field \"extra\""}, [](json& s) { s["extra"] = 1; }},
        {{who, "expected a JSON object"},
         [](json& s) {
             s = json::array({1, 2});
         }},
        {{who, "field \"format\" is \"gbrl.minigrid_env\""}, [](json& s) { s["format"] = "gbrl.minigrid_env"; }},
        {{who, "field \"format\" holds 7, not a string"}, [](json& s) { s["format"] = 7; }},
        {{who, "field \"version\" is 2; this build reads version 1"}, [](json& s) { s["version"] = 2; }},
        {{who, "field \"version\" holds 1.5"}, [](json& s) { s["version"] = 1.5; }},
        {{who, "field \"id\" is \"Acrobot-v1\""}, [](json& s) { s["id"] = "Acrobot-v1"; }},
        {{who, "field \"phase\" is \"halfway\""}, [](json& s) { s["phase"] = "halfway"; }},
        {{who, "field \"phase\" holds 1, not a string"}, [](json& s) { s["phase"] = 1; }},
        {{who, "field \"state\" holds \"upright\""}, [](json& s) { s["state"] = "upright"; }},
        {{who, "field \"state\" holds an array of 3 numbers, not 4"}, [](json& s) { s["state"].erase(0); }},
        {{who, "field \"state\" holds null"}, [](json& s) { s["state"] = nullptr; }},
        {{who, "field \"state\"[2] is not finite"}, [nan](json& s) { s["state"][2] = nan; }},
        {{who, "field \"state\"[1] is not finite"}, [](json& s) { s["state"][1] = -HUGE_VAL; }},
        {{who, "field \"state\"[2] holds null"},
         [nan](json& s) { // NaN written as JSON text
             s["state"][2] = nan;
             s = json::parse(s.dump());
         }},
        {{who, "field \"state\"[0] holds true"}, [](json& s) { s["state"][0] = true; }},
        {{who, "field \"state\" holds an array, but an environment that has not started holds none (null)"},
         [](json& s) {
             s["phase"] = "not_started";
             s["state"] = {0.0, 0.0, 0.0, 0.0};
         }},
        {{who, "field \"rng\"[1] holds 1.5, which is not an integer"}, [](json& s) { s["rng"][1] = 1.5; }},
        {{who, "field \"rng\"[0] holds -1, which is not an integer"}, [](json& s) { s["rng"][0] = -1; }},
        {{who, "field \"rng\"[3] holds \"7\""}, [](json& s) { s["rng"][3] = "7"; }},
        {{who, "field \"rng\" holds an array, not the generator's 4 words"}, [](json& s) { s["rng"].erase(3); }},
        {{who, "field \"rng\" holds four zero words"},
         [](json& s) {
             s["rng"] = {0, 0, 0, 0};
         }},
    };
    for (const auto& [expected, damage] : cases) {
        INFO(expected.back());
        check_refused(cartpole, saved, damage, expected);
    }

    // Each classic-control environment checks its own id and state size.
    const auto acrobot = [] {
        gbrl::acrobot env;
        env.reset(1);
        return env;
    };
    check_refused(acrobot, saved, [](json&) {}, {"Acrobot-v1: saved state: ", "field \"id\" is \"CartPole-v1\""});
    check_refused(acrobot, acrobot().save_state(), [](json& s) { s["state"].push_back(0.0); },
                  {"Acrobot-v1: saved state: ", "field \"state\" holds an array of 5 numbers, not 4"});
    const auto car = [] {
        gbrl::mountain_car env;
        env.reset(1);
        return env;
    };
    check_refused(car, car().save_state(), [](json& s) { s["state"][1] = std::numeric_limits<double>::infinity(); },
                  {"MountainCar-v0: saved state: ", "field \"state\"[1] is not finite"});
    const auto continuous = [] {
        gbrl::mountain_car_continuous env;
        env.reset(1);
        return env;
    };
    check_refused(continuous, continuous().save_state(), [](json& s) { s["state"] = {0.5}; },
                  {"MountainCarContinuous-v0: saved state: ", "not 2 numbers"});
    // A pendulum never ends its episodes itself: "finished" is no state of it.
    const auto pendulum = [] {
        gbrl::pendulum env;
        env.reset(1);
        return env;
    };
    check_refused(pendulum, pendulum().save_state(), [](json& s) { s["phase"] = "finished"; },
                  {"Pendulum-v1: saved state: ", "field \"phase\" is \"finished\", but this environment never ends"});
}

TEST_CASE("damaged time-limit and inventory states are refused, naming the field", "[rl][envs][env_state]") {
    using limited_cartpole = gbrl::time_limit<gbrl::cartpole>;
    const auto make = [] {
        limited_cartpole env(gbrl::cartpole(3), 100);
        env.reset(9);
        for (int t = 0; t < 5; ++t) (void)env.step(t % 2);
        return env;
    };
    const json saved = make().save_state();
    const std::string who = "CartPole-v1: saved time-limit state: ";
    const std::vector<std::pair<std::vector<std::string>, std::function<void(json&)>>> cases{
        {{who, "missing field \"elapsed_steps\""}, [](json& s) { s.erase("elapsed_steps"); }},
        {{who, "missing field \"env\""}, [](json& s) { s.erase("env"); }},
        {{who, "field \"elapsed_steps\" holds 1.5, which is not an integer"},
         [](json& s) { s["elapsed_steps"] = 1.5; }},
        {{who, "field \"elapsed_steps\" holds \"5\""}, [](json& s) { s["elapsed_steps"] = "5"; }},
        {{who, "field \"elapsed_steps\" is -1, outside [0, 100) for a running episode"},
         [](json& s) { s["elapsed_steps"] = -1; }},
        {{who, "field \"elapsed_steps\" is 100, outside [0, 100) for a running episode"},
         [](json& s) { s["elapsed_steps"] = 100; }},
        {{who, "field \"elapsed_steps\" is 0, outside [1, 100] for a finished episode"},
         [](json& s) {
             s["phase"] = "finished";
             s["elapsed_steps"] = 0;
         }},
        {{who, "field \"elapsed_steps\" is 5, but no episode has started"},
         [](json& s) { s["phase"] = "not_started"; }},
        {{who, "field \"max_episode_steps\" is 500, this wrapper's limit is 100"},
         [](json& s) { s["max_episode_steps"] = 500; }},
        {{who, "field \"phase\" is \"done\""}, [](json& s) { s["phase"] = "done"; }},
        {{who, "field \"format\" is \"gbrl.classic_control\""}, [](json& s) { s = s["env"]; }},
        // The wrapped environment's own fields, named by its load_state.
        {{"CartPole-v1: saved state: ", "field \"state\"[0] is not finite"},
         [](json& s) { s["env"]["state"][0] = std::numeric_limits<double>::infinity(); }},
        {{"CartPole-v1: saved state: ", "field \"rng\"[2] holds -5"}, [](json& s) { s["env"]["rng"][2] = -5; }},
        // The layout of before portable environment state.
        {{who, "no field \"format\"", "before portable environment state"},
         [](json& s) {
             s = {{"env", s["env"]}, {"elapsed_steps", 5}, {"phase", 1}};
         }},
    };
    for (const auto& [expected, damage] : cases) {
        INFO(expected.back());
        check_refused(make, saved, damage, expected);
    }

    const auto shop = [] {
        inventory env(4);
        env.reset();
        (void)env.step(2);
        return env;
    };
    const json shop_state = shop().save_state();
    const std::string shop_who = "Inventory-v0: saved state: ";
    check_refused(shop, shop_state, [](json& s) { s["stock"] = 41; }, {shop_who, "field \"stock\" is 41"});
    check_refused(shop, shop_state, [](json& s) { s["weekday"] = 2.5; }, {shop_who, "field \"weekday\" holds 2.5"});
    check_refused(shop, shop_state, [](json& s) { s["product"] = -1; }, {shop_who, "field \"product\" is -1"});
    check_refused(shop, shop_state, [](json& s) { s.erase("running"); }, {shop_who, "missing field \"running\""});
    check_refused(shop, shop_state, [](json& s) { s["running"] = 1; }, {shop_who, "field \"running\" holds 1"});
    check_refused(shop, shop_state, [](json& s) { s["rng"][0] = 0.5; }, {shop_who, "field \"rng\"[0] holds 0.5"});

    // MiniGrid reads its numbers exactly too.
    const auto grid = [] {
        gbrl::minigrid_env env("MiniGrid-DoorKey-5x5-v0", 1);
        env.reset();
        return env;
    };
    const json grid_state = grid().save_state();
    const std::string grid_who = "MiniGrid-DoorKey-5x5-v0: saved state: ";
    check_refused(grid, grid_state, [](json& s) { s["version"] = 1.0; }, {grid_who, "field \"version\" holds 1.0"});
    check_refused(grid, grid_state, [](json& s) { s["rng"][1] = -1; }, {grid_who, "field \"rng\"[1] holds -1"});
    check_refused(grid, grid_state, [](json& s) { s["state"]["agent_dir"] = 1.5; },
                  {grid_who, "field \"state\"", "\"agent_dir\" holds 1.5"});
    check_refused(grid, grid_state, [](json& s) { s["state"]["step_count"] = 2.5; },
                  {grid_who, "\"step_count\" holds 2.5"});
    check_refused(grid, grid_state, [](json& s) { s["state"]["agent_pos"][1] = 1.5; },
                  {grid_who, "\"agent_pos\"[1] holds 1.5"});
    check_refused(grid, grid_state, [](json& s) { s["state"]["grid"][0][0][0] = 2.5; },
                  {grid_who, "\"object\" holds 2.5"});
}

TEST_CASE("the vector environment's snapshot holds every copy's JSON state and is versioned",
          "[rl][envs][vector_env][env_state]") {
    using env_type = gbrl::time_limit<gbrl::cartpole>;
    gbrl::vector_env<env_type> a(3, env_type{});
    a.reset(21);
    gbrl::rng actions(4);
    std::vector<int> step_actions(3);
    const auto draw = [&] {
        for (auto& action : step_actions) action = static_cast<int>(actions.below(2));
        return std::span<const int>(step_actions);
    };
    for (int t = 0; t < 70; ++t) (void)a.step(draw());
    const json saved = a.snapshot();
    CHECK(saved.at("version") == 2);
    CHECK_FALSE(saved.contains("env_bytes"));
    REQUIRE(saved.at("env_states").size() == 3);
    CHECK(saved.at("env_states")[1] == a.env(1).save_state());

    gbrl::vector_env<env_type> b(3, env_type{});
    b.restore(json::from_cbor(json::to_cbor(saved)));
    CHECK(b.snapshot() == saved);
    for (int t = 0; t < 2000; ++t) {
        const auto step = draw();
        const auto& ra = a.step(step);
        const auto ra_observations = ra.observations;
        const auto ra_rewards = ra.rewards;
        const auto ra_terminated = ra.terminated;
        const auto ra_truncated = ra.truncated;
        const auto& rb = b.step(step);
        REQUIRE(ra_observations == rb.observations);
        REQUIRE(ra_rewards == rb.rewards);
        REQUIRE((ra_terminated == rb.terminated).all());
        REQUIRE((ra_truncated == rb.truncated).all());
    }
    CHECK(a.snapshot() == b.snapshot());

    const auto refused = [&](const std::function<void(json&)>& damage, const std::vector<std::string>& expected) {
        json damaged = saved;
        damage(damaged);
        gbrl::vector_env<env_type> target(3, env_type{});
        target.reset(5);
        const json before = target.snapshot();
        std::string message;
        try {
            target.restore(damaged);
        } catch (const gbrl::error& failure) {
            message = failure.what();
        }
        INFO("message: " << message);
        REQUIRE_FALSE(message.empty());
        for (const auto& part : expected) CHECK_THAT(message, Contains(part));
        CHECK(target.snapshot() == before); // nothing changed
    };
    // A snapshot of before portable environment state: raw bytes, no version.
    refused(
        [](json& s) {
            s.erase("version");
            s.erase("env_states");
            s["env_bytes"] = {"00ff", "00ff", "00ff"};
        },
        {"version 1", "\"CartPole-v1\"", "raw bytes", "predates portable environment state", "version 2"});
    refused([](json& s) { s["version"] = 3; }, {"environment snapshot of version 3", "versions 1 and 2"});
    refused([](json& s) { s["version"] = 2.5; }, {"\"envs.version\" holds 2.5"});
    refused([](json& s) { s["env_states"][2]["env"]["state"][3] = "fast"; },
            {"field \"envs.env_states\"[2]", "CartPole-v1: saved state: field \"state\"[3] holds \"fast\""});
    refused([](json& s) { s["env_states"][0]["elapsed_steps"] = 2.5; },
            {"field \"envs.env_states\"[0]", "saved time-limit state: field \"elapsed_steps\" holds 2.5"});
    refused([](json& s) { s["env_states"].erase(1); }, {"snapshot has 2 copies, this has 3"});
    refused([](json& s) { s["lengths"][1] = 1.5; }, {"\"envs.lengths\"[1] holds 1.5"});
    refused([](json& s) { s["started"] = "yes"; }, {"\"envs.started\""});
    // A snapshot of version 1 whose environments were saved as JSON (MiniGrid's, unchanged) still loads.
    gbrl::vector_env<gbrl::minigrid_env> grids(2, gbrl::minigrid_env("MiniGrid-DoorKey-5x5-v0"));
    grids.reset(8);
    json old = grids.snapshot();
    old.erase("version");
    gbrl::vector_env<gbrl::minigrid_env> restored(2, gbrl::minigrid_env("MiniGrid-DoorKey-5x5-v0"));
    restored.restore(old);
    CHECK(restored.snapshot() == grids.snapshot());
}
