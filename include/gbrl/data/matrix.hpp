#pragma once
// The Eigen types that cross gbrl's public interface. Observations, gradients, targets and
// predictions are row-major float matrices (one row per sample), so a caller's rollout buffer or
// NumPy-style storage passes through an Eigen::Ref without a copy.

#include "gbrl/core/config.hpp"

#include <Eigen/Core>
#include <cstdint>

namespace gbrl {

/// Samples x features (or samples x outputs), row-major float.
using row_matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
/// Samples x categorical features, as integer codes from a category_dictionary.
using code_matrix = Eigen::Matrix<std::int32_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
/// Read-only views accepted by every function taking observations, gradients or targets.
using matrix_cref = Eigen::Ref<const row_matrix>;
using code_cref = Eigen::Ref<const code_matrix>;
/// One value per output (the bias, for example).
using output_vector = Eigen::VectorXf;

} // namespace gbrl
