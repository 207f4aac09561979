#pragma once
// The unique path of path-dependent TreeSHAP (Lundberg, Erion and Lee 2018, "Consistent
// individualized feature attribution for tree ensembles", Algorithm 2): the features met from the
// root to the current node, each once, with the fraction of training rows that followed the path
// through that feature's splits (zero fraction), whether the explained sample followed it too (one
// fraction), and the weights w_k of the permutations in which k of the path's features are known.
// Extending by a feature and unwinding one are the polynomial-time updates of those weights.
//
// Several samples walk a tree together, in lanes. The walk visits every node whatever the sample
// (both children of every split are entered), and the path's features and zero fractions depend on
// the node alone; only the one fractions and the weights are the sample's. So each position of the
// path holds one feature and zero fraction and k_shap_lanes ones and weights, and every update is a
// loop over lanes that the compiler vectorises. In path-dependent SHAP a one fraction is an
// indicator, exactly 0 or 1, which the updates below rely on.
//
// The paper's divisions by small integers are multiplications by reciprocals from a table, and the
// division by a zero fraction is made once per update instead of once per weight.

#include "gbrl/core/config.hpp"
#include "gbrl/explain/detail/shap_isa.hpp"

#include <array>
#include <cstdint>

namespace gbrl::detail {

/// Samples that walk a tree together.
inline constexpr int k_shap_lanes = 8;

// Defining GBRL_SHAP_PLAIN_LANES before including gbrl takes the plain-array lanes, to test them.
#if defined(__GNUC__) && !defined(GBRL_SHAP_PLAIN_LANES)
/// One double per lane, as one vector: GCC and Clang compile its arithmetic to the widest registers
/// the function's instruction set has (four SSE2 operations, or one AVX-512 operation), where loops
/// over lanes were left scalar. Aligned like a double, so that path positions stay small.
using lane_doubles = double __attribute__((vector_size(k_shap_lanes * sizeof(double)), aligned(alignof(double))));
// Lane vectors are passed by reference and never returned, so that no function's calling
// convention depends on the instruction set (GCC warns where it would).
GBRL_SHAP_INLINE void set_lanes(lane_doubles& out, double value) { out = lane_doubles{} + value; }
/// Per lane, a where mask is nonzero, else b.
GBRL_SHAP_INLINE void select_nonzero(lane_doubles& out, const lane_doubles& mask, const lane_doubles& a,
                                     const lane_doubles& b) {
    out = mask != 0 ? a : b;
}
#else
/// The same as a plain array where the compiler has no vector extension.
struct lane_doubles {
    double v[k_shap_lanes] = {};
    double& operator[](int s) { return v[s]; }
    double operator[](int s) const { return v[s]; }
#define GBRL_SHAP_LANE_OP(op)                                                                                          \
    friend lane_doubles operator op(lane_doubles a, lane_doubles b) {                                                  \
        for (int s = 0; s < k_shap_lanes; ++s) a.v[s] = a.v[s] op b.v[s];                                              \
        return a;                                                                                                      \
    }                                                                                                                  \
    friend lane_doubles operator op(lane_doubles a, double b) {                                                        \
        for (int s = 0; s < k_shap_lanes; ++s) a.v[s] = a.v[s] op b;                                                   \
        return a;                                                                                                      \
    }                                                                                                                  \
    lane_doubles& operator op##=(lane_doubles b) { return *this = *this op b; }                                        \
    lane_doubles& operator op##=(double b) { return *this = *this op b; }
    GBRL_SHAP_LANE_OP(+)
    GBRL_SHAP_LANE_OP(-)
    GBRL_SHAP_LANE_OP(*)
#undef GBRL_SHAP_LANE_OP
};
inline void set_lanes(lane_doubles& out, double value) {
    for (double& v : out.v) v = value;
}
inline void select_nonzero(lane_doubles& out, const lane_doubles& mask, const lane_doubles& a, const lane_doubles& b) {
    for (int s = 0; s < k_shap_lanes; ++s) out.v[s] = mask.v[s] != 0 ? a.v[s] : b.v[s];
}
#endif

/// One feature of the unique path. Position 0 of every path is a placeholder with feature -1, so
/// that the weights at position k count the subsets of size k of the real features.
struct path_position {
    std::int32_t feature = -1;
    double zero = 1;       ///< product of the cover fractions of the path's splits on this feature
    lane_doubles one{};    ///< per lane: 1 where the sample takes all those splits' path branches, else 0
    lane_doubles weight{}; ///< per lane: w of the subsets of this size (by position, not by feature)
};

/// 1 / k for the path lengths that occur (at most k_max_tree_depth + 1 positions).
inline constexpr std::array<double, k_max_tree_depth + 3> k_reciprocal = [] {
    std::array<double, k_max_tree_depth + 3> table{};
    for (std::size_t k = 1; k < table.size(); ++k) table[k] = 1.0 / static_cast<double>(k);
    return table;
}();

GBRL_SHAP_INLINE double reciprocal(int k) { return k_reciprocal[static_cast<std::size_t>(k)]; }

/// EXTEND: appends feature with its zero fraction and the lanes' one fractions to the path of
/// `length` positions (length + 1 after).
GBRL_SHAP_INLINE void extend_path(path_position* path, int length, double zero, const lane_doubles& one,
                                  std::int32_t feature) {
    path_position& last = path[length];
    last.feature = feature;
    last.zero = zero;
    last.one = one;
    set_lanes(last.weight, length == 0 ? 1.0 : 0.0);
    const double inverse = reciprocal(length + 1);
    for (int i = length - 1; i >= 0; --i) {
        path[i + 1].weight += one * path[i].weight * ((i + 1) * inverse);
        path[i].weight *= zero * (length - i) * inverse;
    }
}

/// UNWIND: removes position `index` from the path of `length` positions, undoing its EXTEND (the
/// weights do not depend on the order the features were added). A lane whose one fraction there is
/// 0 divides by the zero fraction; where that is 0 too, the lane's weights are all 0 already (the
/// subtree contributes nothing to it), and stay 0.
GBRL_SHAP_INLINE void unwind_path(path_position* path, int length, int index) {
    const lane_doubles one = path[index].one;
    const double zero = path[index].zero;
    const double not_followed = zero != 0 ? length / zero : 0.0;
    const double back = zero * reciprocal(length);
    lane_doubles next = path[length - 1].weight;
    for (int j = length - 2; j >= 0; --j) {
        const lane_doubles kept = path[j].weight;
        const lane_doubles followed = next * (length * reciprocal(j + 1));
        next = kept - followed * (back * (length - 1 - j));
        select_nonzero(path[j].weight, one, followed, kept * (not_followed * reciprocal(length - 1 - j)));
    }
    for (int j = index; j < length - 1; ++j) {
        path[j].feature = path[j + 1].feature;
        path[j].zero = path[j + 1].zero;
        path[j].one = path[j + 1].one;
    }
}

/// Per lane, sum(UNWIND(path, index).w) * (one - zero) for the lanes that follow position index
/// (one fraction 1), without changing the path: the weight a leaf gives that feature, before its value.
GBRL_SHAP_INLINE void unwound_weight_followed(const path_position* path, int length, int index, lane_doubles& out) {
    const double zero = path[index].zero;
    const double back = zero * reciprocal(length);
    lane_doubles next = path[length - 1].weight;
    lane_doubles total{};
    for (int j = length - 2; j >= 0; --j) {
        const lane_doubles weight = next * (length * reciprocal(j + 1));
        total += weight;
        next = path[j].weight - weight * (back * (length - 1 - j));
    }
    out = total * (1 - zero);
}

/// The same for the lanes that do not follow a position (one fraction 0): sum(UNWIND.w) is then
/// length / zero * sum_j w_j / (length - 1 - j), and (one - zero) = -zero cancels the division, so
/// it is one value per lane for all such positions, whatever their zero fractions.
GBRL_SHAP_INLINE void unwound_weight_not_followed(const path_position* path, int length, lane_doubles& out) {
    out = lane_doubles{};
    for (int j = length - 2; j >= 0; --j) out += path[j].weight * (-length * reciprocal(length - 1 - j));
}

} // namespace gbrl::detail
