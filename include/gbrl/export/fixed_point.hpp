#pragma once
// The fixed-point format of the C export: how inputs, thresholds, leaves and the bias become
// integers, and what that costs in accuracy.
//
// Inputs. Numeric feature f is passed as an int32 q in [-(2^31 - 1), 2^31 - 1] standing for
// x' = fl(q * 2^-s_f), the float nearest to q * 2^-s_f (that value itself where |q| < 2^24).
//
// Thresholds. A split "x > t" becomes "q > T" with T the largest q of that range with
// fl(q * 2^-s) <= t (INT32_MIN where there is none). fl is monotone, so for every q of the range
// q > T exactly when x' > t: the fixed-point predict takes, tree by tree, the leaf the float model
// takes for x'. Where |t| * 2^s < 2^24 this is T = floor(t * 2^s).
//
// Leaves and bias. v becomes round(v * 2^L) (int32 leaves, int64 bias), each within half a quantum
// 2^-(L+1) of v; the sum of bias and n_trees leaves is exact in int64. So the output, read as
// out * 2^-L, is within (n_trees + 1) * 2^-(L+1) of the exact sum of the float model's bias and
// leaves for x', and within that plus the float model's own rounding of its sum of the library's
// predict on x'.
//
// From a float x to q (to_fixed_input, also generated as <prefix>_to_fixed): q = x * 2^s rounded
// half away from zero and saturated to the range. Unsaturated, |x' - x| <= 2^-(s+1), and x' = q * 2^-s
// exactly (where |q| >= 2^24 the float x is itself a multiple of 2^-s, so q * 2^-s = x); a split on f
// then decides as the float model does on x unless its threshold lies in [min(x, x'), max(x, x')).
// With the automatic scales every threshold lies within 2^30 * 2^-s, so saturation, which happens only
// beyond (2^31 - 1) * 2^-s, never changes a decision.

#include "gbrl/core/config.hpp"
#include "gbrl/core/error.hpp"

#include <cmath>
#include <cstdint>
#include <limits>

namespace gbrl {

/// Input scales accepted: q = x * 2^s with s in this range.
inline constexpr int k_min_fraction_bits = -32;
inline constexpr int k_max_fraction_bits = 32;
/// Largest output scale L: the bias may use up to 2^62 of the int64 sum, the trees the rest.
inline constexpr int k_max_output_fraction_bits = 62;
/// Inputs are in [-k_fixed_input_max, k_fixed_input_max]; INT32_MIN is left out so that "q > T" has a
/// T for "every input goes right" (T = INT32_MIN) as well as for "none does" (T = INT32_MAX).
inline constexpr std::int32_t k_fixed_input_max = std::numeric_limits<std::int32_t>::max();
/// Input scale of a feature that no split tests (any scale would do).
inline constexpr int k_unused_feature_fraction_bits = 16;

/// x' = fl(q * 2^-s): the float the fixed-point input q stands for. The product is exact in double
/// (|q| < 2^31, a power-of-two scale), so this rounds once, to nearest.
inline float fixed_input_value(std::int64_t q, int fraction_bits) {
    return static_cast<float>(std::ldexp(static_cast<double>(q), -fraction_bits));
}

/// T: the largest q in [-k_fixed_input_max, k_fixed_input_max] with fl(q * 2^-s) <= threshold, or
/// INT32_MIN where every q of the range is above. Binary search: the predicate is monotone in q.
inline std::int32_t fixed_threshold(float threshold, int fraction_bits) {
    const auto at_most = [&](std::int64_t q) { return fixed_input_value(q, fraction_bits) <= threshold; };
    std::int64_t low = -k_fixed_input_max; // invariant: at_most(low)
    std::int64_t high = k_fixed_input_max; // invariant: !at_most(high) (checked first)
    if (!at_most(low)) return std::numeric_limits<std::int32_t>::min();
    if (at_most(high)) return k_fixed_input_max;
    while (high - low > 1) {
        const std::int64_t middle = low + (high - low) / 2;
        (at_most(middle) ? low : high) = middle;
    }
    return static_cast<std::int32_t>(low);
}

/// round(x * 2^s), halves away from zero, saturated to [-k_fixed_input_max, k_fixed_input_max];
/// NaN gives -k_fixed_input_max. Exactly what the generated <prefix>_to_fixed computes (it works on
/// the float's bits with integer operations, for processors without a floating-point unit).
inline std::int32_t to_fixed_input(float x, int fraction_bits) {
    if (std::isnan(x)) return -k_fixed_input_max;
    const double scaled = std::ldexp(static_cast<double>(x), fraction_bits); // exact: x has 24 bits
    const double limit = k_fixed_input_max;
    if (scaled >= limit) return k_fixed_input_max;
    if (scaled <= -limit) return -k_fixed_input_max;
    return static_cast<std::int32_t>(std::round(scaled)); // std::round: halves away from zero
}

/// The automatic s for a feature whose thresholds reach max_abs_threshold in magnitude: the largest s
/// in [k_min_fraction_bits, k_max_fraction_bits] with max_abs_threshold * 2^s <= 2^30.
inline int automatic_input_fraction_bits(double max_abs_threshold) {
    int bits = k_max_fraction_bits;
    while (bits > k_min_fraction_bits && std::ldexp(max_abs_threshold, bits) > std::ldexp(1.0, 30)) --bits;
    return bits;
}

/// L such that every leaf v (|v| <= max_abs_leaf) has round(v * 2^L) within int32 and the bias
/// (|b| <= max_abs_bias) has |b| * 2^L <= 2^62: then bias plus fewer than 2^31 leaves never overflow
/// the int64 sum.
inline bool output_fraction_bits_fit(int bits, double max_abs_leaf, double max_abs_bias) {
    return std::ldexp(max_abs_leaf, bits) <= static_cast<double>(std::numeric_limits<std::int32_t>::max()) &&
           std::ldexp(max_abs_bias, bits) <= std::ldexp(1.0, 62);
}

/// The largest L (at most k_max_output_fraction_bits) that fits, as output_fraction_bits_fit says.
inline int automatic_output_fraction_bits(double max_abs_leaf, double max_abs_bias) {
    int bits = k_max_output_fraction_bits;
    // Floats stay below 2^128, so some L above -200 always fits.
    while (!output_fraction_bits_fit(bits, max_abs_leaf, max_abs_bias)) --bits;
    return bits;
}

/// A leaf in units of 2^-L: round(v * 2^L), halves away from zero (the product is exact in double).
inline std::int32_t fixed_leaf(float value, int output_fraction_bits) {
    return static_cast<std::int32_t>(std::round(std::ldexp(static_cast<double>(value), output_fraction_bits)));
}

/// The bias in units of 2^-L.
inline std::int64_t fixed_bias(float value, int output_fraction_bits) {
    return static_cast<std::int64_t>(std::round(std::ldexp(static_cast<double>(value), output_fraction_bits)));
}

/// The worst-case distance, in the outputs' own units, between out * 2^-L and the exact sum of the
/// float model's bias and leaves for the same decisions: half a quantum for the bias and for each tree.
inline double fixed_output_error_bound(index_t n_trees, int output_fraction_bits) {
    return static_cast<double>(n_trees + 1) * std::ldexp(0.5, -output_fraction_bits);
}

} // namespace gbrl
