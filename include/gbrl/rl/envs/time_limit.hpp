#pragma once
// The time-limit wrapper: Gymnasium's TimeLimit, which gym.make() puts around every registered
// environment.

#include "gbrl/core/error.hpp"
#include "gbrl/rl/envs/env_state.hpp"
#include "gbrl/rl/envs/environment.hpp"

#include <concepts>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>

namespace gbrl {

/// Environments that state Gymnasium's registered episode limit as E::k_max_episode_steps.
template <class E>
concept has_registered_limit = requires {
    { E::k_max_episode_steps } -> std::convertible_to<index_t>;
};

namespace detail {
/// E::state_type, for wrappers of environments that have one.
template <class E> struct state_type_alias {};
template <class E>
requires requires { typename E::state_type; }
struct state_type_alias<E> {
    using state_type = typename E::state_type;
};
} // namespace detail

/// Truncates episodes of Env after max_episode_steps steps, as Gymnasium's TimeLimit: the step that
/// reaches the limit reports truncated = true (and terminated as the environment says: both can be
/// true). A truncated episode is finished: step() throws until reset() or set_state().
///
/// \tparam Env models environment.
template <environment Env> class time_limit : public detail::state_type_alias<Env> {
  public:
    using action_type = typename Env::action_type;
    using observation_type = typename Env::observation_type;

    /// Env's registered limit (CartPole-v1 500, Acrobot-v1 500, MountainCar-v0 200,
    /// MountainCarContinuous-v0 999, Pendulum-v1 200): what gym.make(id) gives.
    time_limit() requires has_registered_limit<Env> && std::default_initializable<Env>
        : time_limit(Env{}, Env::k_max_episode_steps) {}

    time_limit(Env env, index_t max_episode_steps) : env_(std::move(env)), max_episode_steps_(max_episode_steps) {
        detail::require(max_episode_steps > 0, id(), ": max_episode_steps must be positive, got ", max_episode_steps);
    }

    [[nodiscard]] std::string_view id() const { return environment_id(env_); }
    [[nodiscard]] auto action_space() const { return env_.action_space(); }
    [[nodiscard]] box_space observation_space() const { return env_.observation_space(); }
    [[nodiscard]] decltype(auto) categorical_space() const requires has_categorical_columns<observation_type> {
        return env_.categorical_space();
    }

    [[nodiscard]] std::vector<std::string> observation_names() const requires named_observations<Env> {
        return env_.observation_names();
    }
    [[nodiscard]] std::vector<std::string> action_names() const requires named_actions<Env> {
        return env_.action_names();
    }

    observation_type reset(std::uint64_t seed) { return started(env_.reset(seed)); }
    observation_type reset() { return started(env_.reset()); }

    /// Starts an episode from Env's internal state; the step count starts again from 0.
    template <settable_environment E = Env> observation_type set_state(const typename E::state_type& state) {
        return started(env_.set_state(state));
    }
    template <settable_environment E = Env> [[nodiscard]] typename E::state_type state() const { return env_.state(); }

    /// The wrapped environment's state with this wrapper's step count, as portable JSON: {"format":
    /// "gbrl.time_limit", "version": 1, "id", "max_episode_steps", "elapsed_steps", "phase", "env": the
    /// wrapped environment's save_state()}.
    [[nodiscard]] nlohmann::json save_state() const requires json_state_environment<Env> {
        nlohmann::json out = env_state_header(k_state_format, k_state_version, id());
        out["max_episode_steps"] = max_episode_steps_;
        out["elapsed_steps"] = elapsed_steps_;
        out["phase"] = detail::phase_name(phase_);
        out["env"] = env_.save_state();
        return out;
    }
    /// Loads what save_state() wrote, for a wrapper of the same limit: elapsed_steps 0 before the first
    /// episode, below the limit in a running one, 1 to the limit in a finished one, and the wrapped
    /// environment's state through its load_state. gbrl::value_error naming the field otherwise, and
    /// nothing changes.
    void load_state(const nlohmann::json& saved) requires json_state_environment<Env> {
        const std::string who = detail::concat(id(), ": saved time-limit state");
        if (saved.is_object() && !saved.contains("format") && saved.contains("elapsed_steps"))
            throw value_error(detail::concat(who, ": no field \"format\": a time-limit state of before portable "
                                                  "environment state, which this build does not read"));
        const env_state_reader in(saved, who, id(), k_state_format, k_state_version,
                                  {"max_episode_steps", "elapsed_steps", "phase", "env"});
        const auto limit = in.read<index_t>("max_episode_steps");
        in.require(limit == max_episode_steps_, "max_episode_steps", "is ", limit, ", this wrapper's limit is ",
                   max_episode_steps_);
        const auto elapsed = in.read<index_t>("elapsed_steps");
        const detail::episode_phase phase = in.read_phase("phase");
        switch (phase) {
        case detail::episode_phase::not_started:
            in.require(elapsed == 0, "elapsed_steps", "is ", elapsed, ", but no episode has started");
            break;
        case detail::episode_phase::running:
            in.require(elapsed >= 0 && elapsed < max_episode_steps_, "elapsed_steps", "is ", elapsed, ", outside [0, ",
                       max_episode_steps_, ") for a running episode");
            break;
        default:
            in.require(elapsed >= 1 && elapsed <= max_episode_steps_, "elapsed_steps", "is ", elapsed, ", outside [1, ",
                       max_episode_steps_, "] for a finished episode");
        }
        Env env = env_;
        env.load_state(in.at("env"));
        env_ = std::move(env);
        elapsed_steps_ = elapsed;
        phase_ = phase;
    }

    step_result<observation_type> step(const action_type& action) {
        detail::require_running(phase_, id());
        auto result = env_.step(action);
        ++elapsed_steps_;
        if (elapsed_steps_ >= max_episode_steps_) result.truncated = true;
        if (result.terminated || result.truncated) phase_ = detail::episode_phase::finished;
        return result;
    }

    /// Steps taken in the current episode.
    [[nodiscard]] index_t elapsed_steps() const { return elapsed_steps_; }
    [[nodiscard]] index_t max_episode_steps() const { return max_episode_steps_; }

    /// The wrapped environment (Gymnasium's env.unwrapped).
    [[nodiscard]] const Env& unwrapped() const { return env_; }

  private:
    static constexpr std::string_view k_state_format = "gbrl.time_limit";
    static constexpr int k_state_version = 1;

    observation_type started(const observation_type& observation) {
        elapsed_steps_ = 0;
        phase_ = detail::episode_phase::running;
        return observation;
    }

    Env env_;
    index_t max_episode_steps_;
    index_t elapsed_steps_ = 0;
    detail::episode_phase phase_ = detail::episode_phase::not_started;
};

} // namespace gbrl
