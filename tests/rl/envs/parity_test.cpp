// Replays Gymnasium 0.29.1's recorded trajectories (every *.json in $GBRL_ENV_REFERENCE_DIR, by default
// tests/data/envs of this repository; the format is in tests/data/README.md) and
// compares every observation, reward and termination flag.
//
// The replay is hidden ([.]) and runs as its own CTest entry (rl.envs.gymnasium_parity), which reports a
// missing default folder as skipped and fails on a missing folder that the variable names; see
// reference_data.hpp.

#include "rl/envs/reference_data.hpp"

#include <catch2/catch.hpp>
#include <gbrl/rl/envs/registry.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double k_tolerance = 1e-5;

struct parity_report {
    std::string env;
    int episodes = 0;
    int steps = 0;
    int mismatches = 0;
    std::string first_mismatch;
    double max_observation_diff = 0;
    double max_reward_diff = 0;
};

template <class Env> typename Env::action_type read_action(const json& value) {
    if constexpr (gbrl::has_discrete_actions<Env>) {
        return value.get<int>();
    } else {
        // The files hold the actions as float64, but the recorder stepped Gymnasium with them as float32
        // arrays, the Box's dtype: the first reward of every Pendulum episode, a function of the given
        // state and of the action alone, matches bit for bit only with the float action.
        typename Env::action_type action{};
        REQUIRE(value.size() == action.size());
        for (std::size_t i = 0; i < action.size(); ++i) action[i] = static_cast<float>(value.at(i).get<double>());
        return action;
    }
}

template <class Env> parity_report replay(const json& file) {
    parity_report report;
    report.env = std::string(Env::k_id);
    CHECK(file.at("max_episode_steps").get<gbrl::index_t>() == Env::k_max_episode_steps);
    for (const auto& episode : file.at("episodes")) {
        Env env;
        typename Env::state_type state{};
        const auto& initial = episode.at("initial_state");
        REQUIRE(initial.size() == state.size());
        for (std::size_t i = 0; i < state.size(); ++i) state[i] = initial.at(i).get<double>();
        env.set_state(state);

        int step_index = 0;
        for (const auto& step : episode.at("steps")) {
            const auto result = env.step(read_action<Env>(step.at("action")));
            const auto& expected = step.at("obs");
            bool same = expected.size() == result.observation.size() &&
                        step.at("terminated").get<bool>() == result.terminated && !result.truncated;
            for (std::size_t i = 0; same && i < result.observation.size(); ++i) {
                const double diff = std::abs(double{result.observation[i]} - expected.at(i).get<double>());
                report.max_observation_diff = std::max(report.max_observation_diff, diff);
                same = diff <= k_tolerance;
            }
            const double reward_diff = std::abs(result.reward - step.at("reward").get<double>());
            report.max_reward_diff = std::max(report.max_reward_diff, reward_diff);
            same = same && reward_diff <= k_tolerance;
            if (!same && report.mismatches++ == 0)
                report.first_mismatch = gbrl::detail::concat("episode ", report.episodes, ", step ", step_index,
                                                             ": expected ", step.dump());
            ++step_index;
            ++report.steps;
        }
        ++report.episodes;
    }
    return report;
}

/// Environments whose internal state is an array of doubles: the classic-control ones, which these
/// files record (the lunar landers' recordings have their own test, lunar_lander_test.cpp).
template <class Env>
concept array_state = requires {
    std::tuple_size<typename Env::state_type>::value;
};

/// Replays one reference file with the environment it names; throws gbrl::value_error for an unknown
/// one, or one these files do not record.
parity_report check_reference(const json& file) {
    const auto id = file.at("env").get<std::string>();
    return gbrl::visit_environment(id, [&]<class Env>(std::type_identity<Env>) -> parity_report {
        if constexpr (array_state<Env>)
            return replay<Env>(file);
        else
            throw gbrl::value_error(gbrl::detail::concat(id, " is not a classic-control environment"));
    });
}

} // namespace

TEST_CASE("every environment with a reference file reproduces Gymnasium's trajectories",
          "[.][env_parity][rl][envs][parity]") {
    const fs::path dir = gbrl_test::require_reference_folder("GBRL_ENV_REFERENCE_DIR", "envs", "environment parity");
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir))
        if (entry.is_regular_file() && entry.path().extension() == ".json") files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    REQUIRE(!files.empty());

    std::cout << "environment parity against " << dir.string() << " (tolerance " << k_tolerance << "):\n";
    for (const auto& path : files) {
        INFO("file: " << path.filename().string());
        std::ifstream in(path);
        REQUIRE(in);
        const json file = json::parse(in);
        parity_report report;
        try {
            report = check_reference(file);
        } catch (const gbrl::value_error& unknown) {
            // An unknown environment fails the test; the other files are still checked.
            FAIL_CHECK(unknown.what());
            continue;
        }
        std::cout << "  " << report.env << ": " << report.episodes << " episodes, " << report.steps
                  << " steps, max |obs diff| " << report.max_observation_diff << ", max |reward diff| "
                  << report.max_reward_diff << ", mismatching steps " << report.mismatches << '\n';
        INFO(report.first_mismatch);
        CHECK(report.steps > 0);
        CHECK(report.mismatches == 0);
    }
}

TEST_CASE("the parity check rejects a file naming an unknown environment", "[rl][envs][parity]") {
    const json file = {{"env", "LunarLander-v9"}, {"max_episode_steps", 10}, {"episodes", json::array()}};
    CHECK_THROWS_AS(check_reference(file), gbrl::value_error);
}

TEST_CASE("the parity check reports a trajectory that disagrees", "[rl][envs][parity]") {
    // One MountainCar step from rest at the bottom with no push, written out by hand; then a wrong copy.
    const double velocity = std::cos(3 * -0.5) * -0.0025;
    const json good_step = {
        {"action", 1},
        {"obs", {double{static_cast<float>(-0.5 + velocity)}, double{static_cast<float>(velocity)}}},
        {"reward", -1.0},
        {"terminated", false}};
    json file = {{"env", "MountainCar-v0"},
                 {"max_episode_steps", 200},
                 {"episodes", {{{"initial_state", {-0.5, 0.0}}, {"steps", {good_step}}}}}};
    CHECK(check_reference(file).mismatches == 0);

    file["episodes"][0]["steps"][0]["obs"][1] = velocity + 1e-4;
    CHECK(check_reference(file).mismatches == 1);
    file["episodes"][0]["steps"][0]["obs"][1] = double{static_cast<float>(velocity)};
    file["episodes"][0]["steps"][0]["terminated"] = true;
    CHECK(check_reference(file).mismatches == 1);
}
