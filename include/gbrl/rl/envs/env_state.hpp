#pragma once
// Portable JSON state of environments, what a checkpoint stores for each copy of a vector
// environment (json_state_environment): every environment saves an object that names its format,
// version and id, and reads it back as strictly as a model file is read
// (gbrl/io/detail/json_reading.hpp): exactly the expected fields, every number exactly of its type
// (1.5 is no integer, -1 no generator word), then the environment's own checks. Damaged input throws
// gbrl::value_error naming the environment and the field, and leaves the environment as it was.
//
//     nlohmann::json save_state() const {
//         nlohmann::json out = gbrl::env_state_header("my.shop", 1, k_id);
//         out["stock"] = stock_;
//         out["rng"] = gbrl::rng_state_json(random_);
//         return out;
//     }
//     void load_state(const nlohmann::json& saved) {
//         const gbrl::env_state_reader in(saved, k_id, "my.shop", 1, {"stock", "rng"});
//         const int stock = in.read<int>("stock");
//         in.require(stock >= 0 && stock <= k_capacity, "stock", "is ", stock, ", outside [0, ", k_capacity, "]");
//         const gbrl::rng random = in.read_rng("rng");
//         stock_ = stock;   // only after everything was read and checked
//         random_ = random;
//     }

#include "gbrl/core/error.hpp"
#include "gbrl/core/rng.hpp"
#include "gbrl/io/detail/json_reading.hpp"
#include "gbrl/rl/envs/environment.hpp"

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>

namespace gbrl {

/// The first fields of every saved environment state: {"format", "version", "id"}.
[[nodiscard]] inline nlohmann::json env_state_header(std::string_view format, int version, std::string_view id) {
    return {{"format", std::string(format)}, {"version", version}, {"id", std::string(id)}};
}

/// The generator's four words, as a saved state holds them.
[[nodiscard]] inline nlohmann::json rng_state_json(const rng& random) {
    const auto& words = random.state();
    return nlohmann::json::array({words[0], words[1], words[2], words[3]});
}

/// Reads one saved environment state strictly. The constructor checks that `saved` is an object with
/// exactly "format", "version", "id" and the given members, that format and id are the expected
/// strings and that version is exactly the expected integer; the read functions then take one field
/// each. Every failure is a gbrl::value_error beginning "<id>: saved state: " (or the `who` given)
/// and naming the field.
class env_state_reader {
  public:
    env_state_reader(const nlohmann::json& saved, std::string_view id, std::string_view format, int version,
                     std::initializer_list<const char*> members)
        : env_state_reader(saved, detail::concat(id, ": saved state"), id, format, version, members) {}

    /// The same with the messages' prefix given (a wrapper's "<id>: saved time-limit state").
    env_state_reader(const nlohmann::json& saved, std::string who, std::string_view id, std::string_view format,
                     int version, std::initializer_list<const char*> members)
        : saved_(saved), who_(std::move(who)) {
        check(saved.is_object(), "expected a JSON object, got ", detail::shown_value(saved));
        const auto saved_format = read<std::string>("format");
        check(saved_format == format, "field \"format\" is \"", saved_format, "\", not \"", format,
              "\" (a state of another kind of environment)");
        const auto saved_version = read<int>("version");
        check(saved_version == version, "field \"version\" is ", saved_version, "; this build reads version ", version);
        const auto saved_id = read<std::string>("id");
        check(saved_id == id, "field \"id\" is \"", saved_id, "\", the state of another environment");
        for (const char* member : members) (void)at(member);
        if (saved.size() == members.size() + 3) return;
        for (const auto& item : saved.items()) {
            bool known = item.key() == "format" || item.key() == "version" || item.key() == "id";
            for (const char* member : members) known = known || item.key() == member;
            check(known, "unknown field \"", item.key(), "\"");
        }
    }

    /// The field's value; a missing field is named.
    [[nodiscard]] const nlohmann::json& at(const char* name) const {
        const auto found = saved_.find(name);
        check(found != saved_.end(), "missing field \"", name, "\"");
        return *found;
    }

    /// The field as T, read exactly (detail::read_value).
    template <class T> [[nodiscard]] T read(const char* name) const { return read_as<T>(at(name), name); }

    /// A field of N finite doubles.
    template <std::size_t N> [[nodiscard]] std::array<double, N> read_finite(const char* name) const {
        return finite_array<N>(at(name), name);
    }
    template <std::size_t N>
    [[nodiscard]] std::array<double, N> finite_array(const nlohmann::json& value, const char* name) const {
        check(value.is_array() && value.size() == N, "field \"", name, "\" holds ", detail::shown_value(value),
              value.is_array() ? detail::concat(" of ", value.size(), " numbers") : std::string(), ", not ", N,
              " numbers");
        std::array<double, N> out{};
        for (std::size_t i = 0; i < N; ++i) {
            out[i] = read_as<double>(value[i], name, static_cast<std::int64_t>(i));
            check(std::isfinite(out[i]), "field \"", name, "\"[", i, "] is not finite (", out[i], ")");
        }
        return out;
    }

    /// A generator from a field of four uint64 words, not all zero (xoshiro's one state that never
    /// leaves zero, which no seed gives).
    [[nodiscard]] rng read_rng(const char* name) const {
        const nlohmann::json& value = at(name);
        check(value.is_array() && value.size() == 4, "field \"", name, "\" holds ", detail::shown_value(value),
              ", not the generator's 4 words");
        std::uint64_t words[4];
        bool any = false;
        for (std::size_t i = 0; i < 4; ++i) {
            words[i] = read_as<std::uint64_t>(value[i], name, static_cast<std::int64_t>(i));
            any = any || words[i] != 0;
        }
        check(any, "field \"", name, "\" holds four zero words, which is no state of the generator");
        rng out;
        out.set_state(words);
        return out;
    }

    /// An episode phase from its name ("not_started", "running", "finished").
    [[nodiscard]] detail::episode_phase read_phase(const char* name) const {
        const auto text = read<std::string>(name);
        for (const auto phase :
             {detail::episode_phase::not_started, detail::episode_phase::running, detail::episode_phase::finished})
            if (text == detail::phase_name(phase)) return phase;
        fail("field \"", name, "\" is \"", text, "\", not \"not_started\", \"running\" or \"finished\"");
    }

    /// Throws unless condition holds: "<who>: field \"name\" " followed by the parts.
    template <class... Parts> void require(bool condition, const char* name, Parts&&... parts) const {
        check(condition, "field \"", name, "\" ", std::forward<Parts>(parts)...);
    }

    /// Throws "<who>: " followed by the parts.
    template <class... Parts> [[noreturn]] void fail(Parts&&... parts) const {
        throw value_error(detail::concat(who_, ": ", std::forward<Parts>(parts)...));
    }

    [[nodiscard]] const std::string& who() const { return who_; }

  private:
    template <class... Parts> void check(bool condition, Parts&&... parts) const {
        if (!condition) fail(std::forward<Parts>(parts)...);
    }

    template <class T> T read_as(const nlohmann::json& value, const char* name, std::int64_t index = -1) const {
        try {
            return detail::read_value<T>(value, name, index);
        } catch (const model_file_error& failure) {
            fail(failure.what());
        }
    }

    const nlohmann::json& saved_;
    std::string who_;
};

namespace detail {

/// The format of the classic-control environments' saved states (CartPole, Acrobot, MountainCar,
/// MountainCarContinuous, Pendulum): {"format", "version": 1, "id", "phase", "state", "rng"}, state
/// the N doubles of Gymnasium's env.unwrapped.state (null before the first episode).
inline constexpr std::string_view k_classic_state_format = "gbrl.classic_control";
inline constexpr int k_classic_state_version = 1;

template <std::size_t N>
[[nodiscard]] nlohmann::json classic_state_to_json(std::string_view id, episode_phase phase,
                                                   const std::array<double, N>& state, const rng& random) {
    nlohmann::json out = env_state_header(k_classic_state_format, k_classic_state_version, id);
    out["phase"] = phase_name(phase);
    out["state"] = phase == episode_phase::not_started ? nlohmann::json() : nlohmann::json(state);
    out["rng"] = rng_state_json(random);
    return out;
}

/// Reads what classic_state_to_json() wrote into phase, state and random, which change only when all
/// of it is valid: a state of N finite doubles (null when not started), a known phase (`finished`
/// only where the environment can end its episodes itself), four generator words.
template <std::size_t N>
void classic_state_from_json(const nlohmann::json& saved, std::string_view id, bool can_finish, episode_phase& phase,
                             std::array<double, N>& state, rng& random) {
    const env_state_reader in(saved, id, k_classic_state_format, k_classic_state_version, {"phase", "state", "rng"});
    const episode_phase saved_phase = in.read_phase("phase");
    in.require(can_finish || saved_phase != episode_phase::finished, "phase",
               "is \"finished\", but this environment never ends an episode itself (a time limit does)");
    std::array<double, N> saved_state{};
    if (saved_phase == episode_phase::not_started)
        in.require(in.at("state").is_null(), "state", "holds ", shown_value(in.at("state")),
                   ", but an environment that has not started holds none (null)");
    else
        saved_state = in.read_finite<N>("state");
    const rng saved_random = in.read_rng("rng");
    phase = saved_phase;
    state = saved_state;
    random = saved_random;
}

} // namespace detail
} // namespace gbrl
