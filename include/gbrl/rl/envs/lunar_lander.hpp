#pragma once
// LunarLander-v2 and LunarLanderContinuous-v2 on Box2D 2.4. Needs Box2D: include this only in code
// that links it (CMake: target_link_libraries(<target> PRIVATE gbrl::box2d_envs), which also defines
// GBRL_HAS_BOX2D so that the registry knows both ids).

#include "gbrl/core/error.hpp"
#include "gbrl/core/rng.hpp"
#include "gbrl/io/detail/json_reading.hpp"
#include "gbrl/rl/envs/environment.hpp"
#include "gbrl/rl/envs/lunar_lander/heuristic.hpp"
#include "gbrl/rl/envs/lunar_lander/physics.hpp"
#include "gbrl/rl/envs/lunar_lander/rules.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace gbrl {

namespace lunar {

/// A lander episode's settable state (state_type): the terrain's 12 random heights, the bodies, the
/// contact flags and the previous step's shaping.
struct lander_state {
    height_draws terrain{};
    bodies at;
    std::array<bool, 2> ground_contact{};
    bool game_over = false;
    double prev_shaping = 0;

    friend bool operator==(const lander_state&, const lander_state&) = default;
};

/// What the last step (or the reset's step) used: the action after clipping and the engines' powers.
struct step_info {
    std::array<float, 2> clipped_action{};
    throttle power;
};

} // namespace lunar

/// Land a rocket on the helipad between the flags. Gymnasium 0.29.1's LunarLander-v2 (discrete actions)
/// and LunarLanderContinuous-v2 (Continuous = true) with default arguments (gravity -10, no wind), by
/// Oleg Klimov, on Box2D 2.4 (Gymnasium runs Box2D 2.3; docs/environments.md says what that changes).
///
/// - observation: [x, y] of the lander relative to the helipad (scaled by half the screen), [vx, vy]
///   scaled, the angle, the scaled angular velocity, and legs[0], legs[1] ground contact (1 or 0).
/// - actions: discrete 0 nothing, 1 left orientation engine, 2 main engine, 3 right orientation engine;
///   continuous [main, lateral] clipped to [-1, 1]: main > 0 fires the main engine at 50% to 100%,
///   |lateral| > 0.5 a side engine at 50% to 100%.
/// - reward: the change of the shaping (distance, speed, tilt, +10 per leg on the ground), less 0.3 per
///   frame of full main engine and 0.03 of side engine; terminated with -100 when the lander body
///   touches the ground or |x| >= 1 (out of view), with +100 when it comes to rest (Box2D puts it to
///   sleep).
/// - reset: 12 terrain heights uniform in [0, H/2), an initial force uniform in [-1000, 1000)^2, and one
///   physics step with no action, whose observation reset() returns; every step draws two
///   uniform(-1, 1) numbers for the engines' dispersion, fired or not. All drawn with gbrl::rng: seeds
///   give Gymnasium's law, not numpy's numbers. reset_with_draws() and step_with_draws() take given
///   numbers instead (the parity test replays Gymnasium's).
/// - registered limit: 1000 steps (time_limit).
///
/// Each episode has a new Box2D world. Copies and load_state() rebuild it by replaying the episode
/// from its start (its terrain, force and every action and random number are kept), so a copy or a
/// restored state continues bit for bit as the original in the same build; the cost is one physics
/// step per step of the episode so far.
template <bool Continuous> class basic_lunar_lander {
  public:
    static constexpr std::string_view k_id = Continuous ? "LunarLanderContinuous-v2" : "LunarLander-v2";
    static constexpr index_t k_max_episode_steps = 1000;
    static constexpr bool k_continuous = Continuous;

    using action_type = std::conditional_t<Continuous, std::array<float, 2>, int>;
    using observation_type = std::array<float, 8>;
    using state_type = lunar::lander_state;

    basic_lunar_lander() = default;
    /// Seeds the generator that reset() without a seed draws from (a default-made one has seed 0).
    explicit basic_lunar_lander(std::uint64_t seed) : random_(seed) {}

    basic_lunar_lander(const basic_lunar_lander& other)
        : random_(other.random_), phase_(other.phase_), origin_(other.origin_), log_(other.log_) {
        if (other.world_) replay();
    }
    basic_lunar_lander& operator=(const basic_lunar_lander& other) {
        if (this != &other) {
            basic_lunar_lander copy(other);
            *this = std::move(copy);
        }
        return *this;
    }
    basic_lunar_lander(basic_lunar_lander&&) noexcept = default;
    basic_lunar_lander& operator=(basic_lunar_lander&&) noexcept = default;
    ~basic_lunar_lander() = default;

    /// Names of the observation columns and actions. legs[0] is the leg on the +x (right) side.
    [[nodiscard]] static std::vector<std::string> observation_names() {
        return {"x position", "y position",       "x velocity",        "y velocity",
                "angle",      "angular velocity", "right leg contact", "left leg contact"};
    }
    [[nodiscard]] static std::vector<std::string> action_names() {
        if constexpr (Continuous)
            return {"main engine", "lateral engines"};
        else
            return {"do nothing", "fire left engine", "fire main engine", "fire right engine"};
    }
    [[nodiscard]] static auto action_space() {
        if constexpr (Continuous)
            return box_space{{-1.0, -1.0}, {1.0, 1.0}, {2}};
        else
            return discrete_space{4};
    }
    /// Gymnasium's bounds (float32): position 1.5, velocity 5, angle pi, angular velocity 5, contacts [0, 1].
    [[nodiscard]] static box_space observation_space() {
        const double pi = static_cast<float>(3.14159265358979323846);
        return {{-1.5, -1.5, -5.0, -5.0, -pi, -5.0, -0.0, -0.0}, {1.5, 1.5, 5.0, 5.0, pi, 5.0, 1.0, 1.0}, {8}};
    }

    observation_type reset(std::uint64_t seed) {
        random_.reseed(seed);
        return reset();
    }
    /// A new episode from the generator: the terrain, the initial force, the reset's step.
    observation_type reset() {
        const auto start = words_of(random_);
        lunar::height_draws heights{};
        for (auto& h : heights) h = detail::uniform(random_, 0, lunar::k_h / 2);
        std::array<double, 2> force{};
        for (auto& f : force) f = detail::uniform(random_, -lunar::k_initial_random, lunar::k_initial_random);
        return start_from_reset(heights, force, draw_dispersion(), start, true);
    }
    /// A new episode from given random numbers instead of the generator's: the 12 terrain heights (each
    /// in [0, H/2]), the initial force and the reset step's two dispersion numbers (each in [-1, 1]).
    observation_type reset_with_draws(const lunar::height_draws& heights, const std::array<double, 2>& force,
                                      const std::array<double, 2>& uniform) {
        check_heights(heights);
        for (std::size_t i = 0; i < 2; ++i)
            detail::require(std::isfinite(force[i]) && std::fabs(force[i]) <= lunar::k_initial_random, k_id,
                            ": initial force component ", i, " is ", force[i], ", outside [-1000, 1000]");
        check_uniform(uniform);
        return start_from_reset(heights, force, uniform, words_of(random_), false);
    }

    /// Starts an episode from a state: a new world with the terrain and the bodies where the state puts
    /// them, the flags and the shaping as given. Box2D's solver memory (warm-starting impulses, sleep
    /// timers) starts empty, so the next steps are close to, not identical with, those of the episode
    /// the state was taken from; a leg touching the ground gets its contact begun again in the next step.
    observation_type set_state(const state_type& state) {
        check_heights(state.terrain);
        for (const lunar::body_state* body : {&state.at.lander, &state.at.legs[0], &state.at.legs[1]})
            for (const float v : body->values())
                detail::require(std::isfinite(v), k_id, ": a body state component is not finite (", v, ")");
        detail::require(std::isfinite(state.prev_shaping), k_id, ": prev_shaping is not finite");
        origin origin_state;
        origin_state.from_reset = false;
        origin_state.terrain = state.terrain;
        origin_state.state = state;
        origin_state.start = words_of(random_);
        origin_state.all_drawn = true;
        origin_ = origin_state;
        log_.clear();
        replay();
        phase_ = detail::episode_phase::running;
        return current_observation();
    }
    /// The current state (a default state before the first episode).
    [[nodiscard]] state_type state() const {
        if (!world_) return {};
        return {origin_.terrain,
                world_->all_bodies(),
                {world_->ground_contact(0), world_->ground_contact(1)},
                world_->game_over(),
                prev_shaping_};
    }

    step_result<observation_type> step(const action_type& action) requires(!Continuous) {
        detail::require_running(phase_, k_id);
        detail::check_action(action_space(), action, k_id);
        return logged_step({static_cast<float>(action), 0.0f}, draw_dispersion(), true);
    }
    step_result<observation_type> step(std::span<const float> action) requires Continuous {
        detail::require_running(phase_, k_id);
        detail::check_action(action_space(), action, k_id);
        return logged_step({action[0], action[1]}, draw_dispersion(), true);
    }
    /// A step with the two dispersion numbers given (each in [-1, 1]) instead of drawn.
    step_result<observation_type> step_with_draws(const action_type& action, const std::array<double, 2>& uniform) {
        detail::require_running(phase_, k_id);
        check_uniform(uniform);
        if constexpr (Continuous) {
            detail::check_action(action_space(), action, k_id);
            return logged_step({action[0], action[1]}, uniform, false);
        } else {
            detail::check_action(action_space(), action, k_id);
            return logged_step({static_cast<float>(action), 0.0f}, uniform, false);
        }
    }

    /// The Box2D world of the current episode (for tests and drawings); value_error before the first.
    [[nodiscard]] const lunar::world& physics() const {
        detail::require(world_ != nullptr, k_id, ": no episode yet (call reset())");
        return *world_;
    }
    /// What the last step, or the reset's step, used.
    [[nodiscard]] const lunar::step_info& last_step() const { return last_; }
    /// Steps taken in the current episode (the reset's own step not counted).
    [[nodiscard]] index_t steps() const { return static_cast<index_t>(log_.size()); }
    /// The current episode's terrain heights (the 12 draws).
    [[nodiscard]] const lunar::height_draws& terrain() const { return origin_.terrain; }

    /// Everything needed to continue exactly: the generator's words, the episode's start (terrain and
    /// initial force, or the state it was set to) and its actions with the random numbers they drew
    /// (as the generator's words at the episode's start where the generator drew them all), and, for
    /// reading and for another build, the bodies and flags now. Portable JSON.
    [[nodiscard]] nlohmann::json save_state() const {
        nlohmann::json out = {{"format", std::string(k_format)},
                              {"version", 1},
                              {"id", std::string(k_id)},
                              {"phase", phase_text(phase_)},
                              {"rng", words_json(words_of(random_))}};
        if (!world_) {
            out["episode"] = nullptr;
            return out;
        }
        nlohmann::json episode;
        episode["origin"] = origin_.from_reset ? "reset" : "state";
        episode["terrain"] = origin_.terrain;
        if (origin_.from_reset)
            episode["initial_force"] = origin_.force;
        else
            episode["state"] = state_json(origin_.state);
        nlohmann::json actions = nlohmann::json::array();
        for (const logged& step : log_) {
            if constexpr (Continuous)
                actions.push_back({step.action[0], step.action[1]});
            else
                actions.push_back(static_cast<int>(step.action[0]));
        }
        episode["actions"] = std::move(actions);
        if (origin_.all_drawn) {
            episode["start_rng"] = words_json(origin_.start);
        } else {
            nlohmann::json draws = nlohmann::json::array();
            if (origin_.from_reset) draws.push_back(origin_.reset_uniform);
            for (const logged& step : log_) draws.push_back(step.uniform);
            episode["draws"] = std::move(draws);
        }
        episode["now"] = state_json(state());
        out["episode"] = std::move(episode);
        return out;
    }

    /// Loads what save_state() wrote, for the same id, replaying the episode. Where this build's replay
    /// ends elsewhere than the saved bodies (another compiler or Box2D build), the saved bodies and flags
    /// are put in place and the continuation is close rather than identical. Damaged input throws
    /// gbrl::value_error naming the field, and leaves the environment as it was.
    void load_state(const nlohmann::json& saved) {
        const reader in{detail::concat(k_id, ": load_state")};
        try {
            in.check(saved.is_object(), "expected a JSON object");
            in.members(saved, "(the saved state)", {"format", "version", "id", "phase", "rng", "episode"});
            const auto format = in.template read<std::string>(saved, "format");
            in.check(format == k_format, "not a \"", k_format, "\" state (format \"", format, "\")");
            const auto version = in.template read<int>(saved, "version");
            in.check(version == 1, "unsupported version ", version);
            const auto id = in.template read<std::string>(saved, "id");
            in.check(id == k_id, "the state is of \"", id, "\"");
            const auto phase = read_phase(in, saved);
            const auto words = in.words(saved.at("rng"), "rng");

            basic_lunar_lander loaded;
            loaded.random_ = words.generator();
            loaded.phase_ = phase;
            const nlohmann::json& episode = saved.at("episode");
            if (episode.is_null()) {
                in.check(phase == detail::episode_phase::not_started, "a ", phase_text(phase),
                         " episode without \"episode\"");
            } else {
                in.check(phase != detail::episode_phase::not_started, "an episode in a not_started state");
                loaded.load_episode(in, episode, words);
            }
            *this = std::move(loaded);
        } catch (const nlohmann::json::exception& bad) {
            throw value_error(detail::concat(in.who, ": ", bad.what()));
        }
    }

  private:
    static constexpr std::string_view k_format = "gbrl.lunar_lander";

    /// The generator's four words.
    struct words4 {
        std::array<std::uint64_t, 4> w{};
        friend bool operator==(const words4&, const words4&) = default;
        /// A generator in this state.
        [[nodiscard]] rng generator() const {
            const std::uint64_t raw[4] = {w[0], w[1], w[2], w[3]};
            rng out;
            out.set_state(raw);
            return out;
        }
    };

    /// How the episode started: from reset (terrain, force, the reset step's numbers) or a set state.
    struct origin {
        bool from_reset = true;
        lunar::height_draws terrain{};
        std::array<double, 2> force{};
        std::array<double, 2> reset_uniform{};
        lunar::lander_state state;
        /// The generator's words when the episode started, and whether every number since came from it.
        words4 start;
        bool all_drawn = true;
    };
    /// One step of the episode: the action as given (discrete: [action, 0]) and its two numbers.
    struct logged {
        std::array<float, 2> action{};
        std::array<double, 2> uniform{};
    };

    static words4 words_of(const rng& random) {
        words4 out;
        for (int i = 0; i < 4; ++i) out.w[static_cast<std::size_t>(i)] = random.state()[i];
        return out;
    }
    static nlohmann::json words_json(const words4& words) {
        return nlohmann::json::array({words.w[0], words.w[1], words.w[2], words.w[3]});
    }

    std::array<double, 2> draw_dispersion() {
        const double u0 = detail::uniform(random_, -1.0, 1.0);
        const double u1 = detail::uniform(random_, -1.0, 1.0);
        return {u0, u1};
    }

    static void check_heights(const lunar::height_draws& heights) {
        for (std::size_t i = 0; i < heights.size(); ++i)
            detail::require(std::isfinite(heights[i]) && heights[i] >= 0 && heights[i] <= lunar::k_h / 2, k_id,
                            ": terrain height ", i, " is ", heights[i], ", outside [0, H/2]");
    }
    static void check_uniform(const std::array<double, 2>& uniform) {
        for (std::size_t i = 0; i < 2; ++i)
            detail::require(std::isfinite(uniform[i]) && std::fabs(uniform[i]) <= 1.0, k_id, ": dispersion number ", i,
                            " is ", uniform[i], ", outside [-1, 1]");
    }

    observation_type start_from_reset(const lunar::height_draws& heights, const std::array<double, 2>& force,
                                      const std::array<double, 2>& uniform, const words4& start, bool drawn) {
        origin reset_origin;
        reset_origin.from_reset = true;
        reset_origin.terrain = heights;
        reset_origin.force = force;
        reset_origin.reset_uniform = uniform;
        reset_origin.start = start;
        reset_origin.all_drawn = drawn;
        origin_ = reset_origin;
        log_.clear();
        replay();
        phase_ = detail::episode_phase::running;
        return current_observation();
    }

    /// A new world for the episode's start, then every logged step again.
    void replay() {
        world_ = std::make_unique<lunar::world>(lunar::smoothed_heights(origin_.terrain),
                                                origin_.from_reset ? lunar::created_bodies() : origin_.state.at,
                                                origin_.from_reset ? std::optional(origin_.force) : std::nullopt);
        if (origin_.from_reset) {
            has_prev_shaping_ = false;
            advance({0.0f, 0.0f}, origin_.reset_uniform); // Gymnasium's reset ends with step(0)
        } else {
            world_->set_flags(origin_.state.game_over, origin_.state.ground_contact[0],
                              origin_.state.ground_contact[1]);
            prev_shaping_ = origin_.state.prev_shaping;
            has_prev_shaping_ = true;
            last_ = {};
        }
        for (const logged& step : log_) advance(step.action, step.uniform);
    }

    step_result<observation_type> logged_step(const std::array<float, 2>& action, const std::array<double, 2>& uniform,
                                              bool drawn) {
        log_.push_back({action, uniform});
        origin_.all_drawn = origin_.all_drawn && drawn;
        auto result = advance(action, uniform);
        if (result.terminated) phase_ = detail::episode_phase::finished;
        return result;
    }

    /// One step of Gymnasium's step(): the engines from the state before, Box2D's step, the observation,
    /// the shaping and the reward.
    step_result<observation_type> advance(const std::array<float, 2>& action, const std::array<double, 2>& uniform) {
        lunar::step_info info;
        if constexpr (Continuous) {
            info.clipped_action = lunar::clipped_action(action[0], action[1]);
            info.power = lunar::throttle_of_continuous(info.clipped_action[0], info.clipped_action[1]);
        } else {
            info.clipped_action = action;
            info.power = lunar::throttle_of_discrete(static_cast<int>(action[0]));
        }
        const lunar::body_state before = world_->lander();
        const lunar::engine_impulses push = lunar::impulses_of(before.x, before.y, before.angle, info.power, uniform);
        if (push.main) world_->apply(push.main_impulse);
        if (push.side) world_->apply(push.side_impulse);
        world_->step();

        const auto s = lunar::observation_of(world_->lander(), world_->ground_contact(0), world_->ground_contact(1));
        const double shaping = lunar::shaping_of(s);
        const auto outcome = lunar::reward_of(shaping, has_prev_shaping_ ? &prev_shaping_ : nullptr, info.power, s[0],
                                              world_->game_over(), world_->awake());
        prev_shaping_ = shaping;
        has_prev_shaping_ = true;
        last_ = info;
        return {lunar::to_float_observation(s), outcome.reward, outcome.terminated, false};
    }

    [[nodiscard]] observation_type current_observation() const {
        return lunar::to_float_observation(
            lunar::observation_of(world_->lander(), world_->ground_contact(0), world_->ground_contact(1)));
    }

    // ------------------------------------------------------------------------------------- JSON

    static const char* phase_text(detail::episode_phase phase) {
        switch (phase) {
        case detail::episode_phase::not_started:
            return "not_started";
        case detail::episode_phase::running:
            return "running";
        default:
            return "finished";
        }
    }

    static nlohmann::json body_json(const lunar::body_state& body) {
        const auto v = body.values();
        return nlohmann::json::array({v[0], v[1], v[2], v[3], v[4], v[5]});
    }
    static nlohmann::json state_json(const lunar::lander_state& state) {
        return {{"lander", body_json(state.at.lander)},
                {"legs", {body_json(state.at.legs[0]), body_json(state.at.legs[1])}},
                {"ground_contact", {state.ground_contact[0], state.ground_contact[1]}},
                {"game_over", state.game_over},
                {"prev_shaping", state.prev_shaping}};
    }

    /// Strict reading with messages that start with "<id>: load_state: " and name the field.
    struct reader {
        std::string who;

        template <class... Parts> void check(bool condition, Parts&&... parts) const {
            if (!condition) throw value_error(detail::concat(who, ": ", std::forward<Parts>(parts)...));
        }
        void members(const nlohmann::json& object, const char* name, std::initializer_list<const char*> names) const {
            check(object.is_object(), "field \"", name, "\" is not an object");
            for (const char* member : names)
                check(object.contains(member), "field \"", name, "\" has no \"", member, "\"");
            for (const auto& item : object.items()) {
                bool known = false;
                for (const char* member : names) known = known || item.key() == member;
                check(known, "field \"", name, "\" has an unknown member \"", item.key(), "\"");
            }
        }
        template <class T> T value(const nlohmann::json& v, std::string_view name, std::int64_t index = -1) const {
            try {
                return detail::read_value<T>(v, name, index);
            } catch (const model_file_error& bad) {
                throw value_error(detail::concat(who, ": ", bad.what()));
            }
        }
        template <class T> T read(const nlohmann::json& object, const char* name) const {
            check(object.contains(name), "missing field \"", name, "\"");
            return value<T>(object.at(name), name);
        }
        template <class T, std::size_t N> std::array<T, N> array(const nlohmann::json& v, const char* name) const {
            check(v.is_array() && v.size() == N, "field \"", name, "\" must hold ", N, " values");
            std::array<T, N> out{};
            for (std::size_t i = 0; i < N; ++i) out[i] = value<T>(v[i], name, static_cast<std::int64_t>(i));
            return out;
        }
        template <std::size_t N> std::array<double, N> finite(const nlohmann::json& v, const char* name) const {
            auto out = array<double, N>(v, name);
            for (std::size_t i = 0; i < N; ++i)
                check(std::isfinite(out[i]), "field \"", name, "\"[", i, "] is not finite");
            return out;
        }
        words4 words(const nlohmann::json& v, const char* name) const {
            words4 out;
            out.w = array<std::uint64_t, 4>(v, name);
            check(out.w[0] != 0 || out.w[1] != 0 || out.w[2] != 0 || out.w[3] != 0, "field \"", name,
                  "\" holds four zero words, which is no state of the generator");
            return out;
        }
        lunar::body_state body(const nlohmann::json& v, const char* name) const {
            const auto values = array<float, 6>(v, name);
            for (std::size_t i = 0; i < 6; ++i)
                check(std::isfinite(values[i]), "field \"", name, "\"[", i, "] is not finite");
            return lunar::body_state::of(values);
        }
        lunar::lander_state state(const nlohmann::json& v, const char* name, const lunar::height_draws& terrain) const {
            members(v, name, {"lander", "legs", "ground_contact", "game_over", "prev_shaping"});
            lunar::lander_state out;
            out.terrain = terrain;
            out.at.lander = body(v.at("lander"), "lander");
            const auto& legs = v.at("legs");
            check(legs.is_array() && legs.size() == 2, "field \"legs\" must hold 2 bodies");
            out.at.legs = {body(legs[0], "legs"), body(legs[1], "legs")};
            out.ground_contact = array<bool, 2>(v.at("ground_contact"), "ground_contact");
            out.game_over = read<bool>(v, "game_over");
            out.prev_shaping = read<double>(v, "prev_shaping");
            check(std::isfinite(out.prev_shaping), "field \"prev_shaping\" is not finite");
            return out;
        }
    };

    static detail::episode_phase read_phase(const reader& in, const nlohmann::json& saved) {
        const auto text = in.template read<std::string>(saved, "phase");
        if (text == "not_started") return detail::episode_phase::not_started;
        if (text == "running") return detail::episode_phase::running;
        in.check(text == "finished", "field \"phase\" is \"", text,
                 "\", not \"not_started\", \"running\" or \"finished\"");
        return detail::episode_phase::finished;
    }

    /// Reads the saved episode into this (a fresh environment whose generator holds the saved words),
    /// replays it and checks it against what was saved.
    void load_episode(const reader& in, const nlohmann::json& episode, const words4& words) {
        in.check(episode.is_object(), "field \"episode\" is not an object");
        const auto origin_text = in.template read<std::string>(episode, "origin");
        in.check(origin_text == "reset" || origin_text == "state", "field \"origin\" is \"", origin_text,
                 "\", not \"reset\" or \"state\"");
        const bool from_reset = origin_text == "reset";
        const bool drawn = episode.contains("start_rng");
        in.members(episode, "episode",
                   {"origin", "terrain", from_reset ? "initial_force" : "state", drawn ? "start_rng" : "draws",
                    "actions", "now"});
        origin start;
        start.from_reset = from_reset;
        start.terrain = in.template finite<lunar::k_chunks + 1>(episode.at("terrain"), "terrain");
        for (std::size_t i = 0; i < start.terrain.size(); ++i)
            in.check(start.terrain[i] >= 0 && start.terrain[i] <= lunar::k_h / 2, "field \"terrain\"[", i, "] is ",
                     start.terrain[i], ", outside [0, H/2]");
        if (from_reset) {
            start.force = in.template finite<2>(episode.at("initial_force"), "initial_force");
            for (std::size_t i = 0; i < 2; ++i)
                in.check(std::fabs(start.force[i]) <= lunar::k_initial_random, "field \"initial_force\"[", i,
                         "] is outside [-1000, 1000]");
        } else {
            start.state = in.state(episode.at("state"), "state", start.terrain);
        }

        const nlohmann::json& actions = episode.at("actions");
        in.check(actions.is_array(), "field \"actions\" is not an array");
        std::vector<logged> steps(actions.size());
        for (std::size_t k = 0; k < steps.size(); ++k) {
            if constexpr (Continuous) {
                steps[k].action = in.template array<float, 2>(actions[k], "actions");
                for (const float a : steps[k].action)
                    in.check(std::isfinite(a), "field \"actions\"[", k, "] is not finite");
            } else {
                const int a = in.template value<int>(actions[k], "actions", static_cast<std::int64_t>(k));
                in.check(a >= 0 && a < 4, "field \"actions\"[", k, "] is ", a, ", outside {0, ..., 3}");
                steps[k].action = {static_cast<float>(a), 0.0f};
            }
        }

        if (drawn) {
            // Draw the numbers again from the generator's words at the episode's start.
            start.start = in.words(episode.at("start_rng"), "start_rng");
            start.all_drawn = true;
            rng again = start.start.generator();
            if (from_reset) {
                for (std::size_t i = 0; i < start.terrain.size(); ++i)
                    in.check(detail::uniform(again, 0, lunar::k_h / 2) == start.terrain[i], "field \"terrain\"[", i,
                             "] is not what \"start_rng\" draws");
                for (std::size_t i = 0; i < 2; ++i)
                    in.check(detail::uniform(again, -lunar::k_initial_random, lunar::k_initial_random) ==
                                 start.force[i],
                             "field \"initial_force\"[", i, "] is not what \"start_rng\" draws");
                start.reset_uniform[0] = detail::uniform(again, -1.0, 1.0);
                start.reset_uniform[1] = detail::uniform(again, -1.0, 1.0);
            }
            for (logged& step : steps) {
                step.uniform[0] = detail::uniform(again, -1.0, 1.0);
                step.uniform[1] = detail::uniform(again, -1.0, 1.0);
            }
            in.check(words_of(again) == words, "field \"rng\" is not where \"start_rng\" and ", steps.size(),
                     " steps leave the generator");
        } else {
            start.all_drawn = false;
            start.start = words;
            const nlohmann::json& draws = episode.at("draws");
            const std::size_t expected = steps.size() + (from_reset ? 1 : 0);
            in.check(draws.is_array() && draws.size() == expected, "field \"draws\" must hold ", expected,
                     " pairs (the reset's step and each step)");
            const auto pair = [&](std::size_t k) {
                const auto u = in.template finite<2>(draws[k], "draws");
                in.check(std::fabs(u[0]) <= 1.0 && std::fabs(u[1]) <= 1.0, "field \"draws\"[", k,
                         "] holds a number outside [-1, 1]");
                return u;
            };
            std::size_t k = 0;
            if (from_reset) start.reset_uniform = pair(k++);
            for (logged& step : steps) step.uniform = pair(k++);
        }

        const lunar::lander_state now = in.state(episode.at("now"), "now", start.terrain);
        origin_ = start;
        log_ = std::move(steps);
        replay();
        if (state() != now) {
            // Another build's replay: put the saved bodies and flags in place.
            world_->place(now.at);
            world_->set_flags(now.game_over, now.ground_contact[0], now.ground_contact[1]);
            prev_shaping_ = now.prev_shaping;
        }
    }

    rng random_;
    detail::episode_phase phase_ = detail::episode_phase::not_started;
    origin origin_;
    std::vector<logged> log_;
    std::unique_ptr<lunar::world> world_;
    double prev_shaping_ = 0;
    bool has_prev_shaping_ = false;
    lunar::step_info last_;
};

/// LunarLander-v2: four discrete actions.
using lunar_lander = basic_lunar_lander<false>;
/// LunarLanderContinuous-v2: [main, lateral] in [-1, 1].
using lunar_lander_continuous = basic_lunar_lander<true>;

} // namespace gbrl
