#pragma once
// The split-criterion concept.
//
// A criterion turns the raw per-sample gradients G into the split gradients G' that histograms sum,
// and scores a candidate from the two sides' sums of G' and counts. Statistics arrive as pointers to
// D + 1 doubles laid out [count, sum_0, ..., sum_{D-1}], which is one histogram row.

#include "gbrl/core/config.hpp"
#include "gbrl/data/matrix.hpp"

#include <concepts>
#include <string_view>

namespace gbrl {

template <class C>
concept split_criterion = requires(const matrix_cref& raw, row_matrix& prepared, const double* side, index_t d) {
    { C::name } -> std::convertible_to<std::string_view>;
    { C::prepare(raw, prepared) } -> std::same_as<void>;
    { C::score(side, side, d) } -> std::same_as<double>;
    { C::parent_term(side, d) } -> std::same_as<double>;
};

namespace detail {

/// n |mu|^2 = |sum|^2 / n for one side, 0 when the side is empty.
inline double squared_mean_mass(const double* side, index_t n_outputs) {
    const double count = side[0];
    if (count <= 0) return 0;
    double squared = 0;
    for (index_t d = 0; d < n_outputs; ++d) squared += side[1 + d] * side[1 + d];
    return squared / count;
}

} // namespace detail
} // namespace gbrl
