#pragma once
// Gymnasium 0.29.1's heuristic(env, s) for the lunar lander: a hand-written controller that points the
// lander towards the helipad, holds a hover height proportional to its horizontal offset, and after
// touchdown only brakes the fall. It needs no Box2D: it reads the observation alone.

#include <array>
#include <cmath>

namespace gbrl::lunar {

/// The two quantities the heuristic steers by, computed in double from the float observation as NumPy
/// 1.x computes them (a float32 scalar times a Python float is a float64).
struct heuristic_targets {
    double angle_todo = 0;
    double hover_todo = 0;
};

[[nodiscard]] inline heuristic_targets heuristic_targets_of(const std::array<float, 8>& s) {
    double angle_targ = s[0] * 0.5 + s[2] * 1.0; // angle should point towards the centre
    if (angle_targ > 0.4) angle_targ = 0.4;      // more than 0.4 radians (22 degrees) is bad
    if (angle_targ < -0.4) angle_targ = -0.4;
    const double hover_targ = 0.55 * std::fabs(double{s[0]}); // target height grows with the offset
    heuristic_targets out;
    out.angle_todo = (angle_targ - s[4]) * 0.5 - (s[5]) * 1.0;
    out.hover_todo = (hover_targ - s[1]) * 0.5 - (s[3]) * 0.5;
    if (s[6] != 0 || s[7] != 0) { // legs have contact: only reduce the fall speed
        out.angle_todo = 0;
        out.hover_todo = -(s[3]) * 0.5;
    }
    return out;
}

/// The heuristic's discrete action (LunarLander-v2): 2 main engine, 3 right engine, 1 left engine, 0
/// nothing.
[[nodiscard]] inline int heuristic_action(const std::array<float, 8>& s) {
    const heuristic_targets t = heuristic_targets_of(s);
    if (t.hover_todo > std::fabs(t.angle_todo) && t.hover_todo > 0.05) return 2;
    if (t.angle_todo < -0.05) return 3;
    if (t.angle_todo > +0.05) return 1;
    return 0;
}

/// The heuristic's continuous action (LunarLanderContinuous-v2): clip([hover_todo * 20 - 1,
/// -angle_todo * 20], -1, 1), as the float32 action the environment receives.
[[nodiscard]] inline std::array<float, 2> heuristic_continuous_action(const std::array<float, 8>& s) {
    const heuristic_targets t = heuristic_targets_of(s);
    const auto clip = [](double v) { return v < -1 ? -1.0 : (v > 1 ? 1.0 : v); };
    return {static_cast<float>(clip(t.hover_todo * 20 - 1)), static_cast<float>(clip(-t.angle_todo * 20))};
}

} // namespace gbrl::lunar
