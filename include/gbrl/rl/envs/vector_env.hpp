#pragma once
// The vectorised environment: N copies stepped together, reset automatically when their episodes end.

#include "gbrl/core/error.hpp"
#include "gbrl/data/matrix.hpp"
#include "gbrl/io/detail/json_reading.hpp"
#include "gbrl/rl/envs/environment.hpp"
#include "gbrl/rl/envs/observation_encoder.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace gbrl {

/// An episode that ended during a vector step, for logging (Stable-Baselines3's Monitor keeps the same).
struct finished_episode {
    index_t env = 0;           ///< which copy
    double episode_return = 0; ///< undiscounted sum of the episode's rewards
    index_t length = 0;        ///< steps in the episode
    bool terminated = false;
    bool truncated = false;
};

/// What vector_env::step reports; row or entry i belongs to copy i.
struct vector_step_result {
    /// What each copy's policy sees next: for a copy whose episode ended in this step, the first
    /// observation of its new episode (Stable-Baselines3's convention). Numeric columns here, the
    /// categorical columns' codes in `codes` (no columns for numeric-only environments).
    row_matrix observations;
    code_matrix codes;
    Eigen::VectorXd rewards;
    Eigen::Array<bool, Eigen::Dynamic, 1> terminated;
    Eigen::Array<bool, Eigen::Dynamic, 1> truncated;
    /// Each copy's observation at the end of this step, before any automatic reset: for a finished copy
    /// the last observation of its episode (SB3's terminal_observation, Gymnasium's final_observation),
    /// for the others the same row as observations. A trainer bootstraps truncated episodes with
    /// V(final_observations.row(i)).
    row_matrix final_observations;
    code_matrix final_codes;
    /// The episodes that ended in this step.
    std::vector<finished_episode> finished;

    [[nodiscard]] bool done(index_t i) const { return terminated(i) || truncated(i); }
};

/// Steps N copies of Env with one action each and resets each copy whose episode ended, so every step
/// returns a usable observation for every copy.
///
/// reset(seed) resets copy i with seed + i; automatic resets continue each copy's own random stream
/// (Gymnasium's reset() without a seed). Wrap Env in time_limit for truncation. Actions are validated
/// before any copy steps, so a bad action leaves every copy as it was: a wrong number of actions throws
/// gbrl::shape_error, an action outside the space gbrl::value_error. Observations are checked as
/// observation_encoder checks them (a categorical code outside its column's vocabulary throws).
///
/// \tparam Env models environment.
template <environment Env> class vector_env {
  public:
    using env_type = Env;
    using action_type = typename Env::action_type;
    static constexpr index_t k_observation_size = observation_size<Env>;
    static constexpr index_t k_categorical_size = categorical_size<Env>;

    /// n_envs copies of prototype.
    vector_env(index_t n_envs, const Env& prototype) : encoder_(prototype) {
        detail::require(n_envs > 0, id(), ": a vector environment needs at least one copy, got ", n_envs);
        detail::require(n_envs <= k_max_copies, id(), ": ", n_envs, " copies is more than the ", k_max_copies,
                        " a vector environment holds");
        envs_.assign(static_cast<std::size_t>(n_envs), prototype);
        result_.observations.setZero(n_envs, k_observation_size);
        result_.final_observations.setZero(n_envs, k_observation_size);
        result_.codes.setZero(n_envs, k_categorical_size);
        result_.final_codes.setZero(n_envs, k_categorical_size);
        result_.rewards.setZero(n_envs);
        result_.terminated.setConstant(n_envs, false);
        result_.truncated.setConstant(n_envs, false);
        returns_.assign(envs_.size(), 0.0);
        lengths_.assign(envs_.size(), 0);
    }
    explicit vector_env(index_t n_envs) requires std::default_initializable<Env> : vector_env(n_envs, Env{}) {}

    /// The most copies one vector environment holds (a guard against a mistyped n_envs).
    static constexpr index_t k_max_copies = 1 << 20;

    [[nodiscard]] std::string_view id() const { return encoder_.id(); }
    [[nodiscard]] index_t size() const { return static_cast<index_t>(envs_.size()); }
    [[nodiscard]] auto action_space() const { return envs_.front().action_space(); }
    [[nodiscard]] box_space observation_space() const { return envs_.front().observation_space(); }
    /// The categorical columns and their vocabularies (none for numeric-only environments).
    [[nodiscard]] const gbrl::categorical_space& categorical_space() const { return encoder_.space(); }
    /// Every categorical column's strings in code order (the vocabularies, then open columns' strings
    /// met so far): the codes of observations() and codes().
    [[nodiscard]] const category_dictionary& categories() const { return encoder_.categories(); }

    /// Starts an episode in every copy, copy i seeded with seed + i; returns the observations (n x obs).
    const row_matrix& reset(std::uint64_t seed) {
        for (index_t i = 0; i < size(); ++i) start(i, envs_[at(i)].reset(seed + static_cast<std::uint64_t>(i)));
        started_ = true;
        return result_.observations;
    }

    /// Starts a new episode of copy i from an internal state (Env::set_state).
    template <settable_environment E = Env> void set_state(index_t i, const typename E::state_type& state) {
        detail::require(i >= 0 && i < size(), id(), ": copy ", i, " out of range [0, ", size(), ")");
        start(i, envs_[at(i)].set_state(state));
    }

    /// Steps every copy with its action, resets the finished ones, and returns the step's results. The
    /// reference stays valid, and is overwritten, until the next step or reset.
    const vector_step_result& step(std::span<const action_type> actions) {
        detail::require(started_, id(), ": step() called before reset()");
        detail::require<shape_error>(static_cast<index_t>(actions.size()) == size(), id(), ": ", actions.size(),
                                     " actions for ", size(), " copies");
        const auto space = action_space();
        for (const auto& action : actions) detail::check_action(space, action, id());

        result_.finished.clear();
        for (index_t i = 0; i < size(); ++i) {
            auto r = envs_[at(i)].step(actions[at(i)]);
            result_.rewards(i) = r.reward;
            result_.terminated(i) = r.terminated;
            result_.truncated(i) = r.truncated;
            write_observation(r.observation, result_.final_observations, result_.final_codes, i, lengths_[at(i)] + 1);
            result_.observations.row(i) = result_.final_observations.row(i);
            if constexpr (k_categorical_size > 0) result_.codes.row(i) = result_.final_codes.row(i);
            returns_[at(i)] += r.reward;
            ++lengths_[at(i)];
            if (r.terminated || r.truncated) {
                result_.finished.push_back({i, returns_[at(i)], lengths_[at(i)], r.terminated, r.truncated});
                start(i, envs_[at(i)].reset());
            }
        }
        return result_;
    }

    /// The same with one action per row: discrete actions as one column of integer values, box actions
    /// as rows of their components (the layout trainers sample into).
    const vector_step_result& step(const Eigen::Ref<const row_matrix>& actions) {
        detail::require<shape_error>(actions.rows() == size(), id(), ": ", actions.rows(), " action rows for ", size(),
                                     " copies");
        action_buffer_.resize(envs_.size());
        for (index_t i = 0; i < size(); ++i) action_buffer_[at(i)] = action_from_row(actions.row(i));
        return step(std::span<const action_type>(action_buffer_));
    }

    /// The version of snapshot()'s layout. Version 1 (no "version" field) saved environments without a
    /// JSON state as their raw bytes ("env_bytes"); version 2 saves every environment's JSON state.
    static constexpr int k_snapshot_version = 2;

    /// Everything a checkpoint needs to continue exactly: every copy's environment as its portable JSON
    /// state (save_state(): its state, time-limit counter and random generator), the running episode
    /// returns and lengths, the current observations and the open columns' strings. An environment
    /// without a JSON state cannot be checkpointed (a compile-time error says so).
    [[nodiscard]] nlohmann::json snapshot() const {
        static_assert(json_state_environment<Env>,
                      "vector_env::snapshot() (and so save_checkpoint) needs an environment with a portable JSON "
                      "state: give Env `nlohmann::json save_state() const` and `void load_state(const "
                      "nlohmann::json&)` (json_state_environment; see gbrl/rl/envs/env_state.hpp)");
        nlohmann::json envs = nlohmann::json::array();
        for (const Env& env : envs_) envs.push_back(env.save_state());
        const row_matrix& obs = result_.observations;
        const code_matrix& codes = result_.codes;
        nlohmann::json categories = nlohmann::json::array();
        for (int c = 0; c < encoder_.categories().n_features(); ++c)
            categories.push_back(encoder_.categories().names(c));
        return {{"version", k_snapshot_version},
                {"env", std::string(id())},
                {"env_states", envs},
                {"returns", returns_},
                {"lengths", lengths_},
                {"observations", std::vector<float>(obs.data(), obs.data() + obs.size())},
                {"codes", std::vector<std::int32_t>(codes.data(), codes.data() + codes.size())},
                {"categories", categories},
                {"started", started_}};
    }

    /// Puts back what snapshot() saved; throws gbrl::value_error when it does not fit (a copy's
    /// environment state is refused by its load_state, the message naming the copy), and
    /// gbrl::model_file_error for a number that is not exactly of its field's type (read_value). A
    /// snapshot of version 1 (before portable environment state) is read when its environments were
    /// saved as JSON ("env_states"); one that holds them as raw bytes ("env_bytes") is refused, saying
    /// so. Nothing changes when it throws.
    void restore(const nlohmann::json& saved) {
        static_assert(json_state_environment<Env>,
                      "vector_env::restore() (and so load_checkpoint) needs an environment with a portable JSON "
                      "state: give Env `nlohmann::json save_state() const` and `void load_state(const "
                      "nlohmann::json&)` (json_state_environment; see gbrl/rl/envs/env_state.hpp)");
        try {
            detail::require(saved.is_object(), "damaged environment snapshot: not a JSON object");
            const int version =
                saved.contains("version") ? detail::read_value<int>(saved.at("version"), "envs.version") : 1;
            if (version == 1 && saved.contains("env_bytes"))
                throw value_error(
                    detail::concat("the environment snapshot (version 1) holds the copies of ", saved.at("env").dump(),
                                   " as raw bytes (\"env_bytes\"): ",
                                   "the checkpoint predates portable environment state (snapshot version ",
                                   k_snapshot_version, ") and this build cannot resume it; start the run again"));
            detail::require(version == 1 || version == k_snapshot_version, "environment snapshot of version ", version,
                            "; this build reads versions 1 and ", k_snapshot_version);
            detail::require(saved.at("env").get<std::string>() == id(), "snapshot of ", saved.at("env").dump(),
                            " restored into ", id());
            const auto& envs = saved.at("env_states");
            detail::require(envs.is_array() && envs.size() == envs_.size(), "snapshot has ",
                            envs.is_array() ? envs.size() : 0, " copies, this has ", envs_.size());
            std::vector<Env> restored = envs_;
            for (std::size_t i = 0; i < envs.size(); ++i) {
                try {
                    restored[i].load_state(envs[i]);
                } catch (const error& failure) {
                    throw value_error(detail::concat("field \"envs.env_states\"[", i, "]: ", failure.what()));
                }
            }
            using detail::read_value;
            auto returns = read_value<std::vector<double>>(saved.at("returns"), "envs.returns");
            auto lengths = read_value<std::vector<index_t>>(saved.at("lengths"), "envs.lengths");
            for (const index_t length : lengths)
                detail::require(length >= 0, "snapshot episode length ", length, " is negative");
            const auto obs = read_value<std::vector<float>>(saved.at("observations"), "envs.observations");
            const auto codes = saved.contains("codes")
                                   ? read_value<std::vector<std::int32_t>>(saved.at("codes"), "envs.codes")
                                   : std::vector<std::int32_t>();
            detail::require(returns.size() == envs_.size() && lengths.size() == envs_.size() &&
                                static_cast<index_t>(obs.size()) == result_.observations.size() &&
                                static_cast<index_t>(codes.size()) == result_.codes.size(),
                            "snapshot sizes do not match the vector environment");
            observation_encoder<Env> encoder = encoder_;
            if (saved.contains("categories"))
                encoder.restore_categories(category_dictionary::from_names(
                    read_value<std::vector<std::vector<std::string>>>(saved.at("categories"), "envs.categories")));
            const index_t n_columns = result_.codes.cols();
            for (std::size_t k = 0; k < codes.size(); ++k) {
                // The code matrix is row-major: entry k is copy k / columns, column k % columns.
                const auto c = static_cast<int>(static_cast<index_t>(k) % n_columns);
                detail::require(codes[k] >= 0 && codes[k] < encoder.categories().size(c), "snapshot code ", codes[k],
                                " of copy ", static_cast<index_t>(k) / n_columns, " is not in column ", c,
                                "'s dictionary");
            }
            const bool started = read_value<bool>(saved.at("started"), "envs.started");
            // Everything read and checked: nothing has changed so far.
            envs_ = std::move(restored);
            encoder_ = std::move(encoder);
            returns_ = std::move(returns);
            lengths_ = std::move(lengths);
            std::copy(obs.begin(), obs.end(), result_.observations.data());
            std::copy(codes.begin(), codes.end(), result_.codes.data());
            started_ = started;
        } catch (const nlohmann::json::exception& failure) {
            throw value_error(detail::concat("damaged environment snapshot: ", failure.what()));
        }
    }

    /// The observations each copy's policy sees next (the last reset's or step's).
    [[nodiscard]] const row_matrix& observations() const { return result_.observations; }
    /// Their categorical codes (copies x categorical columns).
    [[nodiscard]] const code_matrix& codes() const { return result_.codes; }
    [[nodiscard]] const Env& env(index_t i) const { return envs_.at(at(i)); }

  private:
    static std::size_t at(index_t i) { return static_cast<std::size_t>(i); }

    /// encoder_.write, with the copy's place in its episode added to the message of an observation
    /// that is refused (not finite, or a code outside its vocabulary): step `step` of the episode, 0
    /// for the observation reset() returned.
    void write_observation(const typename Env::observation_type& observation, row_matrix& numeric, code_matrix& codes,
                           index_t i, index_t step) {
        try {
            encoder_.write(observation, numeric, codes, i);
        } catch (const value_error& failure) {
            throw value_error(step == 0
                                  ? detail::concat(failure.what(), ", returned by reset()")
                                  : detail::concat(failure.what(), ", returned by step ", step, " of its episode"));
        }
    }

    void start(index_t i, const typename Env::observation_type& observation) {
        write_observation(observation, result_.observations, result_.codes, i, 0);
        returns_[at(i)] = 0;
        lengths_[at(i)] = 0;
    }

    template <class Row> action_type action_from_row(const Row& row) const {
        if constexpr (has_discrete_actions<Env>) {
            detail::require(row.size() == 1, id(), ": a discrete action is one value, got ", row.size());
            const double value = row(0);
            detail::require(std::isfinite(value) && value == std::trunc(value), id(),
                            ": a discrete action must be an integer, got ", value);
            // Compared as a double so that a huge value is rejected before any conversion to int.
            detail::require(value >= 0 && value < static_cast<double>(action_space().n), id(), ": action ", value,
                            " is outside the action space {0, ..., ", action_space().n - 1, "}");
            return static_cast<int>(value);
        } else {
            action_type action{};
            detail::require(static_cast<std::size_t>(row.size()) == action.size(), id(), ": an action has ",
                            action.size(), " components, got ", row.size());
            for (std::size_t j = 0; j < action.size(); ++j) action[j] = row(static_cast<index_t>(j));
            return action;
        }
    }

    observation_encoder<Env> encoder_;
    std::vector<Env> envs_;
    vector_step_result result_;
    std::vector<double> returns_;
    std::vector<index_t> lengths_;
    std::vector<action_type> action_buffer_;
    bool started_ = false;
};

} // namespace gbrl
