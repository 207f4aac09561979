#pragma once
// An environment whose observation turns NaN at a chosen moment, for the messages that name where a
// bad observation came from: the copy, the column, the step of its episode and the training step.

#include <gbrl/rl/envs/environment.hpp>
#include <gbrl/rl/envs/spaces.hpp>

#include <array>
#include <cstdint>
#include <limits>
#include <string_view>

namespace gbrl_test {

/// Two numeric columns, two actions, episodes of 1000 steps. The copy reset with seed `bad_seed`
/// returns NaN in column 1 at step `bad_step` of its first episode (0: from reset itself).
struct nan_env {
    static constexpr std::string_view k_id = "NaNAt-v0";
    using observation_type = std::array<float, 2>;
    using action_type = int;

    std::uint64_t bad_seed = 1;
    int bad_step = 3;

    [[nodiscard]] static gbrl::discrete_space action_space() { return {2}; }
    [[nodiscard]] static gbrl::box_space observation_space() { return {{-10, -10}, {10, 10}, {2}}; }

    observation_type reset(std::uint64_t seed) {
        bad_ = seed == bad_seed;
        return reset();
    }
    observation_type reset() {
        step_ = 0;
        return observation();
    }
    gbrl::step_result<observation_type> step(int action) {
        ++step_;
        const bool done = step_ >= 1000;
        return {observation(), action == 1 ? 1.0 : 0.0, done, false};
    }

  private:
    [[nodiscard]] observation_type observation() const {
        const float second = bad_ && step_ == bad_step ? std::numeric_limits<float>::quiet_NaN() : 0.5f;
        return {static_cast<float>(step_ % 7) / 7.0f, second};
    }
    bool bad_ = false;
    int step_ = 0;
};

} // namespace gbrl_test
