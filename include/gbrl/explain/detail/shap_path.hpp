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
#include <cstring>

namespace gbrl::detail {

/// Samples that walk a tree together.
inline constexpr int k_shap_lanes = 8;

/// One double per lane, as k_shap_lanes / Width parts of Width doubles. A part is a GCC and Clang
/// vector (vector_size) that the compiler maps onto one register of the function's instruction set:
/// Width 2 for SSE2, 4 for AVX2, 8 for AVX-512. A part wider than the registers made GCC go through
/// the stack (a vector of eight ran 5.2 s in AVX2 and 4.0 s in SSE2 on the benchmark's case, against
/// 1.5 s and 1.9 s with parts of their own width), so each variant takes its own Width. Width 1 is plain
/// doubles, for compilers without the extension. Parts are aligned like a double, so that path
/// positions stay small.
// GCC takes vector_size only from a constant it can see outside a template, hence one
// specialisation per width.
template <int Width> struct lane_part {
    static_assert(Width == 1, "vector lanes need GCC's vector extension");
    using type = double;
};
#if defined(__GNUC__)
template <> struct lane_part<2> {
    using type = double __attribute__((vector_size(2 * sizeof(double)), aligned(alignof(double))));
};
template <> struct lane_part<4> {
    using type = double __attribute__((vector_size(4 * sizeof(double)), aligned(alignof(double))));
};
template <> struct lane_part<8> {
    using type = double __attribute__((vector_size(8 * sizeof(double)), aligned(alignof(double))));
};
#endif

template <int Width> struct lane_doubles {
    static constexpr int n_parts = k_shap_lanes / Width;
    using part = typename lane_part<Width>::type;
    part parts[n_parts] = {};

    /// From and to k_shap_lanes doubles in memory.
    GBRL_SHAP_INLINE void load(const double* values) { std::memcpy(parts, values, sizeof parts); }
    GBRL_SHAP_INLINE void store(double* values) const { std::memcpy(values, parts, sizeof parts); }
    GBRL_SHAP_INLINE void fill(double value) {
        for (part& p : parts) p = part{} + value;
    }
    /// Per lane, a where mask is nonzero, else b.
    GBRL_SHAP_INLINE void select_nonzero(const lane_doubles& mask, const lane_doubles& a, const lane_doubles& b) {
        for (int k = 0; k < n_parts; ++k) parts[k] = mask.parts[k] != 0 ? a.parts[k] : b.parts[k];
    }

#define GBRL_SHAP_LANE_OP(op)                                                                                          \
    friend GBRL_SHAP_INLINE lane_doubles operator op(lane_doubles a, const lane_doubles& b) {                          \
        for (int k = 0; k < n_parts; ++k) a.parts[k] = a.parts[k] op b.parts[k];                                       \
        return a;                                                                                                      \
    }                                                                                                                  \
    friend GBRL_SHAP_INLINE lane_doubles operator op(lane_doubles a, double b) {                                       \
        for (int k = 0; k < n_parts; ++k) a.parts[k] = a.parts[k] op b;                                                \
        return a;                                                                                                      \
    }                                                                                                                  \
    GBRL_SHAP_INLINE lane_doubles& operator op##=(const lane_doubles& b) {                                             \
        for (int k = 0; k < n_parts; ++k) parts[k] = parts[k] op b.parts[k];                                           \
        return *this;                                                                                                  \
    }                                                                                                                  \
    GBRL_SHAP_INLINE lane_doubles& operator op##=(double b) {                                                          \
        for (int k = 0; k < n_parts; ++k) parts[k] = parts[k] op b;                                                    \
        return *this;                                                                                                  \
    }
    GBRL_SHAP_LANE_OP(+)
    GBRL_SHAP_LANE_OP(-)
    GBRL_SHAP_LANE_OP(*)
#undef GBRL_SHAP_LANE_OP
};

/// The widths the walks are compiled for: one register of SSE2 (the x86-64 baseline; plain doubles
/// without the extension), AVX2 and AVX-512.
#if defined(__GNUC__) && !defined(GBRL_SHAP_PLAIN_LANES)
inline constexpr int k_baseline_lane_width = 2;
#else
inline constexpr int k_baseline_lane_width = 1;
#endif
inline constexpr int k_avx2_lane_width = 4;
inline constexpr int k_avx512_lane_width = 8;

/// One feature of the unique path. Position 0 of every path is a placeholder with feature -1, so
/// that the weights at position k count the subsets of size k of the real features.
/// \tparam Lanes a lane_doubles.
template <class Lanes> struct path_position {
    std::int32_t feature = -1;
    double zero = 1; ///< product of the cover fractions of the path's splits on this feature
    Lanes one{};     ///< per lane: 1 where the sample takes all those splits' path branches, else 0
    Lanes weight{};  ///< per lane: w of the subsets of this size (by position, not by feature)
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
template <class Lanes>
GBRL_SHAP_INLINE void extend_path(path_position<Lanes>* path, int length, double zero, const Lanes& one,
                                  std::int32_t feature) {
    path_position<Lanes>& last = path[length];
    last.feature = feature;
    last.zero = zero;
    last.one = one;
    last.weight.fill(length == 0 ? 1.0 : 0.0);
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
template <class Lanes> GBRL_SHAP_INLINE void unwind_path(path_position<Lanes>* path, int length, int index) {
    const Lanes one = path[index].one;
    const double zero = path[index].zero;
    const double not_followed = zero != 0 ? length / zero : 0.0;
    const double back = zero * reciprocal(length);
    Lanes next = path[length - 1].weight;
    for (int j = length - 2; j >= 0; --j) {
        const Lanes kept = path[j].weight;
        const Lanes followed = next * (length * reciprocal(j + 1));
        next = kept - followed * (back * (length - 1 - j));
        path[j].weight.select_nonzero(one, followed, kept * (not_followed * reciprocal(length - 1 - j)));
    }
    for (int j = index; j < length - 1; ++j) {
        path[j].feature = path[j + 1].feature;
        path[j].zero = path[j + 1].zero;
        path[j].one = path[j + 1].one;
    }
}

/// Per lane, sum(UNWIND(path, index).w) * (one - zero) for the lanes that follow position index
/// (one fraction 1), without changing the path: the weight a leaf gives that feature, before its value.
template <class Lanes>
GBRL_SHAP_INLINE void unwound_weight_followed(const path_position<Lanes>* path, int length, int index, Lanes& out) {
    const double zero = path[index].zero;
    const double back = zero * reciprocal(length);
    Lanes next = path[length - 1].weight;
    Lanes total{};
    for (int j = length - 2; j >= 0; --j) {
        const Lanes weight = next * (length * reciprocal(j + 1));
        total += weight;
        next = path[j].weight - weight * (back * (length - 1 - j));
    }
    out = total * (1 - zero);
}

/// The same for the lanes that do not follow a position (one fraction 0): sum(UNWIND.w) is then
/// length / zero * sum_j w_j / (length - 1 - j), and (one - zero) = -zero cancels the division, so
/// it is one value per lane for all such positions, whatever their zero fractions.
template <class Lanes>
GBRL_SHAP_INLINE void unwound_weight_not_followed(const path_position<Lanes>* path, int length, Lanes& out) {
    out = Lanes{};
    for (int j = length - 2; j >= 0; --j) out += path[j].weight * (-length * reciprocal(length - 1 - j));
}

} // namespace gbrl::detail
