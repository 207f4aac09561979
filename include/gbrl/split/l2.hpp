#pragma once
// The L2 split score of GBRL, as the reference implementation computes it.

#include "gbrl/split/criterion.hpp"

#include <cmath>
#include <string_view>

namespace gbrl {

/// Models split_criterion. Split gradients are the raw gradients standardised per column (mean 0,
/// divided by the sample standard deviation with n - 1, plus 1e-8); score(L, R) = n_L |mu_L|^2 +
/// n_R |mu_R|^2 and the parent's term n_P |mu_P|^2, i.e. the reduction in squared error of fitting
/// each side by its mean.
struct l2 {
    static constexpr std::string_view name = "l2";

    static void prepare(const matrix_cref& raw, row_matrix& prepared) {
        const index_t n = raw.rows();
        prepared.resize(n, raw.cols());
        for (index_t d = 0; d < raw.cols(); ++d) {
            double sum = 0;
            for (index_t i = 0; i < n; ++i) sum += raw(i, d);
            const double mean = sum / static_cast<double>(n);
            double squares = 0;
            for (index_t i = 0; i < n; ++i) squares += (raw(i, d) - mean) * (raw(i, d) - mean);
            const double deviation = n > 1 ? std::sqrt(squares / static_cast<double>(n - 1)) : 0.0;
            const double scale = 1.0 / (deviation + 1e-8);
            for (index_t i = 0; i < n; ++i) prepared(i, d) = static_cast<float>((raw(i, d) - mean) * scale);
        }
    }

    static double score(const double* left, const double* right, index_t n_outputs) {
        return detail::squared_mean_mass(left, n_outputs) + detail::squared_mean_mass(right, n_outputs);
    }

    static double parent_term(const double* node, index_t n_outputs) {
        return detail::squared_mean_mass(node, n_outputs);
    }
};

} // namespace gbrl
