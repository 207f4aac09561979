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
#include <type_traits>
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

    /// Everything a checkpoint needs to continue exactly: every copy's environment (its state, time
    /// limit counter and random generator), the running episode returns and lengths, the current
    /// observations and the open columns' strings. An environment with a JSON state
    /// (json_state_environment) is saved portably; other environments must be trivially copyable and
    /// are saved as bytes, valid only for the same build of the same Env (padding bytes are copied too,
    /// so two equal states may give different snapshots; restore() only needs them to give equal states).
    [[nodiscard]] nlohmann::json snapshot() const {
        nlohmann::json envs = nlohmann::json::array();
        for (const Env& env : envs_) {
            if constexpr (json_state_environment<Env>) {
                envs.push_back(env.save_state());
            } else {
                static_assert(std::is_trivially_copyable_v<Env>,
                              "a vector_env snapshot needs save_state()/load_state() or a trivially copyable Env");
                const auto* bytes = reinterpret_cast<const unsigned char*>(&env);
                std::string hex;
                for (std::size_t k = 0; k < sizeof(Env); ++k) {
                    static constexpr char k_digits[] = "0123456789abcdef";
                    hex += k_digits[bytes[k] >> 4];
                    hex += k_digits[bytes[k] & 15];
                }
                envs.push_back(std::move(hex));
            }
        }
        const row_matrix& obs = result_.observations;
        const code_matrix& codes = result_.codes;
        nlohmann::json categories = nlohmann::json::array();
        for (int c = 0; c < encoder_.categories().n_features(); ++c)
            categories.push_back(encoder_.categories().names(c));
        return {{"env", std::string(id())},
                {json_state_environment<Env> ? "env_states" : "env_bytes", envs},
                {"returns", returns_},
                {"lengths", lengths_},
                {"observations", std::vector<float>(obs.data(), obs.data() + obs.size())},
                {"codes", std::vector<std::int32_t>(codes.data(), codes.data() + codes.size())},
                {"categories", categories},
                {"started", started_}};
    }

    /// Puts back what snapshot() saved; throws gbrl::value_error when it does not fit, and
    /// gbrl::model_file_error for a number that is not exactly of its field's type (read_value). Bytes
    /// are trusted: a checkpoint guards them with a checksum.
    void restore(const nlohmann::json& saved) {
        try {
            detail::require(saved.at("env").get<std::string>() == id(), "snapshot of ", saved.at("env").dump(),
                            " restored into ", id());
            if constexpr (json_state_environment<Env>) {
                const auto& envs = saved.at("env_states");
                detail::require(envs.is_array() && envs.size() == envs_.size(), "snapshot has ", envs.size(),
                                " copies, this has ", envs_.size());
                std::vector<Env> restored = envs_;
                for (std::size_t i = 0; i < envs.size(); ++i) restored[i].load_state(envs[i]);
                envs_ = std::move(restored);
            } else {
                restore_bytes(saved.at("env_bytes").get<std::vector<std::string>>());
            }
            using detail::read_value;
            returns_ = read_value<std::vector<double>>(saved.at("returns"), "envs.returns");
            lengths_ = read_value<std::vector<index_t>>(saved.at("lengths"), "envs.lengths");
            for (const index_t length : lengths_)
                detail::require(length >= 0, "snapshot episode length ", length, " is negative");
            const auto obs = read_value<std::vector<float>>(saved.at("observations"), "envs.observations");
            const auto codes = saved.contains("codes")
                                   ? read_value<std::vector<std::int32_t>>(saved.at("codes"), "envs.codes")
                                   : std::vector<std::int32_t>();
            detail::require(returns_.size() == envs_.size() && lengths_.size() == envs_.size() &&
                                static_cast<index_t>(obs.size()) == result_.observations.size() &&
                                static_cast<index_t>(codes.size()) == result_.codes.size(),
                            "snapshot sizes do not match the vector environment");
            std::copy(obs.begin(), obs.end(), result_.observations.data());
            std::copy(codes.begin(), codes.end(), result_.codes.data());
            if (saved.contains("categories"))
                encoder_.restore_categories(category_dictionary::from_names(
                    read_value<std::vector<std::vector<std::string>>>(saved.at("categories"), "envs.categories")));
            for (index_t i = 0; i < result_.codes.rows(); ++i)
                for (index_t c = 0; c < result_.codes.cols(); ++c)
                    detail::require(result_.codes(i, c) >= 0 &&
                                        result_.codes(i, c) < encoder_.categories().size(static_cast<int>(c)),
                                    "snapshot code ", result_.codes(i, c), " of copy ", i, " is not in column ", c,
                                    "'s dictionary");
            started_ = read_value<bool>(saved.at("started"), "envs.started");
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

    void restore_bytes(const std::vector<std::string>& envs) {
        detail::require(envs.size() == envs_.size(), "snapshot has ", envs.size(), " copies, this has ", envs_.size());
        for (std::size_t i = 0; i < envs.size(); ++i) {
            detail::require(envs[i].size() == 2 * sizeof(Env), "snapshot of copy ", i, " has the wrong size");
            const auto digit = [&](char c) {
                const auto position = std::string_view("0123456789abcdef").find(c);
                detail::require(position != std::string_view::npos, "snapshot of copy ", i,
                                " has a character that is not a hex digit");
                return static_cast<unsigned char>(position);
            };
            auto* bytes = reinterpret_cast<unsigned char*>(&envs_[i]);
            for (std::size_t k = 0; k < sizeof(Env); ++k)
                bytes[k] = static_cast<unsigned char>(digit(envs[i][2 * k]) << 4 | digit(envs[i][2 * k + 1]));
        }
    }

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
