#pragma once
// The result of a SHAP computation: one value per (sample, feature, output) and the expected value
// per output, so that expected_value[d] + sum over f of value(i, f, d) is sample i's prediction d.

#include "gbrl/core/error.hpp"
#include "gbrl/data/matrix.hpp"

#include <cstddef>
#include <span>
#include <vector>

namespace gbrl {

/// SHAP values of a batch. Features are the model's unified index space: [0, n_numeric) numeric
/// columns, then the categorical ones. Stored sample-major, then feature, then output, so that one
/// sample's values are a contiguous n_features x n_outputs row-major matrix.
class shap_values {
  public:
    shap_values() = default;
    shap_values(index_t n_samples, index_t n_features, index_t n_outputs)
        : n_samples_(n_samples), n_features_(n_features), n_outputs_(n_outputs),
          values_(static_cast<std::size_t>(n_samples * n_features * n_outputs), 0.0f),
          expected_value_(output_vector::Zero(n_outputs)) {}

    [[nodiscard]] index_t n_samples() const { return n_samples_; }
    [[nodiscard]] index_t n_features() const { return n_features_; }
    [[nodiscard]] index_t n_outputs() const { return n_outputs_; }

    /// The attribution of feature to output for sample.
    [[nodiscard]] float operator()(index_t sample, index_t feature, index_t output) const {
        return values_[offset(sample, feature, output)];
    }
    float& operator()(index_t sample, index_t feature, index_t output) {
        return values_[offset(sample, feature, output)];
    }

    /// One sample's values: n_features x n_outputs, a view into this object.
    [[nodiscard]] Eigen::Map<const row_matrix> sample(index_t sample) const {
        detail::require<shape_error>(sample >= 0 && sample < n_samples_, "sample ", sample, " is not one of the ",
                                     n_samples_, " samples");
        return {values_.data() + offset(sample, 0, 0), n_features_, n_outputs_};
    }
    /// One output's values: n_samples x n_features, copied (the summary plots' layout).
    [[nodiscard]] row_matrix output(index_t output) const {
        detail::require<shape_error>(output >= 0 && output < n_outputs_, "output ", output, " is not one of the ",
                                     n_outputs_, " outputs");
        row_matrix out(n_samples_, n_features_);
        for (index_t i = 0; i < n_samples_; ++i)
            for (index_t f = 0; f < n_features_; ++f) out(i, f) = (*this)(i, f, output);
        return out;
    }

    /// What the model predicts before any feature is known: bias plus each tree's expectation
    /// (path-dependent), or the mean prediction over the background set (interventional).
    [[nodiscard]] const output_vector& expected_value() const { return expected_value_; }
    output_vector& expected_value() { return expected_value_; }

    /// All values in their layout: index (sample * n_features + feature) * n_outputs + output.
    [[nodiscard]] std::span<const float> data() const { return values_; }
    [[nodiscard]] std::span<float> data() { return values_; }

  private:
    [[nodiscard]] std::size_t offset(index_t sample, index_t feature, index_t output) const {
        return static_cast<std::size_t>((sample * n_features_ + feature) * n_outputs_ + output);
    }

    index_t n_samples_ = 0;
    index_t n_features_ = 0;
    index_t n_outputs_ = 0;
    std::vector<float> values_;
    output_vector expected_value_;
};

} // namespace gbrl
