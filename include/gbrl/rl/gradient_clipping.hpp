#pragma once
// Per-sample gradient clipping per output slice, as GBRL's reference does before fitting a tree.

#include "gbrl/data/matrix.hpp"

#include <algorithm>
#include <cmath>
#include <span>

namespace gbrl::rl {

/// Scales each row of gradients down to an L2 norm of at most max_norm (0: no clipping). For a
/// one-column slice this is the elementwise clamp to [-max_norm, max_norm].
inline void clip_rows(row_matrix& gradients, double max_norm) {
    if (max_norm <= 0) return;
    for (index_t i = 0; i < gradients.rows(); ++i) {
        const double norm = gradients.row(i).cast<double>().norm();
        if (norm > max_norm) gradients.row(i) *= static_cast<float>(max_norm / norm);
    }
}

/// The one-column case on a plain vector.
inline void clip_values(std::span<float> gradients, double max_norm) {
    if (max_norm <= 0) return;
    const auto bound = static_cast<float>(max_norm);
    for (float& g : gradients) g = std::clamp(g, -bound, bound);
}

} // namespace gbrl::rl
