#pragma once
// Where a training run's wall time goes: stepping the environments, predicting, computing the loss
// gradients, fitting trees and bringing the prediction cache up to date; and how many observations
// were predicted or found in the rollout's prediction memo.

#include <chrono>
#include <nlohmann/json.hpp>

namespace gbrl::rl {

/// Seconds per phase of the on-policy loop, summed over the run (wall clock, all threads).
struct time_breakdown {
    double environment = 0;       ///< vector_env::step, observations encoded
    double predict = 0;           ///< full-ensemble predictions of the rollout's observations
    double gradients = 0;         ///< loss gradients of each minibatch (gather, advantages, loss terms)
    double fit = 0;               ///< growing the minibatch trees (binning, histograms, split scans, leaves)
    double cache = 0;             ///< adding the new trees to the rollout's prediction cache
    long long predicted_rows = 0; ///< observations predicted over the whole ensemble
    long long reused_rows = 0;    ///< observations met before in the same rollout (prediction_memo)

    [[nodiscard]] double total() const { return environment + predict + gradients + fit + cache; }

    NLOHMANN_DEFINE_TYPE_INTRUSIVE_WITH_DEFAULT(time_breakdown, environment, predict, gradients, fit, cache,
                                                predicted_rows, reused_rows)
};

/// Adds the wall time from construction to destruction to one phase.
class phase_clock {
  public:
    explicit phase_clock(double& seconds) : seconds_(seconds), start_(std::chrono::steady_clock::now()) {}
    phase_clock(const phase_clock&) = delete;
    phase_clock& operator=(const phase_clock&) = delete;
    ~phase_clock() { seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

  private:
    double& seconds_;
    std::chrono::steady_clock::time_point start_;
};

} // namespace gbrl::rl
