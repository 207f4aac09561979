#pragma once
// From a Gymnasium id ("CartPole-v1") to the environment type, for code that reads the id at run time
// (the parity test, the trainer's config file).

#include "gbrl/core/error.hpp"
#include "gbrl/rl/envs/acrobot.hpp"
#include "gbrl/rl/envs/cartpole.hpp"
#include "gbrl/rl/envs/minigrid.hpp"
#include "gbrl/rl/envs/mountain_car.hpp"
#include "gbrl/rl/envs/mountain_car_continuous.hpp"
#include "gbrl/rl/envs/pendulum.hpp"
#include "gbrl/rl/envs/time_limit.hpp"
// The lunar landers need Box2D: only code that links it (gbrl::box2d_envs, which defines
// GBRL_HAS_BOX2D) registers them; elsewhere their ids are refused, saying why.
#if defined(GBRL_HAS_BOX2D)
#include "gbrl/rl/envs/lunar_lander.hpp"
#endif

#include <algorithm>
#include <array>
#include <string>
#include <string_view>
#include <type_traits> // for std::type_identity
#include <vector>

namespace gbrl {

namespace detail {

template <class... Envs> struct environment_list {
    static constexpr std::array<std::string_view, sizeof...(Envs)> ids = {Envs::k_id...};
};

/// Every built-in environment, in the order environment_ids() lists them.
#if defined(GBRL_HAS_BOX2D)
using builtin_environments = environment_list<cartpole, acrobot, mountain_car, mountain_car_continuous, pendulum,
                                              lunar_lander, lunar_lander_continuous>;
#else
using builtin_environments = environment_list<cartpole, acrobot, mountain_car, mountain_car_continuous, pendulum>;
#endif

/// The Box2D environments' ids, known even where they are not built.
inline constexpr std::array<std::string_view, 2> box2d_environment_ids = {"LunarLander-v2", "LunarLanderContinuous-v2"};

/// Throws for a Box2D environment's id in a build without Box2D, saying so.
inline void require_box2d_for(std::string_view id) {
#if !defined(GBRL_HAS_BOX2D)
    for (const auto box2d_id : box2d_environment_ids)
        if (id == box2d_id)
            throw value_error(concat("environment \"", id,
                                     "\" needs Box2D, and this program was built without Box2D (install Box2D 2.4, "
                                     "Debian's libbox2d-dev, reconfigure, and link gbrl::box2d_envs)"));
#else
    (void)id;
#endif
}

template <class Visitor, class First, class... Rest>
decltype(auto) visit_first_match(std::string_view id, Visitor& visitor) {
    if (id == First::k_id) return visitor(std::type_identity<First>{});
    if constexpr (sizeof...(Rest) > 0) {
        return visit_first_match<Visitor, Rest...>(id, visitor);
    } else {
        require_box2d_for(id);
        std::string known;
        for (auto name : builtin_environments::ids) known += (known.empty() ? "" : ", ") + std::string(name);
        throw value_error(concat("unknown environment \"", id, "\"; known: ", known));
    }
}

template <class Visitor, class... Envs>
decltype(auto) visit_in(std::string_view id, Visitor& visitor, environment_list<Envs...>) {
    return visit_first_match<Visitor, Envs...>(id, visitor);
}

} // namespace detail

/// The ids of the built-in environments: CartPole-v1, Acrobot-v1, MountainCar-v0,
/// MountainCarContinuous-v0, Pendulum-v1, and, where Box2D is linked, LunarLander-v2 and
/// LunarLanderContinuous-v2.
[[nodiscard]] constexpr const auto& environment_ids() { return detail::builtin_environments::ids; }

/// Calls visitor(std::type_identity<Env>{}) with the unwrapped environment type whose k_id is id and
/// returns what it returns (every call must return the same type); throws gbrl::value_error for an
/// unknown id (or a Box2D one in a build without Box2D). The registered environment (what gym.make(id)
/// gives) is time_limit<Env>{}:
///
///     gbrl::visit_environment(name, [&]<class Env>(std::type_identity<Env>) {
///         gbrl::vector_env<gbrl::time_limit<Env>> envs(16, gbrl::time_limit<Env>{});
///         ...
///     });
template <class Visitor> decltype(auto) visit_environment(std::string_view id, Visitor&& visitor) {
    return detail::visit_in(id, visitor, detail::builtin_environments{});
}

/// Every registered id: the classic-control ones (and the Box2D ones where they are built), then the
/// MiniGrid tasks.
[[nodiscard]] inline std::vector<std::string_view> registered_environment_ids() {
    std::vector<std::string_view> ids(environment_ids().begin(), environment_ids().end());
    ids.insert(ids.end(), minigrid_env::ids().begin(), minigrid_env::ids().end());
    return ids;
}

/// Calls visitor(prototype) with the environment gym.make(id) gives, and returns what it returns (every
/// call must return the same type): time_limit<Env>{} for the classic-control ids, minigrid_env(id)
/// for the MiniGrid tasks (which apply their step limit themselves). Throws gbrl::value_error for an
/// unknown id, listing the known ones.
template <class Visitor> decltype(auto) visit_registered_environment(std::string_view id, Visitor&& visitor) {
    if (std::find(minigrid_env::ids().begin(), minigrid_env::ids().end(), id) != minigrid_env::ids().end())
        return visitor(minigrid_env(id));
    const bool classic = std::find(environment_ids().begin(), environment_ids().end(), id) != environment_ids().end();
    if (!classic) {
        detail::require_box2d_for(id);
        std::string known;
        for (auto name : registered_environment_ids()) known += (known.empty() ? "" : ", ") + std::string(name);
        throw value_error(detail::concat("unknown environment \"", id, "\"; known: ", known));
    }
    return visit_environment(
        id, [&]<class Env>(std::type_identity<Env>) -> decltype(auto) { return visitor(time_limit<Env>{}); });
}

} // namespace gbrl
