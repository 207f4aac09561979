#pragma once
// The time-limit wrapper: Gymnasium's TimeLimit, which gym.make() puts around every registered
// environment.

#include "gbrl/core/error.hpp"
#include "gbrl/rl/envs/environment.hpp"

#include <concepts>
#include <cstdint>
#include <nlohmann/json.hpp>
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

    /// The wrapped environment's state with this wrapper's step count.
    [[nodiscard]] nlohmann::json save_state() const requires json_state_environment<Env> {
        return {{"env", env_.save_state()}, {"elapsed_steps", elapsed_steps_}, {"phase", static_cast<int>(phase_)}};
    }
    void load_state(const nlohmann::json& saved) requires json_state_environment<Env> {
        try {
            const auto elapsed = saved.at("elapsed_steps").get<index_t>();
            const auto phase = saved.at("phase").get<int>();
            detail::require(elapsed >= 0 && elapsed <= max_episode_steps_ && phase >= 0 && phase <= 2, id(),
                            ": the saved time-limit state is out of range");
            env_.load_state(saved.at("env"));
            elapsed_steps_ = elapsed;
            phase_ = static_cast<detail::episode_phase>(phase);
        } catch (const nlohmann::json::exception& failure) {
            throw value_error(detail::concat(id(), ": damaged time-limit state: ", failure.what()));
        }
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
