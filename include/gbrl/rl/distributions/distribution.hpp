#pragma once
// The action-distribution concept. A distribution reads its parameters from the policy slice of the
// ensemble's outputs (one row of floats per sample) and an action from one row of floats (a discrete
// action is stored as its index in a float), and gives log-probabilities, entropies and their
// derivatives with respect to those outputs in closed form.

#include "gbrl/core/rng.hpp"

#include <concepts>
#include <string_view>
#include <vector>

namespace gbrl::rl {

template <class D>
concept distribution = requires(const D& dist, D& mutable_dist, const float* params, const float* action, float* out,
                                double* out_double, rng& random) {
    { D::name } -> std::convertible_to<std::string_view>;
    { dist.n_params() } -> std::same_as<int>;   ///< policy outputs per sample
    { dist.action_dim() } -> std::same_as<int>; ///< floats per stored action
    { dist.log_prob(params, action) } -> std::same_as<double>;
    { dist.entropy(params) } -> std::same_as<double>;
    { dist.sample(params, random, out) } -> std::same_as<void>;
    { dist.mode(params, out) } -> std::same_as<void>;
    /// d log_prob / d params, n_params() values.
    { dist.log_prob_gradient(params, action, out_double) } -> std::same_as<void>;
    /// d entropy / d params, n_params() values.
    { dist.entropy_gradient(params, out_double) } -> std::same_as<void>;
};

/// A distribution with trainable parameters of its own besides the trees' outputs (the Gaussian's
/// state-independent log_std): the trainer keeps them, steps them by Adam on the mean loss's
/// gradient, and saves them in checkpoints under parameters_name.
template <class D>
concept parameterized_distribution = distribution<D> &&
    requires(const D& dist, D& mutable_dist, const float* params, const float* action, double* out_double) {
    { D::parameters_name } -> std::convertible_to<std::string_view>;
    { dist.parameters() } -> std::same_as<const std::vector<double>&>;
    { mutable_dist.parameters() } -> std::same_as<std::vector<double>&>;
    /// d log_prob / d parameters, parameters().size() values.
    { dist.log_prob_parameter_gradient(params, action, out_double) } -> std::same_as<void>;
    /// d entropy / d parameters, parameters().size() values.
    { dist.entropy_parameter_gradient(params, out_double) } -> std::same_as<void>;
};

} // namespace gbrl::rl
