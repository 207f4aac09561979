#pragma once
// The supervised multi-output squared-error loss.

#include "gbrl/data/matrix.hpp"

#include <cmath>
#include <string_view>

namespace gbrl {

/// MultiRMSE: loss sqrt(mean over samples and outputs of (pred - y)^2). Its per-sample gradient (of
/// half the squared error summed over outputs) is pred - y; the best constant is the column mean.
struct multi_rmse {
    static constexpr std::string_view name = "multi_rmse";

    static output_vector initial_bias(const matrix_cref& targets) {
        return targets.cast<double>().colwise().mean().transpose().cast<float>();
    }
    static double loss(const matrix_cref& predictions, const matrix_cref& targets) {
        const double squared = (predictions.cast<double>() - targets.cast<double>()).squaredNorm();
        return std::sqrt(squared / static_cast<double>(predictions.size()));
    }
    /// gradients(i, d) = predictions(rows[i], d) - targets(rows[i], d) for the selected rows.
    template <class Rows>
    static void gradients(const matrix_cref& predictions, const matrix_cref& targets, const Rows& rows,
                          row_matrix& out) {
        out.resize(static_cast<index_t>(rows.size()), predictions.cols());
        for (index_t k = 0; k < out.rows(); ++k)
            out.row(k) =
                predictions.row(rows[static_cast<std::size_t>(k)]) - targets.row(rows[static_cast<std::size_t>(k)]);
    }
};

} // namespace gbrl
