#pragma once
// The lunar lander's rules without the physics: Gymnasium 0.29.1's constants, the terrain from its
// random heights, the engines' impulses, the observation, the shaping and the reward. Everything here
// is plain arithmetic in double on the float32 values Box2D holds, grouped as Gymnasium groups it, so
// that recorded states give back the recorded observations and rewards bit for bit; the Box2D world
// that moves the bodies is in physics.hpp.

#include <array>
#include <cmath>
#include <cstddef>

namespace gbrl::lunar {

// ---------------------------------------------------------------------------------------- constants
// Gymnasium's lunar_lander.py, default arguments (gravity -10, no wind). Lengths in pixels are divided
// by k_scale to give Box2D's metres, as Gymnasium does.

inline constexpr double k_fps = 50;
inline constexpr double k_scale = 30.0;
inline constexpr double k_main_engine_power = 13.0;
inline constexpr double k_side_engine_power = 0.6;
inline constexpr double k_initial_random = 1000.0;
inline constexpr double k_gravity = -10.0;
/// The lander's hull in pixels, in Gymnasium's order (Box2D reorders it into its convex hull).
inline constexpr std::array<std::array<double, 2>, 6> k_lander_poly = {
    {{-14, +17}, {-17, 0}, {-17, -10}, {+17, -10}, {+17, 0}, {+14, +17}}};
inline constexpr double k_leg_away = 20;
inline constexpr double k_leg_down = 18;
inline constexpr double k_leg_w = 2;
inline constexpr double k_leg_h = 8;
inline constexpr double k_leg_spring_torque = 40;
inline constexpr double k_side_engine_height = 14.0;
inline constexpr double k_side_engine_away = 12.0;
inline constexpr double k_main_engine_y_location = 4;
inline constexpr double k_viewport_w = 600;
inline constexpr double k_viewport_h = 400;
/// The world's width and height in metres: 20 and 13.333333333333334.
inline constexpr double k_w = k_viewport_w / k_scale;
inline constexpr double k_h = k_viewport_h / k_scale;
/// Terrain: 11 chunk edges (10 edges of ground between them) from 12 random heights.
inline constexpr std::size_t k_chunks = 11;
inline constexpr double k_helipad_y = k_h / 4;
inline constexpr double k_helipad_x1 = k_w / (k_chunks - 1) * (k_chunks / 2 - 1);
inline constexpr double k_helipad_x2 = k_w / (k_chunks - 1) * (k_chunks / 2 + 1);
/// Box2D's step: 1/50 s, 6 * 30 velocity and 2 * 30 position iterations.
inline constexpr int k_velocity_iterations = 6 * 30;
inline constexpr int k_position_iterations = 2 * 30;

/// The random heights of one terrain: Gymnasium's uniform(0, H/2, size=12).
using height_draws = std::array<double, k_chunks + 1>;
/// The smoothed heights of the 11 chunk edges (the ground's vertices are (chunk_x(i), smooth_y[i])).
using smooth_heights = std::array<double, k_chunks>;

/// x of chunk edge i: W / (CHUNKS - 1) * i (2.0 * i).
[[nodiscard]] constexpr double chunk_x(std::size_t i) { return k_w / (k_chunks - 1) * static_cast<double>(i); }

/// The heights after the five chunks around the helipad were set to helipad_y (indices 3 to 7).
[[nodiscard]] inline height_draws flattened_heights(const height_draws& draws) {
    height_draws height = draws;
    for (std::size_t i = k_chunks / 2 - 2; i <= k_chunks / 2 + 2; ++i) height[i] = k_helipad_y;
    return height;
}

/// smooth_y[i] = 0.33 * (height[i - 1] + height[i] + height[i + 1]) for i = 0..10, where height[-1] is
/// Python's wrap-around, height[11]: the 12th height is used twice, and the factor is 0.33, not 1/3.
[[nodiscard]] inline smooth_heights smoothed_heights(const height_draws& draws) {
    const height_draws height = flattened_heights(draws);
    smooth_heights smooth{};
    for (std::size_t i = 0; i < k_chunks; ++i) {
        const double before = i == 0 ? height[k_chunks] : height[i - 1];
        smooth[i] = 0.33 * (before + height[i] + height[i + 1]);
    }
    return smooth;
}

// ------------------------------------------------------------------------------------------- bodies

/// One body as Box2D holds it (float32): the origin (not the centre of mass), the angle in radians,
/// the centre of mass's linear velocity and the angular velocity.
struct body_state {
    float x = 0, y = 0, angle = 0, vx = 0, vy = 0, omega = 0;

    friend bool operator==(const body_state&, const body_state&) = default;
    [[nodiscard]] std::array<float, 6> values() const { return {x, y, angle, vx, vy, omega}; }
    [[nodiscard]] static body_state of(const std::array<float, 6>& v) { return {v[0], v[1], v[2], v[3], v[4], v[5]}; }
};

/// The lander and its two legs; legs[0] is Gymnasium's legs[0], the leg on the +x side (i = -1).
struct bodies {
    body_state lander;
    std::array<body_state, 2> legs;

    friend bool operator==(const bodies&, const bodies&) = default;
};

/// Where reset() creates the bodies, at rest: the lander at (W/2, H), legs[0] at (W/2 + 20/30, H) with
/// angle -0.05, legs[1] at (W/2 - 20/30, H) with angle +0.05.
[[nodiscard]] inline bodies created_bodies() {
    bodies out;
    out.lander = {
        static_cast<float>(k_viewport_w / k_scale / 2), static_cast<float>(k_viewport_h / k_scale), 0, 0, 0, 0};
    for (int k = 0; k < 2; ++k) {
        const int i = k == 0 ? -1 : +1;
        out.legs[static_cast<std::size_t>(k)] = {
            static_cast<float>(k_viewport_w / k_scale / 2 - i * k_leg_away / k_scale),
            static_cast<float>(k_viewport_h / k_scale),
            static_cast<float>(i * 0.05),
            0,
            0,
            0};
    }
    return out;
}

// ------------------------------------------------------------------------------------------ engines

/// What an action asks of the engines: the main engine's power (0 when off, else 0.5 to 1) and the side
/// engines' (0 when off, else 0.5 to 1) with their direction (-1 left engine, +1 right engine).
struct throttle {
    double m_power = 0;
    double s_power = 0;
    double direction = 0;
};

/// Discrete actions: 0 nothing, 1 left orientation engine, 2 main engine, 3 right orientation engine.
[[nodiscard]] inline throttle throttle_of_discrete(int action) {
    throttle out;
    if (action == 2) out.m_power = 1.0;
    if (action == 1 || action == 3) {
        out.direction = action - 2;
        out.s_power = 1.0;
    }
    return out;
}

/// Continuous actions [main, lateral], already clipped to [-1, 1]: main > 0 fires the main engine at
/// (clip(main, 0, 1) + 1) / 2; |lateral| > 0.5 fires a side engine at clip(|lateral|, 0.5, 1) in
/// direction sign(lateral). NumPy 1.x promotes the float32 components to double here.
[[nodiscard]] inline throttle throttle_of_continuous(float main, float lateral) {
    throttle out;
    if (main > 0.0f) out.m_power = (std::fmin(std::fmax(double{main}, 0.0), 1.0) + 1.0) * 0.5;
    if (std::fabs(lateral) > 0.5f) {
        out.direction = lateral > 0 ? 1.0 : -1.0;
        out.s_power = std::fmin(std::fmax(std::fabs(double{lateral}), 0.5), 1.0);
    }
    return out;
}

/// Gymnasium's np.clip(action, -1, +1).astype(np.float32).
[[nodiscard]] inline std::array<float, 2> clipped_action(float main, float lateral) {
    return {std::fmin(std::fmax(main, -1.0f), 1.0f), std::fmin(std::fmax(lateral, -1.0f), 1.0f)};
}

/// One linear impulse on the lander: (ix, iy) applied at the world point (px, py), in double; Box2D
/// receives them as floats.
struct impulse {
    double ix = 0, iy = 0, px = 0, py = 0;
};

/// The impulses of one step, from the lander's origin and angle before the step, the throttle and the
/// two uniform(-1, 1) numbers the step drew (the dispersion is each divided by 30).
struct engine_impulses {
    bool main = false;
    impulse main_impulse;
    bool side = false;
    impulse side_impulse;
};

[[nodiscard]] inline engine_impulses impulses_of(double x, double y, double angle, const throttle& power,
                                                 const std::array<double, 2>& uniform) {
    const double tip0 = std::sin(angle), tip1 = std::cos(angle);
    const double side0 = -tip1, side1 = tip0;
    const double d0 = uniform[0] / k_scale, d1 = uniform[1] / k_scale;
    engine_impulses out;
    if (power.m_power > 0) {
        const double ox = tip0 * (k_main_engine_y_location / k_scale + 2 * d0) + side0 * d1;
        const double oy = -tip1 * (k_main_engine_y_location / k_scale + 2 * d0) - side1 * d1;
        out.main = true;
        out.main_impulse = {-ox * k_main_engine_power * power.m_power, -oy * k_main_engine_power * power.m_power,
                            x + ox, y + oy};
    }
    if (power.s_power > 0) {
        const double ox = tip0 * d0 + side0 * (3 * d1 + power.direction * k_side_engine_away / k_scale);
        const double oy = -tip1 * d0 - side1 * (3 * d1 + power.direction * k_side_engine_away / k_scale);
        out.side = true;
        // 17 (the hull's half width), not SIDE_ENGINE_HEIGHT, in x: Gymnasium's own quirk, kept.
        out.side_impulse = {-ox * k_side_engine_power * power.s_power, -oy * k_side_engine_power * power.s_power,
                            x + ox - tip0 * 17 / k_scale, y + oy + tip1 * k_side_engine_height / k_scale};
    }
    return out;
}

// ------------------------------------------------------------------------------ observation, reward

/// The observation in double, before Gymnasium's float32 cast: position relative to the helipad, scaled
/// velocities, angle, scaled angular velocity and the two legs' ground contact flags.
[[nodiscard]] inline std::array<double, 8> observation_of(const body_state& lander, bool contact0, bool contact1) {
    const double x = lander.x, y = lander.y, vx = lander.vx, vy = lander.vy;
    return {(x - k_viewport_w / k_scale / 2) / (k_viewport_w / k_scale / 2),
            (y - (k_helipad_y + k_leg_down / k_scale)) / (k_viewport_h / k_scale / 2),
            vx * (k_viewport_w / k_scale / 2) / k_fps,
            vy * (k_viewport_h / k_scale / 2) / k_fps,
            double{lander.angle},
            20.0 * double{lander.omega} / k_fps,
            contact0 ? 1.0 : 0.0,
            contact1 ? 1.0 : 0.0};
}

[[nodiscard]] inline std::array<float, 8> to_float_observation(const std::array<double, 8>& state) {
    std::array<float, 8> out{};
    for (std::size_t i = 0; i < 8; ++i) out[i] = static_cast<float>(state[i]);
    return out;
}

/// Gymnasium's shaping of the double observation: closer, slower and more level is better, each leg on
/// the ground +10.
[[nodiscard]] inline double shaping_of(const std::array<double, 8>& s) {
    return -100 * std::sqrt(s[0] * s[0] + s[1] * s[1]) - 100 * std::sqrt(s[2] * s[2] + s[3] * s[3]) -
           100 * std::fabs(s[4]) + 10 * s[6] + 10 * s[7];
}

/// A step's reward and termination.
struct reward_result {
    double reward = 0;
    bool terminated = false;
};

/// shaping - prev_shaping (0 when there is none, the reset's own step), less 0.3 per unit of main and
/// 0.03 per unit of side power; -100 and terminated when the lander body touched the ground or
/// |s[0]| >= 1; +100 and terminated when the lander is asleep (this overrides).
[[nodiscard]] inline reward_result reward_of(double shaping, const double* prev_shaping, const throttle& power,
                                             double s0, bool game_over, bool awake) {
    double reward = 0;
    if (prev_shaping != nullptr) reward = shaping - *prev_shaping;
    reward -= power.m_power * 0.30;
    reward -= power.s_power * 0.03;
    bool terminated = false;
    if (game_over || std::fabs(s0) >= 1.0) {
        terminated = true;
        reward = -100;
    }
    if (!awake) {
        terminated = true;
        reward = +100;
    }
    return {reward, terminated};
}

} // namespace gbrl::lunar
