#pragma once
// The unique path of path-dependent TreeSHAP (Lundberg, Erion and Lee 2018, "Consistent
// individualized feature attribution for tree ensembles", Algorithm 2): the features met from the
// root to the current node, each once, with the fraction of training rows that followed the path
// through that feature's splits (zero fraction), whether the explained sample followed it too (one
// fraction), and the weights w_k of the permutations in which k of the path's features are known.
// Extending by a feature and unwinding one are the polynomial-time updates of those weights.

#include <cstdint>

namespace gbrl::detail {

/// One feature of the unique path. Element 0 of every path is a placeholder with feature -1, so
/// that the weights of element k count the subsets of size k of the real features.
struct path_element {
    std::int32_t feature = -1;
    double zero = 1;   ///< product of the cover fractions of the path's splits on this feature
    double one = 1;    ///< 1 where the sample takes every one of those splits' path branches, else 0
    double weight = 0; ///< w of the subsets of this size (indexed by position, not by feature)
};

/// EXTEND: appends feature with its fractions to the path of `length` elements (length + 1 after).
inline void extend_path(path_element* path, int length, double zero, double one, std::int32_t feature) {
    path[length] = {feature, zero, one, length == 0 ? 1.0 : 0.0};
    const double denominator = length + 1;
    for (int i = length - 1; i >= 0; --i) {
        path[i + 1].weight += one * path[i].weight * (i + 1) / denominator;
        path[i].weight = zero * path[i].weight * (length - i) / denominator;
    }
}

/// UNWIND: removes element `index` from the path of `length` elements, undoing its EXTEND (the
/// weights do not depend on the order the features were added). A zero and one fraction both 0 never
/// reach a path (the walk skips such a branch), so neither division is by zero.
inline void unwind_path(path_element* path, int length, int index) {
    const double one = path[index].one;
    const double zero = path[index].zero;
    double next = path[length - 1].weight;
    for (int j = length - 2; j >= 0; --j) {
        if (one != 0) {
            const double kept = path[j].weight;
            path[j].weight = next * length / ((j + 1) * one);
            next = kept - path[j].weight * zero * (length - 1 - j) / length;
        } else {
            path[j].weight = path[j].weight * length / (zero * (length - 1 - j));
        }
    }
    for (int j = index; j < length - 1; ++j) {
        path[j].feature = path[j + 1].feature;
        path[j].zero = path[j + 1].zero;
        path[j].one = path[j + 1].one;
    }
}

/// sum(UNWIND(path, index).w) without changing the path: the total permutation weight of the
/// subsets that leave out feature `index`, which a leaf multiplies by (one - zero) and its value.
inline double unwound_sum(const path_element* path, int length, int index) {
    const double one = path[index].one;
    const double zero = path[index].zero;
    double next = path[length - 1].weight;
    double total = 0;
    for (int j = length - 2; j >= 0; --j) {
        if (one != 0) {
            const double weight = next * length / ((j + 1) * one);
            total += weight;
            next = path[j].weight - weight * zero * (length - 1 - j) / length;
        } else {
            total += path[j].weight * length / (zero * (length - 1 - j));
        }
    }
    return total;
}

} // namespace gbrl::detail
