#pragma once
// The environment concept: what the vectorised environment, the wrappers and the trainers ask of an
// environment type.
//
// An environment is a plain value type that owns its state and its random generator:
//
//     gbrl::cartpole env;
//     auto obs = env.reset(42);               // a new episode, reset distribution seeded with 42
//     auto r = env.step(1);                   // r.observation, r.reward, r.terminated, r.truncated
//     env.set_state({0.0, 0.0, 0.05, 0.0});   // a new episode from a given internal state
//
// Observations are std::array<float, N> (Gymnasium computes in double and returns float32, and so do
// we), or a mixed_observation with categorical columns (observation.hpp). Rewards are double, as Gymnasium's Python
// floats. Discrete actions are int; box actions are std::array<float, N>, the dtype of Gymnasium's Box (steps accept
// any std::span<const float>, so a wrong length is caught at run time); the dynamics use the float action promoted to
// double, as Gymnasium does with NumPy 1.x when it is given a float32 action.
//
// We are stricter than Gymnasium, which only warns: step() before the first reset()/set_state(), step()
// after the episode ended, and an action outside the action space (a discrete index out of range, a box
// action of the wrong length or with a NaN or infinite component) throw gbrl::value_error. Box actions
// outside the bounds are clipped by the environments that clip them in Gymnasium.

#include "gbrl/core/error.hpp"
#include "gbrl/core/rng.hpp"
#include "gbrl/rl/envs/observation.hpp"
#include "gbrl/rl/envs/spaces.hpp"

#include <array>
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

/// What one step returns: Gymnasium's (observation, reward, terminated, truncated) without the info.
template <class Observation> struct step_result {
    Observation observation{};
    double reward = 0;
    /// The task ended (the pole fell, the car reached the flag): the final state has no future value.
    bool terminated = false;
    /// The episode was cut short from outside (a time limit): the final state still has a future value.
    bool truncated = false;
};

namespace detail {

template <class T> struct is_double_array : std::false_type {};
template <std::size_t N> struct is_double_array<std::array<double, N>> : std::true_type {};

} // namespace detail

/// Environments that name themselves: a static E::k_id ("CartPole-v1"), or, for a family of tasks
/// chosen at run time (MiniGrid), an id() of the instance.
template <class E>
concept named_environment = requires(const E& env) {
    { env.id() } -> std::convertible_to<std::string_view>;
}
|| requires {
    { E::k_id } -> std::convertible_to<std::string_view>;
};

/// The id of an environment, for messages and checkpoints.
template <named_environment E> [[nodiscard]] std::string_view environment_id(const E& env) {
    if constexpr (requires { env.id(); })
        return env.id();
    else
        return E::k_id;
}

/// An environment with Gymnasium's reset/step interface and its spaces: all a trainer needs.
///
/// - `E::k_id` (or `id()`): the Gymnasium id ("CartPole-v1"), for messages.
/// - `E::observation_type`: std::array<float, N>, or a mixed_observation with categorical columns;
///   then `categorical_space()` declares those columns and their vocabularies.
/// - `E::action_type`: int when action_space() is a discrete_space, std::array<float, N> for a box.
/// - `observation_space()`: the numeric columns (a box of shape {0} when there are none).
/// - `reset(seed)` reseeds the environment's generator and starts an episode; `reset()` starts one from
///   the generator's current stream (as Gymnasium's reset(seed=None)).
///
/// Optional: a settable internal state (settable_environment, for parity tests) and a portable JSON
/// state (json_state_environment, for checkpoints); see docs/environments.md.
template <class E>
concept environment = std::copy_constructible<E> && named_environment<E> && observation<typename E::observation_type> &&
    requires(E& env, const E& cenv, std::uint64_t seed, const typename E::action_type& action) {
    { cenv.observation_space() } -> std::same_as<box_space>;
    requires std::same_as<decltype(cenv.action_space()), discrete_space> ||
        std::same_as<decltype(cenv.action_space()), box_space>;
    { env.reset(seed) } -> std::same_as<typename E::observation_type>;
    { env.reset() } -> std::same_as<typename E::observation_type>;
    { env.step(action) } -> std::same_as<step_result<typename E::observation_type>>;
    requires !has_categorical_columns<typename E::observation_type> || requires {
        { cenv.categorical_space() } -> std::convertible_to<const categorical_space&>;
    };
};

/// Environments whose internal state can be read and set (E::state_type, state(), set_state()):
/// what the parity tests replay recorded episodes with.
template <class E>
concept settable_environment = environment<E> && requires(E& env, const E& cenv, const typename E::state_type& state) {
    { cenv.state() } -> std::convertible_to<typename E::state_type>;
    { env.set_state(state) } -> std::same_as<typename E::observation_type>;
};

/// Environments that save their whole state (generator included) as portable JSON and load it back:
/// what a checkpoint stores for them, and what vector_env::snapshot() requires. load_state checks what
/// it reads (gbrl/rl/envs/env_state.hpp helps) and throws gbrl::value_error naming the field, leaving
/// the environment as it was. Every built-in environment and wrapper is one.
template <class E>
concept json_state_environment = environment<E> && requires(E& env, const E& cenv, const nlohmann::json& saved) {
    { cenv.save_state() } -> std::convertible_to<nlohmann::json>;
    env.load_state(saved);
};

/// True for environments whose action space is a discrete_space.
template <environment E>
inline constexpr bool has_discrete_actions =
    std::same_as<decltype(std::declval<const E&>().action_space()), discrete_space>;

/// Number of numeric observation columns of E.
template <environment E>
inline constexpr index_t observation_size = observation_traits<typename E::observation_type>::k_numeric;
/// Number of categorical observation columns of E (closed and open).
template <environment E>
inline constexpr index_t categorical_size = observation_traits<typename E::observation_type>::k_codes +
                                            observation_traits<typename E::observation_type>::k_open;

/// Optional: names of the numeric observation columns (observation_names(), one per column) and of
/// the actions (action_names(): one per discrete action, or one per dimension of a box), which
/// drawings and explanations show instead of x0 and action 0.
template <class E>
concept named_observations = requires(const E& env) {
    { env.observation_names() } -> std::convertible_to<std::vector<std::string>>;
};
template <class E>
concept named_actions = requires(const E& env) {
    { env.action_names() } -> std::convertible_to<std::vector<std::string>>;
};

/// The numeric columns' names: the environment's own, else "x0", "x1", ...
template <environment E> [[nodiscard]] std::vector<std::string> observation_names_of(const E& env) {
    if constexpr (named_observations<E>) return env.observation_names();
    std::vector<std::string> names;
    for (index_t k = 0; k < observation_size<E>; ++k) names.push_back("x" + std::to_string(k));
    return names;
}

/// The actions' names (discrete) or action dimensions' names (box): the environment's own, else
/// "action 0", "action 1", ...
template <environment E> [[nodiscard]] std::vector<std::string> action_names_of(const E& env) {
    if constexpr (named_actions<E>) return env.action_names();
    index_t n = 0;
    if constexpr (has_discrete_actions<E>)
        n = static_cast<index_t>(env.action_space().n);
    else
        n = static_cast<index_t>(env.action_space().size());
    std::vector<std::string> names;
    for (index_t k = 0; k < n; ++k) names.push_back("action " + std::to_string(k));
    return names;
}

/// The categorical columns of an environment (none for numeric-only ones).
template <environment E> [[nodiscard]] categorical_space categorical_space_of(const E& env) {
    if constexpr (has_categorical_columns<typename E::observation_type>)
        return env.categorical_space();
    else
        return {};
}

namespace detail {

/// Where an environment is in its episode; only a running episode may step.
enum class episode_phase { not_started, running, finished };

/// The phase's name in saved states: "not_started", "running", "finished".
inline const char* phase_name(episode_phase phase) {
    switch (phase) {
    case episode_phase::not_started:
        return "not_started";
    case episode_phase::running:
        return "running";
    default:
        return "finished";
    }
}

inline void require_running(episode_phase phase, std::string_view id) {
    require(phase != episode_phase::not_started, id, ": step() called before reset() or set_state()");
    require(phase != episode_phase::finished, id,
            ": step() called on a finished episode (terminated or truncated); call reset() first");
}

inline void check_action(const discrete_space& space, index_t action, std::string_view id) {
    require(space.contains(action), id, ": action ", action, " is outside the action space {0, ..., ", space.n - 1,
            "}");
}

/// Box actions must have the right length and finite components; bounds are the environment's
/// business (Gymnasium's environments clip them).
inline void check_action(const box_space& space, std::span<const float> action, std::string_view id) {
    require(static_cast<index_t>(action.size()) == space.size(), id, ": an action has ", space.size(),
            " components, got ", action.size());
    for (std::size_t i = 0; i < action.size(); ++i)
        require(std::isfinite(action[i]), id, ": action component ", i, " is not finite (", action[i], ")");
}

template <std::size_t N> inline void check_state(const std::array<double, N>& state, std::string_view id) {
    for (std::size_t i = 0; i < N; ++i)
        require(std::isfinite(state[i]), id, ": state component ", i, " is not finite (", state[i], ")");
}

/// Gymnasium's np.array(values, dtype=np.float32): round each double to the nearest float.
template <std::size_t N> [[nodiscard]] std::array<float, N> to_float(const std::array<double, N>& values) {
    std::array<float, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = static_cast<float>(values[i]);
    return out;
}

/// numpy's (and Python's) floating remainder: the result has the sign of the divisor.
inline double python_mod(double a, double b) {
    double mod = std::fmod(a, b);
    if (mod != 0) {
        if ((b < 0) != (mod < 0)) mod += b;
    } else {
        mod = std::copysign(0.0, b);
    }
    return mod;
}

/// numpy's Generator.uniform(low, high) law: low + (high - low) * U[0, 1).
inline double uniform(rng& random, double low, double high) { return low + (high - low) * random.uniform(); }

} // namespace detail
} // namespace gbrl
