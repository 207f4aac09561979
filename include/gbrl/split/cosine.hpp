#pragma once
// The cosine split score of GBRL, as the reference implementation computes it.

#include "gbrl/split/criterion.hpp"

#include <cmath>
#include <cstring>
#include <string_view>

namespace gbrl {

/// Models split_criterion. Split gradients are the raw gradients. The score is the cosine-similarity
/// numerator over the prediction norm, (sum_L g.mu_L + sum_R g.mu_R) / sqrt(n_L |mu_L|^2 + n_R |mu_R|^2);
/// since sum_c g.mu_c = n_c |mu_c|^2 this is sqrt(n_L |mu_L|^2 + n_R |mu_R|^2), 0 when both sides are 0.
/// The parent's term is the same expression for the unsplit node.
struct cosine {
    static constexpr std::string_view name = "cosine";

    static void prepare(const matrix_cref& raw, row_matrix& prepared) {
        if (raw.outerStride() != raw.cols()) {
            prepared = raw;
            return;
        }
        // Contiguous rows: one block copy (Eigen copies a strided Ref entry by entry).
        prepared.resize(raw.rows(), raw.cols());
        if (raw.size() > 0)
            std::memcpy(prepared.data(), raw.data(), static_cast<std::size_t>(raw.size()) * sizeof(float));
    }

    static double score(const double* left, const double* right, index_t n_outputs) {
        return std::sqrt(detail::squared_mean_mass(left, n_outputs) + detail::squared_mean_mass(right, n_outputs));
    }

    static double parent_term(const double* node, index_t n_outputs) {
        return std::sqrt(detail::squared_mean_mass(node, n_outputs));
    }
};

} // namespace gbrl
