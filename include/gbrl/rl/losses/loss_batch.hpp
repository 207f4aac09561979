#pragma once
// What an actor-critic loss reads for one minibatch and what it gives back.

#include "gbrl/data/matrix.hpp"

#include <span>
#include <vector>

namespace gbrl::rl {

/// One minibatch of B samples. policy_params is B x n_params (the policy slice of the ensemble
/// outputs), actions B x action_dim; advantages are already normalised if that is wanted.
struct loss_batch {
    const row_matrix& policy_params;
    std::span<const float> values;
    const row_matrix& actions;
    std::span<const double> old_log_probs;
    std::span<const double> old_values;
    std::span<const double> advantages;
    std::span<const double> returns;
};

/// Statistics of one minibatch, for progress lines and logs.
struct loss_statistics {
    double policy_loss = 0;
    double value_loss = 0;
    double entropy_loss = 0;
    double approx_kl = 0;     ///< mean of (ratio - 1) - log ratio (Schulman's low-variance estimator)
    double clip_fraction = 0; ///< fraction of samples whose ratio left [1 - clip, 1 + clip]
};

/// Per-sample gradients of the minibatch loss (each sample's own term, i.e. B times the gradient of
/// the mean) with respect to the policy outputs and the value, plus the gradient of the mean loss
/// with respect to the distribution's own parameters (a Gaussian's log_std; empty for others).
struct loss_gradients {
    row_matrix policy;                           ///< B x n_params
    std::vector<float> value;                    ///< B
    std::vector<double> distribution_parameters; ///< the distribution's parameters().size(), or empty
    loss_statistics statistics;
};

} // namespace gbrl::rl
