// Replays Minigrid 2.3.1's recorded episodes (every *.json in $GBRL_MINIGRID_REFERENCE_DIR, by default
// tests/data/minigrid of this repository; the format is in tests/data/README.md): each
// episode starts from its recorded initial_state, and every observation (image, direction, mission, the
// 51 categorical strings), carried object, reward and both flags are compared.
//
// The case is hidden ([.]) and runs as its own CTest entry (rl.envs.minigrid_parity), which reports a
// missing default folder as skipped; see reference_data.hpp.

#include "rl/envs/reference_data.hpp"

#include <catch2/catch.hpp>
#include <gbrl/rl/envs/minigrid.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
namespace mg = gbrl::minigrid;
using nlohmann::json;

constexpr double k_reward_tolerance = 1e-6;

/// "object,color,state" of a recorded image cell, as GBRL's categorical observation names it.
std::string cell_name(const json& cell) {
    return std::string(mg::k_object_names.at(cell.at(0).get<std::size_t>())) + "," +
           std::string(mg::k_color_names.at(cell.at(1).get<std::size_t>())) + "," +
           std::string(mg::k_state_names.at(cell.at(2).get<std::size_t>()));
}

struct episode_checker {
    const gbrl::minigrid_env& env;
    std::string where;
    std::vector<std::string> problems;

    void expect(bool same, const std::string& what) {
        if (!same) problems.push_back(where + ": " + what);
    }

    /// Compares what an observation should show (a recorded initial_obs or step) with the environment.
    void compare_observation(const gbrl::minigrid_env::observation_type& observation, const json& recorded) {
        const auto image = env.image();
        const auto from_codes = mg::image_of(observation.codes.data());
        const auto strings = env.decode(observation);
        const auto& expected_image = recorded.at("image");
        bool image_same = expected_image.size() == 7;
        bool strings_same = true;
        for (int i = 0; i < 7 && image_same; ++i)
            for (int j = 0; j < 7; ++j) {
                const auto& cell = expected_image.at(i).at(j);
                const mg::encoded_cell want{cell.at(0).get<std::uint8_t>(), cell.at(1).get<std::uint8_t>(),
                                            cell.at(2).get<std::uint8_t>()};
                image_same = image_same && image[i][j] == want && from_codes[i][j] == want;
                strings_same = strings_same && strings[static_cast<std::size_t>(i * 7 + j)] == cell_name(cell);
            }
        expect(image_same, "image differs");
        expect(strings_same, "the decoded view strings differ from the image's");
        const int direction = recorded.at("direction").get<int>();
        expect(observation.codes[49] == direction, "direction differs");
        expect(strings[49] == std::to_string(direction), "decoded direction differs");
        const auto mission = recorded.at("mission").get<std::string>();
        expect(strings[50] == mission && env.mission() == mission, "mission differs");
        if (recorded.contains("categorical")) {
            const auto& categorical = recorded.at("categorical");
            bool same = categorical.size() == strings.size();
            for (std::size_t f = 0; same && f < strings.size(); ++f)
                same = categorical.at(f).get<std::string>() == strings[f];
            expect(same, "the 51 categorical strings differ");
        }
    }

    void compare_carrying(const json& recorded) {
        const auto& carried = env.carrying();
        if (recorded.is_null()) {
            expect(carried.is_empty(), "carries something, the recording nothing");
        } else {
            const bool same = !carried.is_empty() &&
                              std::string(mg::k_object_names[static_cast<std::size_t>(carried.kind)]) ==
                                  recorded.at(0).get<std::string>() &&
                              std::string(mg::k_color_names[static_cast<std::size_t>(carried.color)]) ==
                                  recorded.at(1).get<std::string>();
            expect(same, "carried object differs (recorded " + recorded.dump() + ")");
        }
    }
};

struct file_report {
    std::string env;
    int episodes = 0;
    int steps = 0;
    int categorical_steps = 0;
    int rewarded = 0;
    /// Steps (and initial observations) where anything differs.
    int mismatching_steps = 0;
    std::string first_problem;
};

file_report replay_file(const json& file) {
    file_report report;
    report.env = file.at("env").get<std::string>();
    (void)gbrl::minigrid_env(report.env); // an unknown id throws here, even for a file without episodes
    for (const auto& episode : file.at("episodes")) {
        gbrl::minigrid_env env(report.env);
        episode_checker check{env, "", {}};
        const auto where = [&](int step) {
            return gbrl::detail::concat(
                report.env, " episode ", report.episodes, " (seed ", episode.value("seed", -1), ") ",
                step < 0 ? std::string("initial observation") : gbrl::detail::concat("step ", step));
        };
        try {
            check.where = where(-1);
            const auto state = gbrl::minigrid_state_from_json(episode.at("initial_state"), env.task().family);
            check.expect(state.max_steps == env.task().max_steps, "max_steps differs from the task's");
            const auto first = env.set_state(state);
            check.compare_observation(first, episode.at("initial_obs"));
            report.mismatching_steps += check.problems.empty() ? 0 : 1; // the initial observation counts as one
            int index = 0;
            for (const auto& step : episode.at("steps")) {
                check.where = where(index);
                const std::size_t before = check.problems.size();
                const auto result = env.step(step.at("action").get<int>());
                check.compare_observation(result.observation, step);
                check.compare_carrying(step.at("carrying"));
                const double want = step.at("reward").get<double>();
                check.expect(std::abs(result.reward - want) <= k_reward_tolerance,
                             gbrl::detail::concat("reward ", result.reward, ", recorded ", want));
                check.expect(result.terminated == step.at("terminated").get<bool>(), "terminated differs");
                check.expect(result.truncated == step.at("truncated").get<bool>(), "truncated differs");
                report.mismatching_steps += check.problems.size() > before ? 1 : 0;
                report.categorical_steps += step.contains("categorical") ? 1 : 0;
                report.rewarded += want > 0 ? 1 : 0;
                ++report.steps;
                ++index;
            }
        } catch (const std::exception& error) {
            check.problems.push_back(check.where + ": threw " + error.what());
            ++report.mismatching_steps;
        }
        if (!check.problems.empty() && report.first_problem.empty()) report.first_problem = check.problems.front();
        ++report.episodes;
    }
    return report;
}

} // namespace

TEST_CASE("every recorded MiniGrid episode is reproduced step for step", "[.][minigrid_parity][rl][envs]") {
    const fs::path dir =
        gbrl_test::require_reference_folder("GBRL_MINIGRID_REFERENCE_DIR", "minigrid", "minigrid parity");
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir))
        if (entry.is_regular_file() && entry.path().extension() == ".json") files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    REQUIRE(!files.empty());

    std::cout << "minigrid parity against " << dir.string() << ":\n";
    int total_steps = 0;
    for (const auto& path : files) {
        INFO("file: " << path.filename().string());
        std::ifstream in(path);
        REQUIRE(in);
        const json file = json::parse(in);
        file_report report;
        try {
            report = replay_file(file);
        } catch (const gbrl::value_error& unknown) { // an id minigrid_env does not know
            FAIL_CHECK(unknown.what());
            continue;
        }
        std::cout << "  " << report.env << ": " << report.episodes << " episodes, " << report.steps << " steps ("
                  << report.categorical_steps << " with recorded categorical strings, " << report.rewarded
                  << " rewarded), mismatching steps " << report.mismatching_steps << '\n';
        INFO(report.first_problem);
        CHECK(report.steps > 0);
        CHECK(report.mismatching_steps == 0);
        total_steps += report.steps;
    }
    std::cout << "  total: " << files.size() << " files, " << total_steps << " steps" << std::endl;
}

namespace {

/// An episode of `id` recorded in the reference files' format from minigrid_env itself.
json record_episode(std::string_view id, std::uint64_t seed, int max_steps) {
    gbrl::minigrid_env env(id, seed);
    const auto observe = [&](const gbrl::minigrid_env::observation_type& observation) {
        json image = json::array();
        for (const auto& column : env.image()) {
            json cells = json::array();
            for (const auto& cell : column) cells.push_back({cell.object, cell.color, cell.state});
            image.push_back(cells);
        }
        const auto strings = env.decode(observation);
        return json{{"image", image},
                    {"direction", observation.codes[49]},
                    {"mission", env.mission()},
                    {"categorical", std::vector<std::string>(strings.begin(), strings.end())}};
    };
    const auto first = env.reset();
    json episode = {{"seed", seed},
                    {"initial_state", gbrl::minigrid_state_to_json(env.state(), env.task().family)},
                    {"initial_obs", observe(first)},
                    {"steps", json::array()}};
    gbrl::rng actions(seed);
    for (int t = 0; t < max_steps; ++t) {
        const int action = static_cast<int>(actions.below(7));
        const auto result = env.step(action);
        json step = observe(result.observation);
        step["action"] = action;
        const auto& carried = env.carrying();
        step["carrying"] = carried.is_empty()
                               ? json()
                               : json::array({std::string(mg::k_object_names[static_cast<std::size_t>(carried.kind)]),
                                              std::string(mg::k_color_names[static_cast<std::size_t>(carried.color)])});
        step["reward"] = result.reward;
        step["terminated"] = result.terminated;
        step["truncated"] = result.truncated;
        episode["steps"].push_back(step);
        if (result.terminated || result.truncated) break;
    }
    return episode;
}

} // namespace

TEST_CASE("the minigrid parity check reports an episode that disagrees", "[rl][envs][minigrid]") {
    json file = {{"env", "MiniGrid-DoorKey-6x6-v0"}, {"episodes", {record_episode("MiniGrid-DoorKey-6x6-v0", 1, 60)}}};
    REQUIRE(file["episodes"][0]["steps"].size() > 10);
    CHECK(replay_file(file).mismatching_steps == 0);

    const auto disagrees = [&](const std::function<void(json&)>& damage) {
        json copy = file;
        damage(copy["episodes"][0]);
        return replay_file(copy).mismatching_steps == 1;
    };
    CHECK(disagrees([](json& e) { e["steps"][3]["image"][3][5] = {2, 5, 0}; }));
    CHECK(disagrees([](json& e) { e["steps"][4]["direction"] = (e["steps"][4]["direction"].get<int>() + 1) % 4; }));
    CHECK(disagrees([](json& e) { e["steps"][5]["reward"] = 0.5; }));
    CHECK(disagrees([](json& e) { e["steps"][6]["terminated"] = true; }));
    CHECK(disagrees([](json& e) { e["steps"][7]["categorical"][50] = "reach the goal"; }));
    CHECK(disagrees([](json& e) { e["steps"][8]["carrying"] = {"ball", "red"}; }));
    CHECK(disagrees([](json& e) { e["initial_obs"]["image"][0][0] = {2, 5, 0}; }));
    // An initial state that the task cannot have fails the episode.
    CHECK(disagrees([](json& e) { e["initial_state"]["mission"] = "get to the green goal square"; }));

    json unknown = {{"env", "MiniGrid-Nowhere-v0"}, {"episodes", json::array()}};
    CHECK_THROWS_AS(replay_file(unknown), gbrl::value_error);
}
