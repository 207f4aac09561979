#pragma once
// gbrl::minigrid_env: the registered MiniGrid tasks of Minigrid 2.3.1 behind one environment type, the
// task chosen at run time by its id, so that a trainer compiles one environment for all of them.
//
//     gbrl::minigrid_env env("MiniGrid-DoorKey-5x5-v0", 7);
//     auto obs = env.reset();          // obs.codes: 49 view cells, the direction, the mission
//     auto r = env.step(2);            // forward
//     env.categorical_space().columns[50].vocabulary[obs.codes[50]]   // the mission string
//
// Steps follow MiniGridEnv.step and the tasks' overrides exactly (checked against recorded episodes by
// tests/rl/envs/minigrid_parity_test.cpp); layouts are drawn with gbrl::rng following each task's
// _gen_grid, so seeds give Minigrid's layout law, not the layouts numpy would draw.

#include "gbrl/core/error.hpp"
#include "gbrl/core/rng.hpp"
#include "gbrl/rl/envs/env_state.hpp"
#include "gbrl/rl/envs/environment.hpp"
#include "gbrl/rl/envs/minigrid/generate.hpp"
#include "gbrl/rl/envs/minigrid/grid.hpp"
#include "gbrl/rl/envs/minigrid/rules.hpp"
#include "gbrl/rl/envs/minigrid/state.hpp"
#include "gbrl/rl/envs/minigrid/tasks.hpp"
#include "gbrl/rl/envs/minigrid/view.hpp"
#include "gbrl/rl/envs/minigrid/vocabulary.hpp"
#include "gbrl/rl/envs/minigrid/world_object.hpp"
#include "gbrl/rl/envs/observation.hpp"
#include "gbrl/rl/envs/spaces.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace gbrl {

/// A MiniGrid task (Minigrid 2.3.1) with GBRL's categorical observation.
///
/// - observation: 51 codes, no numeric columns. Code i * 7 + j is view cell image[i][j] ("object,color,
///   state" in categorical_space()'s cell vocabulary, code = (object * 6 + color) * 3 + state), code 49
///   the direction (0 right, 1 down, 2 left, 3 up), code 50 the mission in the task's mission vocabulary.
/// - actions: 0 left, 1 right, 2 forward, 3 pickup, 4 drop, 5 toggle, 6 done.
/// - reward 1 - 0.9 * step_count / max_steps on success, else 0; truncated at Minigrid's own max_steps
///   (inside step, as Minigrid does; no time_limit wrapper is needed).
/// - copying allocates nothing: the state is a fixed-size grid, the task is a pointer to a static table.
class minigrid_env {
  public:
    /// The family name; id() is the registered id of this instance.
    static constexpr std::string_view k_id = "MiniGrid";
    static constexpr index_t k_n_actions = minigrid::k_actions;
    using observation_type = mixed_observation<0, minigrid::k_features>;
    using action_type = int;
    using state_type = minigrid_state;

    /// A task by its registered id ("MiniGrid-DoorKey-5x5-v0"); value_error listing the known ids for
    /// another. `seed` seeds the generator that reset() without a seed draws from.
    explicit minigrid_env(std::string_view id, std::uint64_t seed = 0)
        : task_(&minigrid::find_task(id)), random_(seed) {}

    /// Every registered id.
    [[nodiscard]] static const std::array<std::string_view, minigrid::k_tasks.size()>& ids() {
        static constexpr auto all = [] {
            std::array<std::string_view, minigrid::k_tasks.size()> out{};
            for (std::size_t i = 0; i < out.size(); ++i) out[i] = minigrid::k_tasks[i].id;
            return out;
        }();
        return all;
    }

    [[nodiscard]] std::string_view id() const { return task_->id; }
    [[nodiscard]] const minigrid::task_spec& task() const { return *task_; }

    [[nodiscard]] static discrete_space action_space() { return {k_n_actions}; }
    /// Minigrid's action names.
    [[nodiscard]] static std::vector<std::string> action_names() {
        return {"left", "right", "forward", "pickup", "drop", "toggle", "done"};
    }
    [[nodiscard]] static box_space observation_space() { return {{}, {}, {0}}; }
    /// The 51 closed columns and their vocabularies, shared by every environment of the task's family.
    [[nodiscard]] const gbrl::categorical_space& categorical_space() const {
        return minigrid::family_categorical_space(task_->family);
    }

    observation_type reset(std::uint64_t seed) {
        random_.reseed(seed);
        return reset();
    }
    observation_type reset() {
        world_ = minigrid::generate(*task_, random_);
        phase_ = detail::episode_phase::running;
        return observe();
    }

    step_result<observation_type> step(action_type action) {
        detail::require_running(phase_, id());
        detail::check_action(action_space(), action, id());
        const minigrid::step_outcome out =
            minigrid::task_step(world_, task_->family, static_cast<minigrid::action>(action));
        if (out.terminated || out.truncated) phase_ = detail::episode_phase::finished;
        return {observe(), out.reward, out.terminated, out.truncated};
    }

    /// Starts an episode from a given state (a reference file's initial_state, see
    /// minigrid_state_from_json); value_error when it does not fit the task.
    observation_type set_state(const minigrid_state& state) {
        world_ = checked_world(state);
        phase_ = detail::episode_phase::running;
        return observe();
    }
    [[nodiscard]] minigrid_state state() const {
        const auto& missions = categorical_space().columns[minigrid::k_mission_feature].vocabulary;
        return {world_.cells,
                world_.agent_pos,
                world_.agent_dir,
                world_.carrying,
                missions[static_cast<std::size_t>(world_.mission)],
                world_.max_steps,
                world_.step_count,
                world_.task};
    }
    [[nodiscard]] const minigrid::world& world() const { return world_; }

    /// The current view as Minigrid's obs["image"] (7 x 7 x (object, color, state)).
    [[nodiscard]] minigrid::view_image image() const {
        std::array<std::int32_t, minigrid::k_view_cells> codes{};
        minigrid::observe_view(world_.cells, world_.agent_pos, world_.agent_dir, world_.carrying,
                               task_->see_through_walls, codes.data());
        return minigrid::image_of(codes.data());
    }
    /// What the agent carries (an empty object for nothing).
    [[nodiscard]] const minigrid::world_object& carrying() const { return world_.carrying; }
    [[nodiscard]] const std::string& mission() const {
        return categorical_space()
            .columns[minigrid::k_mission_feature]
            .vocabulary[static_cast<std::size_t>(world_.mission)];
    }

    /// The 51 strings of an observation's codes (GBRL's categorical observation); value_error on a code
    /// outside its vocabulary.
    [[nodiscard]] std::array<std::string, minigrid::k_features> decode(const observation_type& observation) const {
        const auto& columns = categorical_space().columns;
        std::array<std::string, minigrid::k_features> out;
        for (std::size_t c = 0; c < out.size(); ++c) {
            const auto code = observation.codes[c];
            detail::require(code >= 0 && static_cast<std::size_t>(code) < columns[c].vocabulary.size(), id(), ": code ",
                            code, " of column \"", columns[c].name, "\" is outside its vocabulary");
            out[c] = columns[c].vocabulary[static_cast<std::size_t>(code)];
        }
        return out;
    }

    /// Everything needed to continue exactly where this environment is: the episode, its phase and the
    /// generator's words (portable JSON, for checkpoints): {"format": "gbrl.minigrid_env", "version": 1,
    /// "id", "phase", "rng": four words, "state": minigrid_state_to_json() (null before the first
    /// episode)}.
    [[nodiscard]] nlohmann::json save_state() const {
        nlohmann::json out = env_state_header(k_format, 1, id());
        out["phase"] = detail::phase_name(phase_);
        out["rng"] = rng_state_json(random_);
        out["state"] = phase_ == detail::episode_phase::not_started ? nlohmann::json()
                                                                    : minigrid_state_to_json(state(), task_->family);
        return out;
    }

    /// Loads what save_state() wrote, for the same id; value_error naming the problem on damaged input
    /// (nothing changes then).
    void load_state(const nlohmann::json& saved) {
        const env_state_reader in(saved, id(), k_format, 1, {"phase", "rng", "state"});
        const detail::episode_phase phase = in.read_phase("phase");
        const rng random = in.read_rng("rng");
        minigrid::world loaded{};
        if (phase == detail::episode_phase::not_started) {
            in.require(in.at("state").is_null(), "state", "holds ", detail::shown_value(in.at("state")),
                       ", but an environment that has not started holds none (null)");
        } else {
            try {
                loaded = checked_world(minigrid_state_from_json(in.at("state"), task_->family));
            } catch (const value_error& bad) {
                in.fail("field \"state\": ", bad.what());
            }
            in.require(phase == detail::episode_phase::finished || loaded.step_count < loaded.max_steps, "state",
                       "is a running episode at step ", loaded.step_count, " of ", loaded.max_steps);
        }
        world_ = loaded;
        phase_ = phase;
        random_ = random;
    }

  private:
    static constexpr std::string_view k_format = "gbrl.minigrid_env";

    observation_type observe() const {
        observation_type out;
        minigrid::observe_view(world_.cells, world_.agent_pos, world_.agent_dir, world_.carrying,
                               task_->see_through_walls, out.codes.data());
        out.codes[minigrid::k_direction_feature] = world_.agent_dir;
        out.codes[minigrid::k_mission_feature] = world_.mission;
        return out;
    }

    /// The world of a state, after checking that it is one this task could be in.
    [[nodiscard]] minigrid::world checked_world(const minigrid_state& state) const {
        using namespace minigrid;
        const auto who = id();
        const grid& cells = state.cells;
        gbrl::detail::require(cells.width() == task_->size && cells.height() == task_->size, who, ": the grid is ",
                              cells.width(), " x ", cells.height(), ", the task's is ", task_->size, " x ",
                              task_->size);
        for (int x = 0; x < cells.width(); ++x)
            for (int y = 0; y < cells.height(); ++y) {
                const world_object& cell = cells[{x, y}];
                gbrl::detail::require(cell.kind != object_kind::unseen && cell.kind != object_kind::agent, who,
                                      ": cell (", x, ", ", y, ") holds \"",
                                      k_object_names[static_cast<std::size_t>(cell.kind)],
                                      "\", which only observations show");
                gbrl::detail::require(cell.kind == object_kind::door || cell.state == door_state::open, who, ": cell (",
                                      x, ", ", y, ") has a state but is not a door");
                gbrl::detail::require(cell.kind == object_kind::box || cell.contents().is_empty(), who, ": cell (", x,
                                      ", ", y, ") has contents but is not a box");
            }
        gbrl::detail::require(cells.contains(state.agent_pos), who, ": agent_pos (", state.agent_pos.x, ", ",
                              state.agent_pos.y, ") is outside the grid");
        gbrl::detail::require(state.agent_dir >= 0 && state.agent_dir < k_directions, who, ": agent_dir ",
                              state.agent_dir, " is outside 0..3");
        gbrl::detail::require(can_enter(cells[state.agent_pos]), who, ": the agent stands on a cell it cannot enter");
        gbrl::detail::require(state.carrying.is_empty() || can_pickup(state.carrying), who,
                              ": the agent carries something that cannot be picked up");
        gbrl::detail::require(state.max_steps >= 1, who, ": max_steps ", state.max_steps, " is below 1");
        gbrl::detail::require(state.step_count >= 0, who, ": step_count ", state.step_count, " is negative");
        const auto& missions = categorical_space().columns[k_mission_feature].vocabulary;
        const auto found = std::find(missions.begin(), missions.end(), state.mission);
        gbrl::detail::require(found != missions.end(), who, ": mission \"", state.mission,
                              "\" is not one this task sets");
        if (task_->family == task_family::go_to_door || task_->family == task_family::put_near)
            gbrl::detail::require(cells.contains(state.task.target_pos), who, ": target_pos is outside the grid");
        if (task_->family == task_family::put_near)
            gbrl::detail::require(cells.contains(state.task.move_pos), who, ": move_pos is outside the grid");
        minigrid::world w;
        w.cells = cells;
        w.agent_pos = state.agent_pos;
        w.agent_dir = state.agent_dir;
        w.carrying = state.carrying;
        w.step_count = state.step_count;
        w.max_steps = state.max_steps;
        w.mission = static_cast<std::int32_t>(found - missions.begin());
        w.task = state.task;
        return w;
    }

    const minigrid::task_spec* task_;
    rng random_;
    minigrid::world world_{};
    detail::episode_phase phase_ = detail::episode_phase::not_started;
};

} // namespace gbrl
