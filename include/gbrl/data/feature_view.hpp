#pragma once
// A non-owning view of one batch of observations: numeric columns and categorical codes with the
// same rows. gbrl builds it inside its functions from their Eigen::Ref arguments, where the storage
// outlives it. A caller who builds one must keep the storage alive: an Eigen::Ref made from a
// matrix of another layout (column-major, double) holds a temporary copy that dies with the Ref.

#include "gbrl/core/error.hpp"
#include "gbrl/data/matrix.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>

namespace gbrl {

namespace detail {
/// Whether every entry of a rows x cols float matrix (row stride in floats) is finite. A float is NaN
/// or infinite exactly when its exponent bits are all ones; or-ing that test over the matrix is a
/// loop the compiler vectorises.
inline bool all_finite(const float* data, index_t rows, index_t cols, index_t stride) {
    if (stride == cols) { // contiguous: one long row, so that narrow matrices vectorise too
        cols *= rows;
        rows = 1;
    }
    std::uint32_t non_finite = 0;
    for (index_t i = 0; i < rows; ++i) {
        const float* row = data + i * stride;
        for (index_t f = 0; f < cols; ++f) {
            std::uint32_t bits = 0;
            std::memcpy(&bits, row + f, sizeof bits);
            non_finite |= static_cast<std::uint32_t>((bits & 0x7f800000u) == 0x7f800000u);
        }
    }
    return non_finite == 0;
}
} // namespace detail

/// Where a feature index points: [0, n_numeric) are numeric columns, [n_numeric, n_numeric +
/// n_categorical) categorical ones. Trees and feature weights use this single index space.
class feature_view {
  public:
    feature_view(const float* numeric, index_t numeric_stride, const std::int32_t* codes, index_t code_stride,
                 index_t rows, index_t n_numeric, index_t n_categorical)
        : numeric_(numeric), codes_(codes), numeric_stride_(numeric_stride), code_stride_(code_stride), rows_(rows),
          n_numeric_(n_numeric), n_categorical_(n_categorical) {}

    /// Numeric features only. A numeric matrix with zero columns is allowed when rows carry only codes.
    static feature_view of(const matrix_cref& numeric) {
        return {numeric.data(), numeric.outerStride(), nullptr, 0, numeric.rows(), numeric.cols(), 0};
    }
    /// Numeric and categorical features; the two must have the same number of rows.
    static feature_view of(const matrix_cref& numeric, const code_cref& codes) {
        detail::require<shape_error>(numeric.rows() == codes.rows() || numeric.cols() == 0, "numeric input has ",
                                     numeric.rows(), " rows but categorical input has ", codes.rows());
        const index_t rows = numeric.cols() == 0 ? codes.rows() : numeric.rows();
        return {numeric.data(), numeric.outerStride(), codes.data(), codes.outerStride(),
                rows,           numeric.cols(),        codes.cols()};
    }

    [[nodiscard]] index_t rows() const { return rows_; }
    [[nodiscard]] index_t n_numeric() const { return n_numeric_; }
    [[nodiscard]] index_t n_categorical() const { return n_categorical_; }
    [[nodiscard]] index_t n_features() const { return n_numeric_ + n_categorical_; }

    [[nodiscard]] float numeric(index_t row, index_t feature) const {
        return numeric_[row * numeric_stride_ + feature];
    }
    [[nodiscard]] std::int32_t code(index_t row, index_t categorical_feature) const {
        return codes_[row * code_stride_ + categorical_feature];
    }
    [[nodiscard]] const float* numeric_row(index_t row) const { return numeric_ + row * numeric_stride_; }
    [[nodiscard]] const std::int32_t* code_row(index_t row) const { return codes_ + row * code_stride_; }

    /// Throws unless the view has the model's columns, at least one row, only finite numbers, and
    /// codes that the dictionary knows (or k_unseen_category where allow_unseen).
    void validate(index_t n_numeric, index_t n_categorical, const std::int32_t* dictionary_sizes, bool allow_unseen,
                  const char* what) const {
        detail::require<shape_error>(n_numeric_ == n_numeric, what, ": expected ", n_numeric, " numeric columns, got ",
                                     n_numeric_);
        detail::require<shape_error>(n_categorical_ == n_categorical, what, ": expected ", n_categorical,
                                     " categorical columns, got ", n_categorical_);
        detail::require<shape_error>(rows_ > 0, what, ": the batch is empty");
        const bool numbers_finite = all_numeric_finite();
        for (index_t i = 0; i < rows_; ++i) {
            for (index_t f = 0; f < n_numeric_ && !numbers_finite; ++f)
                detail::require(std::isfinite(numeric(i, f)), what, ": observation at row ", i, ", column ", f, " is ",
                                numeric(i, f));
            for (index_t c = 0; c < n_categorical_; ++c) {
                const std::int32_t value = code(i, c);
                const bool known = value >= 0 && value < dictionary_sizes[c];
                detail::require(known || (allow_unseen && value == k_unseen_category), what, ": categorical code ",
                                value, " at row ", i, ", categorical column ", c, " is not in the category dictionary");
            }
        }
    }

  private:
    /// Only a batch that fails the fast test is searched value by value for the message.
    [[nodiscard]] bool all_numeric_finite() const {
        return detail::all_finite(numeric_, rows_, n_numeric_, numeric_stride_);
    }

    const float* numeric_;
    const std::int32_t* codes_;
    index_t numeric_stride_;
    index_t code_stride_;
    index_t rows_;
    index_t n_numeric_;
    index_t n_categorical_;
};

namespace detail {

/// Throws unless every entry of a gradient or target matrix is finite and it has rows x cols.
inline void require_finite_matrix(const matrix_cref& values, index_t rows, index_t cols, const char* what) {
    detail::require<shape_error>(values.rows() == rows && values.cols() == cols, what, " has shape ", values.rows(),
                                 " x ", values.cols(), ", expected ", rows, " x ", cols);
    if (all_finite(values.data(), values.rows(), values.cols(), values.outerStride())) return;
    for (index_t i = 0; i < values.rows(); ++i)
        for (index_t d = 0; d < values.cols(); ++d)
            detail::require(std::isfinite(values(i, d)), what, " at row ", i, ", column ", d, " is ", values(i, d));
}

/// Throws unless every prediction is finite. Leaves are finite (loading and growth check them), but
/// their float sum over many trees may still overflow; an infinite logit or value would then turn
/// into NaN gradients far from its cause.
inline void require_finite_predictions(const float* predictions, index_t rows, index_t cols, index_t first_tree,
                                       index_t last_tree, const char* what) {
    if (all_finite(predictions, rows, cols, cols)) return;
    for (index_t i = 0; i < rows; ++i)
        for (index_t d = 0; d < cols; ++d)
            detail::require(std::isfinite(predictions[i * cols + d]), what, ": the prediction of row ", i, ", output ",
                            d, " is ", predictions[i * cols + d], ": the float sum of the finite leaves of trees [",
                            first_tree, ", ", last_tree, ") overflows (learning rates or gradients far too large?)");
}

} // namespace detail
} // namespace gbrl
