// The lunar lander (LunarLander-v2, LunarLanderContinuous-v2) against Gymnasium 0.29.1's recorded
// episodes, and its behaviour.
//
// The recordings (every *.json in $GBRL_LUNARLANDER_REFERENCE_DIR, by default tests/data/lunarlander;
// the format is in tests/data/README.md) come from Box2D 2.3, and we run Box2D 2.4, whose joint and
// contact solvers differ; so the replay is hidden ([.]), runs as its own CTest entry
// (rl.envs.lunarlander_parity, skipped when the default folder is missing, failed when a folder the
// variable names is) and checks three layers:
//   (a) rules, exactly: from every recorded state, the observation, shaping, reward, termination,
//       clipping and engine powers; the terrain and the starting bodies; the masses; the heuristic;
//   (b) one physics step from every recorded in-flight state, within measured tolerances;
//   (c) whole episodes from the recorded start, actions and random numbers, as far as they agree.
// Without Box2D (no GBRL_HAS_BOX2D) this file compiles to nothing and CMake adds no lander tests.

#if defined(GBRL_HAS_BOX2D)

#include "rl/envs/reference_data.hpp"

#include <catch2/catch.hpp>
#include <gbrl/rl/envs/lunar_lander.hpp>
#include <gbrl/rl/envs/registry.hpp>
#include <gbrl/rl/envs/time_limit.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <numbers>
#include <string>
#include <type_traits>
#include <vector>

namespace {

namespace fs = std::filesystem;
using gbrl::lunar::bodies;
using gbrl::lunar::body_state;
using nlohmann::json;

// ------------------------------------------------------------------------------ tolerances (measured)
// Layer (b), one step of Box2D 2.4 from a state recorded in flight (no ground contact before or after),
// in a new world (no warm-starting impulses), both files alike:
// - both legs within their joint limits (177 steps per file): at most 6.73e-5 on the observation,
//   1.57e-2 on a body state component (a leg's angular velocity) and 4.72e-3 on the reward, what the
//   same test measures in Box2D 2.3 itself (6.7e-5, 0.016, 4.7e-3);
// - a recorded leg beyond its joint limit (about 1,300 steps per file): Box2D 2.3 lets a leg that its
//   motor drives against the limit run on past it at the motor's speed (0.3 rad/s) for about ten
//   steps and rest up to 0.055 rad beyond it, where 2.4 holds it at the limit; at most 8.04e-3 on the
//   observation, 0.299 on a body state component (the leg's angular velocity: the motor's speed) and
//   9.34e-2 on the reward.
constexpr double k_flight_observation_tolerance = 1e-4;
constexpr double k_flight_body_tolerance = 2e-2;
constexpr double k_flight_reward_tolerance = 6e-3;
constexpr double k_limit_observation_tolerance = 1.2e-2;
constexpr double k_limit_body_tolerance = 0.35;
constexpr double k_limit_reward_tolerance = 0.15;
// Layer (c): where a replayed episode counts as agreeing with the recording (any observation component
// further off, or a different termination, ends the agreement), and how far every episode must agree
// (measured: 14 steps at least, where the legs reach their joint limits; see above).
constexpr double k_episode_agreement = 1e-3;
constexpr int k_min_agreeing_steps = 10;
// The reset's own step, where Box2D 2.4 pulls the legs' violated joints together differently (measured
// 2.39e-4 on the observation).
constexpr double k_reset_observation_tolerance = 5e-4;

// ------------------------------------------------------------------------------------ reading files

body_state body_of(const json& v) {
    REQUIRE(v.size() == 6);
    std::array<float, 6> values{};
    for (std::size_t i = 0; i < 6; ++i) values[i] = static_cast<float>(v.at(i).get<double>());
    return body_state::of(values);
}
bodies bodies_of(const json& step) {
    return {body_of(step.at("lander")), {body_of(step.at("legs").at(0)), body_of(step.at("legs").at(1))}};
}
std::array<double, 2> pair_of(const json& v) { return {v.at(0).get<double>(), v.at(1).get<double>()}; }
std::array<float, 8> observation_of(const json& v) {
    std::array<float, 8> out{};
    for (std::size_t i = 0; i < 8; ++i) out[i] = static_cast<float>(v.at(i).get<double>());
    return out;
}
gbrl::lunar::height_draws draws_of(const json& episode) {
    gbrl::lunar::height_draws out{};
    const auto& draws = episode.at("terrain").at("height_draws");
    REQUIRE(draws.size() == out.size());
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = draws.at(i).get<double>();
    return out;
}
std::array<bool, 2> contacts_of(const json& step) {
    return {step.at("ground_contact").at(0).get<bool>(), step.at("ground_contact").at(1).get<bool>()};
}
template <class Env> typename Env::action_type action_of(const json& step) {
    if constexpr (Env::k_continuous)
        return {static_cast<float>(step.at("action").at(0).get<double>()),
                static_cast<float>(step.at("action").at(1).get<double>())};
    else
        return step.at("action").get<int>();
}
/// The state before step k (k = 0 is the state after the reset's step).
const json& state_before(const json& episode, std::size_t k) {
    return k == 0 ? episode.at("reset_step") : episode.at("steps").at(k - 1);
}

double max_abs_diff(const std::array<float, 8>& a, const std::array<float, 8>& b) {
    double out = 0;
    for (std::size_t i = 0; i < 8; ++i) out = std::max(out, std::abs(double{a[i]} - double{b[i]}));
    return out;
}
double max_abs_diff(const bodies& a, const bodies& b) {
    double out = 0;
    const std::array<const body_state*, 3> x = {&a.lander, &a.legs[0], &a.legs[1]};
    const std::array<const body_state*, 3> y = {&b.lander, &b.legs[0], &b.legs[1]};
    for (std::size_t k = 0; k < 3; ++k)
        for (std::size_t i = 0; i < 6; ++i)
            out = std::max(out, std::abs(double{x[k]->values()[i]} - double{y[k]->values()[i]}));
    return out;
}

/// Max, 99th percentile and median of a sample.
struct spread {
    double max = 0, p99 = 0, median = 0;
};
spread spread_of(std::vector<double> values) {
    if (values.empty()) return {};
    std::sort(values.begin(), values.end());
    const auto at = [&](double q) {
        return values[static_cast<std::size_t>(q * static_cast<double>(values.size() - 1))];
    };
    return {values.back(), at(0.99), at(0.5)};
}

// ------------------------------------------------------------------------------------------ layer a

struct rules_report {
    int steps = 0;      // recorded steps whose observation, shaping, reward and termination were recomputed
    int mismatches = 0; // any of them not exactly equal
    double max_shaping_diff = 0;
    double max_reward_diff = 0;
    int heuristic_steps = 0; // steps of heuristic episodes whose action the heuristic port recomputed
    int heuristic_mismatches = 0;
    int sleep_mismatches = 0;
    std::string first_mismatch;
};

template <class Env> rules_report check_rules(const json& file) {
    using namespace gbrl::lunar;
    rules_report report;
    const auto note = [&](bool same, const std::string& where) {
        if (!same && report.mismatches++ == 0) report.first_mismatch = where;
    };
    for (const auto& episode : file.at("episodes")) {
        const std::string name = "seed " + std::to_string(episode.at("seed").get<int>());
        // Terrain, helipad and the bodies as created.
        const auto draws = draws_of(episode);
        const auto& terrain = episode.at("terrain");
        const auto height = flattened_heights(draws);
        const auto smooth = smoothed_heights(draws);
        for (std::size_t i = 0; i < height.size(); ++i)
            note(height[i] == terrain.at("height").at(i).get<double>(), name + ": terrain height");
        for (std::size_t i = 0; i < smooth.size(); ++i) {
            note(smooth[i] == terrain.at("smooth_y").at(i).get<double>(), name + ": smooth_y");
            note(chunk_x(i) == terrain.at("chunk_x").at(i).get<double>(), name + ": chunk_x");
        }
        note(k_helipad_x1 == terrain.at("helipad_x1").get<double>() &&
                 k_helipad_x2 == terrain.at("helipad_x2").get<double>() &&
                 k_helipad_y == terrain.at("helipad_y").get<double>(),
             name + ": helipad");
        const auto& created = episode.at("created");
        note(created_bodies() == bodies{body_of(created.at("lander")),
                                        {body_of(created.at("legs").at(0)), body_of(created.at("legs").at(1))}},
             name + ": created bodies");

        // The reset's step: observation and the first shaping.
        const auto& reset = episode.at("reset_step");
        const auto first = observation_of(bodies_of(reset).lander, contacts_of(reset)[0], contacts_of(reset)[1]);
        note(to_float_observation(first) == observation_of(reset.at("obs")), name + ": reset observation");
        note(shaping_of(first) == reset.at("prev_shaping").get<double>(), name + ": reset shaping");

        // Sleep timers as Box2D's island rule keeps them, from the recorded velocities.
        const float h = static_cast<float>(1.0 / k_fps);
        const float lin_tol = 0.01f, ang_tol = 2.0f / 180.0f * b2_pi;
        std::array<float, 3> timers{};
        std::array<float, 8> last_obs = observation_of(reset.at("obs"));
        double prev_shaping = reset.at("prev_shaping").get<double>();
        int k = 0;
        for (const auto& step : episode.at("steps")) {
            const std::string where = name + ", step " + std::to_string(k++);
            throttle power;
            if constexpr (Env::k_continuous) {
                const auto given = action_of<Env>(step);
                const auto clipped = clipped_action(given[0], given[1]);
                note(clipped[0] == static_cast<float>(step.at("clipped_action").at(0).get<double>()) &&
                         clipped[1] == static_cast<float>(step.at("clipped_action").at(1).get<double>()),
                     where + ": clipped action");
                power = throttle_of_continuous(clipped[0], clipped[1]);
                if (episode.at("policy") == "heuristic") {
                    ++report.heuristic_steps;
                    if (heuristic_continuous_action(last_obs) != clipped) ++report.heuristic_mismatches;
                }
            } else {
                const int action = action_of<Env>(step);
                power = throttle_of_discrete(action);
                if (episode.at("policy") == "heuristic") {
                    ++report.heuristic_steps;
                    if (heuristic_action(last_obs) != action) ++report.heuristic_mismatches;
                }
            }
            note(power.m_power == step.at("m_power").get<double>() && power.s_power == step.at("s_power").get<double>(),
                 where + ": engine powers");

            const bodies now = bodies_of(step);
            const auto contacts = contacts_of(step);
            const auto s = observation_of(now.lander, contacts[0], contacts[1]);
            const double shaping = shaping_of(s);
            const auto outcome = reward_of(shaping, &prev_shaping, power, s[0], step.at("game_over").get<bool>(),
                                           step.at("awake").get<bool>());
            report.max_shaping_diff =
                std::max(report.max_shaping_diff, std::abs(shaping - step.at("prev_shaping").get<double>()));
            report.max_reward_diff =
                std::max(report.max_reward_diff, std::abs(outcome.reward - step.at("reward").get<double>()));
            note(to_float_observation(s) == observation_of(step.at("obs")), where + ": observation");
            note(shaping == step.at("prev_shaping").get<double>(), where + ": shaping");
            note(outcome.reward == step.at("reward").get<double>(), where + ": reward");
            note(outcome.terminated == step.at("terminated").get<bool>(), where + ": terminated");
            ++report.steps;

            const std::array<const body_state*, 3> all = {&now.lander, &now.legs[0], &now.legs[1]};
            float min_timer = std::numeric_limits<float>::max();
            for (std::size_t b = 0; b < 3; ++b) {
                const body_state& x = *all[b];
                if (x.omega * x.omega > ang_tol * ang_tol || x.vx * x.vx + x.vy * x.vy > lin_tol * lin_tol)
                    timers[b] = 0.0f;
                else
                    timers[b] += h;
                min_timer = std::min(min_timer, timers[b]);
            }
            const bool asleep = min_timer >= 0.5f;
            if (asleep) timers = {};
            bool same_sleep = asleep == !step.at("awake").get<bool>();
            for (std::size_t b = 0; b < 3; ++b)
                same_sleep = same_sleep && timers[b] == static_cast<float>(step.at("sleep_time").at(b).get<double>());
            if (!same_sleep) ++report.sleep_mismatches;

            prev_shaping = step.at("prev_shaping").get<double>();
            last_obs = observation_of(step.at("obs"));
        }
    }
    return report;
}

// ------------------------------------------------------------------------------------------ layer b

/// The differences of one group of replayed steps.
struct step_diffs {
    std::vector<double> observation, body, reward;
    [[nodiscard]] int steps() const { return static_cast<int>(observation.size()); }
};

struct one_step_report {
    step_diffs free;     // in flight, both legs within their joint limits
    step_diffs at_limit; // in flight, a recorded leg beyond its joint limit (Box2D 2.3's doing)
};

/// Box2D 2.3 lets a leg that its motor drives against a joint limit run on past it at the motor's speed
/// for about ten steps, and rest up to 0.055 rad beyond it; Box2D 2.4 stops it at the limit, and pushes
/// a leg that starts beyond the limit back towards it. True when a recorded leg is beyond its limit
/// (lower 0.4 for legs[0], upper -0.4 for legs[1]).
bool beyond_limit(const bodies& at) {
    const double joint0 = double{at.legs[0].angle} - at.lander.angle;
    const double joint1 = double{at.legs[1].angle} - at.lander.angle;
    return joint0 < 0.4 || joint1 > -0.4;
}

template <class Env> one_step_report check_one_steps(const json& file) {
    one_step_report report;
    for (const auto& episode : file.at("episodes")) {
        const auto draws = draws_of(episode);
        const auto& steps = episode.at("steps");
        for (std::size_t k = 0; k < steps.size(); ++k) {
            const json& before = state_before(episode, k);
            const json& after = steps.at(k);
            // In flight: no ground contact before or after, nothing touched, still awake.
            if (!before.at("touching").empty() || !after.at("touching").empty() || after.at("game_over").get<bool>() ||
                !after.at("awake").get<bool>())
                continue;
            Env env;
            gbrl::lunar::lander_state state;
            state.terrain = draws;
            state.at = bodies_of(before);
            state.ground_contact = contacts_of(before);
            state.game_over = before.at("game_over").get<bool>();
            state.prev_shaping = before.at("prev_shaping").get<double>();
            env.set_state(state);
            const auto result = env.step_with_draws(action_of<Env>(after), pair_of(after.at("uniform")));
            step_diffs& group =
                beyond_limit(bodies_of(before)) || beyond_limit(bodies_of(after)) ? report.at_limit : report.free;
            group.observation.push_back(max_abs_diff(result.observation, observation_of(after.at("obs"))));
            group.body.push_back(max_abs_diff(env.physics().all_bodies(), bodies_of(after)));
            group.reward.push_back(std::abs(result.reward - after.at("reward").get<double>()));
        }
    }
    return report;
}

// ------------------------------------------------------------------------------------------ layer c

struct episode_report {
    int episodes = 0;
    int steps = 0;          // recorded steps replayed and compared
    int agreeing_steps = 0; // steps before each episode's first disagreement, summed
    int min_agreeing = std::numeric_limits<int>::max();
    int same_ending = 0; // episodes that end at the same step, the same way
    double max_reset_diff = 0;
    std::vector<std::string> divergences;
};

const char* ending_of(const gbrl::lunar::world& world, const std::array<float, 8>& obs) {
    if (!world.awake()) return "asleep";
    if (world.game_over()) return "lander_touched_ground";
    if (std::abs(obs[0]) >= 1) return "out_of_bounds";
    return "running";
}

template <class Env> episode_report check_episodes(const json& file) {
    episode_report report;
    for (const auto& episode : file.at("episodes")) {
        Env env;
        const auto& reset = episode.at("reset_step");
        const auto first =
            env.reset_with_draws(draws_of(episode), pair_of(episode.at("initial_force")), pair_of(reset.at("uniform")));
        report.max_reset_diff = std::max(report.max_reset_diff, max_abs_diff(first, observation_of(reset.at("obs"))));
        int agreeing = -1;
        int k = 0;
        bool ended = false;
        std::string ending = "running";
        const auto& steps = episode.at("steps");
        for (const auto& step : steps) {
            const auto result = env.step_with_draws(action_of<Env>(step), pair_of(step.at("uniform")));
            ++report.steps;
            const double diff = max_abs_diff(result.observation, observation_of(step.at("obs")));
            if (agreeing < 0 && (diff > k_episode_agreement || result.terminated != step.at("terminated").get<bool>()))
                agreeing = k;
            ++k;
            if (result.terminated) {
                ended = true;
                ending = ending_of(env.physics(), result.observation);
                break;
            }
        }
        if (agreeing < 0) agreeing = k;
        report.agreeing_steps += agreeing;
        report.min_agreeing = std::min(report.min_agreeing, agreeing);
        const bool same = ended && k == episode.at("length").get<int>() && ending == episode.at("end");
        if (same) ++report.same_ending;
        report.divergences.push_back(gbrl::detail::concat(
            "seed ", episode.at("seed").get<int>(), " (", episode.at("policy").get<std::string>(), "): agrees for ",
            agreeing, " of ", steps.size(), " steps; recorded end ", episode.at("end").get<std::string>(), " at ",
            episode.at("length").get<int>(), ", replay ", ended ? ending : "still running", " at ", k));
        ++report.episodes;
    }
    return report;
}

template <class Env> void check_file(const json& file) {
    const std::string id(Env::k_id);
    CHECK(file.at("continuous").get<bool>() == Env::k_continuous);
    CHECK(file.at("max_episode_steps").get<gbrl::index_t>() == Env::k_max_episode_steps);

    // Mass properties: Box2D 2.3's, bit for bit (physics.hpp computes them as 2.3 does).
    {
        Env env;
        env.reset(0);
        const auto& properties = file.at("body_properties");
        for (int b = 0; b < 2; ++b) {
            const json& expected = properties.at(b == 0 ? "lander" : "leg");
            const b2Body& body = env.physics().body(b);
            INFO(id << " body " << b);
            CHECK(body.GetMass() == static_cast<float>(expected.at("mass").get<double>()));
            CHECK(body.GetInertia() == static_cast<float>(expected.at("inertia_about_origin").get<double>()));
            CHECK(body.GetLocalCenter().x == static_cast<float>(expected.at("local_center").at(0).get<double>()));
            CHECK(body.GetLocalCenter().y == static_cast<float>(expected.at("local_center").at(1).get<double>()));
            const auto& shape = static_cast<const b2PolygonShape&>(*body.GetFixtureList()->GetShape());
            REQUIRE(static_cast<std::size_t>(shape.m_count) == expected.at("vertices").size());
            for (int i = 0; i < shape.m_count; ++i) {
                CHECK(shape.m_vertices[i].x == static_cast<float>(expected.at("vertices").at(i).at(0).get<double>()));
                CHECK(shape.m_vertices[i].y == static_cast<float>(expected.at("vertices").at(i).at(1).get<double>()));
            }
        }
    }

    const rules_report rules = check_rules<Env>(file);
    const one_step_report one = check_one_steps<Env>(file);
    const episode_report episodes = check_episodes<Env>(file);
    const spread obs = spread_of(one.free.observation), body = spread_of(one.free.body),
                 reward = spread_of(one.free.reward);
    const spread limit_obs = spread_of(one.at_limit.observation), limit_body = spread_of(one.at_limit.body),
                 limit_reward = spread_of(one.at_limit.reward);

    std::printf("  %s\n", id.c_str());
    std::printf("    (a) rules: %d steps recomputed from their recorded states (observation, shaping, reward, "
                "termination, engine powers%s), %d not exact; max |shaping diff| %.3g, max |reward diff| %.3g; "
                "heuristic port %d steps, %d differ; Box2D's sleep rule %d steps, %d differ\n",
                rules.steps, Env::k_continuous ? ", clipping" : "", rules.mismatches, rules.max_shaping_diff,
                rules.max_reward_diff, rules.heuristic_steps, rules.heuristic_mismatches, rules.steps,
                rules.sleep_mismatches);
    std::printf("    (b) one step from a recorded in-flight state: %d steps; |obs diff| max %.3g p99 %.3g median %.3g; "
                "|body diff| max %.3g p99 %.3g median %.3g; |reward diff| max %.3g p99 %.3g median %.3g\n",
                one.free.steps(), obs.max, obs.p99, obs.median, body.max, body.p99, body.median, reward.max, reward.p99,
                reward.median);
    std::printf("        and %d in-flight steps with a recorded leg beyond its joint limit: |obs diff| max %.3g "
                "median %.3g; |body diff| max %.3g median %.3g; |reward diff| max %.3g median %.3g\n",
                one.at_limit.steps(), limit_obs.max, limit_obs.median, limit_body.max, limit_body.median,
                limit_reward.max, limit_reward.median);
    std::printf(
        "    (c) whole episodes: %d episodes, %d steps compared, %d agree within %.0e (at least %d per episode), "
        "%d end at the same step the same way; reset step |obs diff| max %.3g\n",
        episodes.episodes, episodes.steps, episodes.agreeing_steps, k_episode_agreement, episodes.min_agreeing,
        episodes.same_ending, episodes.max_reset_diff);
    for (const auto& line : episodes.divergences) std::printf("        %s\n", line.c_str());
    std::fflush(stdout);

    INFO(id << ": " << rules.first_mismatch);
    CHECK(rules.steps > 0);
    CHECK(rules.mismatches == 0);
    CHECK(rules.heuristic_steps > 0);
    CHECK(rules.heuristic_mismatches == 0);
    CHECK(rules.sleep_mismatches == 0);
    CHECK(one.free.steps() > 0);
    CHECK(obs.max <= k_flight_observation_tolerance);
    CHECK(body.max <= k_flight_body_tolerance);
    CHECK(reward.max <= k_flight_reward_tolerance);
    CHECK(one.at_limit.steps() > 0);
    CHECK(limit_obs.max <= k_limit_observation_tolerance);
    CHECK(limit_body.max <= k_limit_body_tolerance);
    CHECK(limit_reward.max <= k_limit_reward_tolerance);
    CHECK(episodes.episodes == static_cast<int>(file.at("episodes").size()));
    CHECK(episodes.max_reset_diff <= k_reset_observation_tolerance);
    CHECK(episodes.min_agreeing >= k_min_agreeing_steps);
}

/// Checks one reference file with the lander it names; false for another environment.
bool check_reference(const json& file) {
    const auto id = file.at("env").get<std::string>();
    if (id == gbrl::lunar_lander::k_id) {
        check_file<gbrl::lunar_lander>(file);
        return true;
    }
    if (id == gbrl::lunar_lander_continuous::k_id) {
        check_file<gbrl::lunar_lander_continuous>(file);
        return true;
    }
    return false;
}

// ------------------------------------------------------------------------------------------ helpers

/// Gymnasium's heuristic on time_limit<Env> over reset seeds first..first + n - 1.
struct heuristic_score {
    double mean = 0, sd = 0;
    int asleep = 0;
};
template <class Env> heuristic_score heuristic_returns(std::uint64_t first, int n) {
    std::vector<double> returns;
    heuristic_score out;
    for (int i = 0; i < n; ++i) {
        gbrl::time_limit<Env> env;
        auto obs = env.reset(first + static_cast<std::uint64_t>(i));
        double total = 0;
        for (;;) {
            typename Env::action_type action{};
            if constexpr (Env::k_continuous)
                action = gbrl::lunar::heuristic_continuous_action(obs);
            else
                action = gbrl::lunar::heuristic_action(obs);
            const auto result = env.step(action);
            total += result.reward;
            obs = result.observation;
            if (result.terminated || result.truncated) {
                if (result.reward == 100.0) ++out.asleep;
                break;
            }
        }
        returns.push_back(total);
    }
    for (const double r : returns) out.mean += r / n;
    for (const double r : returns) out.sd += (r - out.mean) * (r - out.mean) / n;
    out.sd = std::sqrt(out.sd);
    return out;
}

/// An action of a simple random policy (the generator given), for the state tests.
template <class Env> typename Env::action_type random_action(gbrl::rng& random) {
    if constexpr (Env::k_continuous)
        return {static_cast<float>(random.uniform() * 2.4 - 1.2), static_cast<float>(random.uniform() * 2.4 - 1.2)};
    else
        return static_cast<int>(random.below(4));
}

template <class Env>
bool same_result(const gbrl::step_result<typename Env::observation_type>& a,
                 const gbrl::step_result<typename Env::observation_type>& b) {
    return a.observation == b.observation && a.reward == b.reward && a.terminated == b.terminated &&
           a.truncated == b.truncated;
}

} // namespace

// ------------------------------------------------------------------------------------ reference data

TEST_CASE("lunar lander reproduces Gymnasium's recorded episodes in three layers", "[.][lunar_parity][rl][envs]") {
    const fs::path dir =
        gbrl_test::require_reference_folder("GBRL_LUNARLANDER_REFERENCE_DIR", "lunarlander", "lunar lander parity");
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir))
        if (entry.is_regular_file() && entry.path().extension() == ".json") files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    REQUIRE(!files.empty());
    std::cout << "lunar lander parity against " << dir.string() << " (Box2D 2.4 against Gymnasium's 2.3):\n";
    for (const auto& path : files) {
        INFO("file: " << path.filename().string());
        std::ifstream in(path);
        REQUIRE(in);
        const json file = json::parse(in);
        if (!check_reference(file)) FAIL_CHECK("not a lunar lander file: " << file.at("env").dump());
    }
}

// ------------------------------------------------------------------------------------------ behaviour

TEST_CASE("lunar lander: Gymnasium's heuristic lands both variants", "[rl][envs][lunar]") {
    // 100 episodes, reset seeds 0..99, as Gymnasium's own measurement, though our generator's numbers for
    // a seed are not numpy's, so the episodes are others of the same law. Gymnasium: 252.83 (sd 78.47)
    // discrete, 280.45 (sd 47.34) continuous. Measured here: 235.03 (sd 105.03, 92 asleep) and 283.31
    // (sd 15.79, 100 asleep); over seeds 100..1099, 241.06 and 281.75. Each mean must lie within two
    // standard errors of the difference below Gymnasium's (the discrete one: 226.6); the continuous one
    // must also reach 240.
    const auto discrete = heuristic_returns<gbrl::lunar_lander>(0, 100);
    const auto continuous = heuristic_returns<gbrl::lunar_lander_continuous>(0, 100);
    const auto floor = [](double gymnasium_mean, double gymnasium_sd, const heuristic_score& ours) {
        return gymnasium_mean - 2 * std::sqrt((gymnasium_sd * gymnasium_sd + ours.sd * ours.sd) / 100);
    };
    const double discrete_floor = floor(252.83, 78.47, discrete);
    const double continuous_floor = floor(280.45, 47.34, continuous);
    std::printf("lunar lander heuristic, seeds 0..99: LunarLander-v2 mean %.2f sd %.2f (%d asleep; floor %.1f), "
                "LunarLanderContinuous-v2 mean %.2f sd %.2f (%d asleep; floor %.1f)\n",
                discrete.mean, discrete.sd, discrete.asleep, discrete_floor, continuous.mean, continuous.sd,
                continuous.asleep, continuous_floor);
    CHECK(discrete.mean >= discrete_floor);
    CHECK(continuous.mean >= continuous_floor);
    CHECK(continuous.mean >= 240);
    CHECK(discrete.asleep >= 85);
    CHECK(continuous.asleep >= 95);
}

TEST_CASE("lunar lander refuses bad input with messages naming the problem", "[rl][envs][lunar][errors]") {
    gbrl::lunar_lander discrete;
    CHECK_THROWS_WITH(discrete.step(0), Catch::Contains("before reset"));
    discrete.reset(3);
    const auto before = discrete.state();
    CHECK_THROWS_AS(discrete.step(4), gbrl::value_error);
    CHECK_THROWS_WITH(discrete.step(4), Catch::Contains("LunarLander-v2: action 4 is outside the action space"));
    CHECK_THROWS_WITH(discrete.step(-1), Catch::Contains("action -1 is outside"));
    CHECK(discrete.state() == before); // a refused action changes nothing
    CHECK(discrete.steps() == 0);

    gbrl::lunar_lander_continuous continuous;
    continuous.reset(3);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    CHECK_THROWS_AS(continuous.step(std::array<float, 2>{nan, 0.0f}), gbrl::value_error);
    CHECK_THROWS_WITH(continuous.step(std::array<float, 2>{0.0f, nan}),
                      Catch::Contains("LunarLanderContinuous-v2: action component 1 is not finite"));
    CHECK_THROWS_WITH(continuous.step(std::array<float, 2>{std::numeric_limits<float>::infinity(), 0.0f}),
                      Catch::Contains("action component 0 is not finite"));
    const std::vector<float> three = {0.0f, 0.0f, 0.0f};
    CHECK_THROWS_WITH(continuous.step(three), Catch::Contains("an action has 2 components, got 3"));
    CHECK(continuous.steps() == 0);
    CHECK_NOTHROW(continuous.step(std::array<float, 2>{5.0f, -7.0f})); // outside the box is clipped
    CHECK(continuous.last_step().clipped_action == std::array<float, 2>{1.0f, -1.0f});

    // Given random numbers must be Gymnasium's ranges; a finished episode steps no more.
    CHECK_THROWS_WITH(discrete.step_with_draws(0, {1.5, 0.0}), Catch::Contains("dispersion number 0 is 1.5"));
    gbrl::lunar::height_draws bad_heights{};
    bad_heights[4] = -1;
    CHECK_THROWS_WITH(discrete.reset_with_draws(bad_heights, {0, 0}, {0, 0}), Catch::Contains("terrain height 4"));
    CHECK_THROWS_WITH(discrete.reset_with_draws({}, {2000, 0}, {0, 0}), Catch::Contains("initial force component 0"));
    gbrl::lunar::lander_state nan_state = discrete.state();
    nan_state.at.legs[1].vy = nan;
    CHECK_THROWS_AS(discrete.set_state(nan_state), gbrl::value_error);
    CHECK(discrete.state() == before);
    for (int k = 0; k < 2000; ++k)
        if (discrete.step(2).terminated) break; // the main engine alone flies off or crashes
    CHECK_THROWS_WITH(discrete.step(0), Catch::Contains("finished episode"));
}

TEMPLATE_TEST_CASE("lunar lander continues bit for bit from a copy and from a saved state", "[rl][envs][lunar][state]",
                   gbrl::lunar_lander, gbrl::lunar_lander_continuous) {
    gbrl::time_limit<TestType> env;
    gbrl::rng policy(11);
    env.reset(5);
    for (int k = 0; k < 40; ++k) REQUIRE_FALSE(env.step(random_action<TestType>(policy)).terminated);

    const json saved = env.save_state();
    const std::string text = saved.dump(); // through text, as a checkpoint stores it
    gbrl::time_limit<TestType> copy = env;
    gbrl::time_limit<TestType> loaded;
    loaded.load_state(json::parse(text));
    CHECK(loaded.state() == env.state());
    CHECK(loaded.elapsed_steps() == 40);
    CHECK(loaded.save_state() == saved);

    // Three continuations of the same actions, and further episodes from the same generator.
    gbrl::rng policy_copy = policy, policy_loaded = policy;
    int compared = 0;
    for (int episode = 0; episode < 3; ++episode) {
        for (;;) {
            const auto a = env.step(random_action<TestType>(policy));
            const auto b = copy.step(random_action<TestType>(policy_copy));
            const auto c = loaded.step(random_action<TestType>(policy_loaded));
            REQUIRE(same_result<TestType>(a, b));
            REQUIRE(same_result<TestType>(a, c));
            ++compared;
            if (a.terminated || a.truncated) break;
        }
        const auto a = env.reset();
        CHECK(copy.reset() == a);
        CHECK(loaded.reset() == a);
    }
    CHECK(compared > 40);
    CHECK(loaded.unwrapped().physics().all_bodies() == env.unwrapped().physics().all_bodies());
}

TEST_CASE("lunar lander saves given random numbers and set states too", "[rl][envs][lunar][state]") {
    // An episode from given numbers stores them; one from a set state replays from that state.
    gbrl::lunar_lander env;
    gbrl::lunar::height_draws heights{};
    for (std::size_t i = 0; i < heights.size(); ++i) heights[i] = 0.5 * static_cast<double>(i);
    env.reset_with_draws(heights, {300.0, -200.0}, {0.25, -0.5});
    for (int k = 0; k < 20; ++k) env.step_with_draws(k % 4, {0.1 * (k % 7) - 0.3, 0.9 - 0.1 * (k % 5)});
    for (int k = 0; k < 5; ++k) env.step(2); // drawn from the generator: the state holds the numbers anyway
    json saved = env.save_state();
    CHECK(saved.at("episode").contains("draws"));
    CHECK(saved.at("episode").at("draws").size() == 26);
    gbrl::lunar_lander loaded;
    loaded.load_state(json::parse(saved.dump()));
    CHECK(loaded.state() == env.state());
    for (int k = 0; k < 30; ++k) {
        const auto a = env.step(k % 4);
        REQUIRE(same_result<gbrl::lunar_lander>(a, loaded.step(k % 4)));
        if (a.terminated) break;
    }

    gbrl::lunar_lander from_state;
    from_state.reset(8);
    for (int k = 0; k < 30; ++k) from_state.step(k % 3);
    gbrl::lunar_lander other;
    const auto observation = other.set_state(from_state.state());
    CHECK(other.state() == from_state.state());
    CHECK(observation == gbrl::lunar::to_float_observation(gbrl::lunar::observation_of(
                             from_state.state().at.lander, from_state.state().ground_contact[0],
                             from_state.state().ground_contact[1])));
    for (int k = 0; k < 10; ++k) other.step(0);
    gbrl::lunar_lander other_loaded;
    other_loaded.load_state(other.save_state());
    CHECK(other_loaded.save_state().at("episode").at("origin") == "state");
    CHECK(other_loaded.state() == other.state());
    CHECK(same_result<gbrl::lunar_lander>(other.step(1), other_loaded.step(1)));

    // A state not started saves and loads as such.
    gbrl::lunar_lander fresh(42);
    gbrl::lunar_lander fresh_loaded;
    fresh_loaded.load_state(fresh.save_state());
    CHECK(fresh_loaded.reset() == fresh.reset());
}

TEST_CASE("lunar lander refuses damaged saved states and keeps its own", "[rl][envs][lunar][state]") {
    gbrl::lunar_lander env;
    env.reset(2);
    for (int k = 0; k < 12; ++k) env.step(k % 4);
    const json good = env.save_state();
    gbrl::lunar_lander target;
    target.reset(9);
    const auto kept = target.state();
    const auto refuses = [&](json bad, const std::string& text) {
        INFO(bad.dump().substr(0, 200));
        CHECK_THROWS_WITH(target.load_state(bad), Catch::Contains(text));
        CHECK(target.state() == kept);
    };
    json bad = good;
    bad["id"] = "LunarLanderContinuous-v2";
    refuses(bad, "the state is of \"LunarLanderContinuous-v2\"");
    bad = good;
    bad["format"] = "gbrl.minigrid_env";
    refuses(bad, "not a \"gbrl.lunar_lander\" state");
    bad = good;
    bad["episode"]["actions"][3] = 7;
    refuses(bad, "field \"actions\"[3] is 7");
    bad = good;
    bad["episode"]["actions"][3] = 1.5;
    refuses(bad, "\"actions\"[3]");
    bad = good;
    bad["episode"]["actions"].erase(bad["episode"]["actions"].size() - 1);
    refuses(bad, "is not where \"start_rng\"");
    bad = good;
    bad["episode"]["terrain"][2] = 100.0;
    refuses(bad, "field \"terrain\"[2]");
    bad = good;
    bad["episode"]["terrain"][2] = 1.0;
    refuses(bad, "is not what \"start_rng\" draws");
    bad = good;
    bad["rng"] = {0, 0, 0, 0};
    refuses(bad, "four zero words");
    bad = good;
    bad["episode"]["now"]["lander"][1] = 0.1; // a number no float holds exactly
    refuses(bad, "a 32-bit float holds exactly");
    bad = good;
    bad["episode"]["extra"] = 1;
    refuses(bad, "unknown member \"extra\"");
    bad = good;
    bad["phase"] = "paused";
    refuses(bad, "field \"phase\" is \"paused\"");
    bad = good;
    bad.erase("rng");
    refuses(bad, "has no \"rng\"");
    refuses(json::array(), "expected a JSON object");
}

TEST_CASE("lunar lander is registered with its names and limit", "[rl][envs][lunar][registry]") {
    const auto limit_of = [](std::string_view id) {
        return gbrl::visit_environment(id, []<class Env>(std::type_identity<Env>) { return Env::k_max_episode_steps; });
    };
    CHECK(limit_of("LunarLander-v2") == 1000);
    CHECK(limit_of("LunarLanderContinuous-v2") == 1000);
    const auto ids = gbrl::registered_environment_ids();
    CHECK(std::find(ids.begin(), ids.end(), "LunarLander-v2") != ids.end());
    CHECK(std::find(ids.begin(), ids.end(), "LunarLanderContinuous-v2") != ids.end());
    const bool visited =
        gbrl::visit_registered_environment("LunarLanderContinuous-v2", []<class Env>(const Env& prototype) {
            if constexpr (std::is_same_v<Env, gbrl::time_limit<gbrl::lunar_lander_continuous>>) {
                CHECK(prototype.max_episode_steps() == 1000);
                CHECK(gbrl::observation_names_of(prototype).size() == 8);
                CHECK(gbrl::action_names_of(prototype) == std::vector<std::string>{"main engine", "lateral engines"});
                return true;
            } else {
                return false;
            }
        });
    CHECK(visited);
    CHECK(gbrl::lunar_lander::action_names().size() == 4);
    CHECK(gbrl::lunar_lander::observation_space().size() == 8);
    CHECK(gbrl::lunar_lander_continuous::action_space().size() == 2);
    static_assert(gbrl::json_state_environment<gbrl::lunar_lander>);
    static_assert(gbrl::settable_environment<gbrl::lunar_lander_continuous>);
    static_assert(std::is_nothrow_move_constructible_v<gbrl::lunar_lander>);
}

TEST_CASE("lunar lander: a seed fixes the episode, and observations keep Gymnasium's rules",
          "[rl][envs][lunar][reset]") {
    gbrl::lunar_lander a, b;
    CHECK(a.reset(17) == b.reset(17));
    CHECK(a.terrain() == b.terrain());
    CHECK(a.reset(18) != b.reset(17));
    // Gymnasium's observation box is nominal: a strong upward push at reset lifts y past 1.5, in
    // Gymnasium too. What always holds: |x| < 1 while running, contacts 0 or 1, all finite.
    int steps = 0, broken = 0, outside_box = 0;
    const auto box = gbrl::lunar_lander::observation_space();
    for (std::uint64_t seed = 0; seed < 20; ++seed) {
        auto obs = a.reset(seed);
        for (const double h : a.terrain()) CHECK((h >= 0 && h < gbrl::lunar::k_h / 2));
        for (;;) {
            const auto r = a.step(gbrl::lunar::heuristic_action(obs));
            obs = r.observation;
            ++steps;
            bool fine =
                (r.terminated || std::abs(obs[0]) < 1) && (obs[6] == 0 || obs[6] == 1) && (obs[7] == 0 || obs[7] == 1);
            for (const float o : obs) fine = fine && std::isfinite(o);
            if (!fine) ++broken;
            if (!box.contains(obs)) ++outside_box;
            if (r.terminated || steps > 20000) break;
        }
    }
    CHECK(broken == 0);
    CHECK(outside_box < steps / 100); // measured: 11 of 5,350 (seed 2 rises to y = 1.509)
}

#endif // GBRL_HAS_BOX2D
