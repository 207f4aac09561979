#pragma once
// Random inputs for the benchmarks: tables and gradients of standard normal values, and categorical
// codes. Timings barely depend on the values, but split choices do, and gbrl::rng keeps them the
// same on every platform.

#include <gbrl/core/rng.hpp>
#include <gbrl/data/matrix.hpp>
#include <gbrl/rl/distributions/diag_gaussian.hpp> // for its standard_normal

#include <cstdint>

namespace gbrl::bench {

inline row_matrix gaussian_matrix(index_t rows, index_t cols, rng& random) {
    row_matrix out(rows, cols);
    for (index_t i = 0; i < out.size(); ++i)
        out.data()[i] = static_cast<float>(rl::diag_gaussian::standard_normal(random));
    return out;
}

/// Codes drawn uniformly from [0, n_categories) in every column.
inline code_matrix uniform_codes(index_t rows, index_t cols, std::int32_t n_categories, rng& random) {
    code_matrix out(rows, cols);
    for (index_t i = 0; i < out.size(); ++i)
        out.data()[i] = static_cast<std::int32_t>(random.below(static_cast<std::uint64_t>(n_categories)));
    return out;
}

} // namespace gbrl::bench
