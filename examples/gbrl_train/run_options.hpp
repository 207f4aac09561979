#pragma once
// What the command line decides besides the training settings.

#include <gbrl/rl/trainers/on_policy_config.hpp>

#include <filesystem>

namespace gbrl_train {

struct run_options {
    std::filesystem::path out; ///< run folder: progress.csv, curve.svg, config.json, models, checkpoint/
    bool resume = false;       ///< continue the run saved in out/checkpoint
    int eval_episodes = 10;    ///< deterministic evaluation episodes at the end (0: none)
    bool quiet = false;        ///< no progress output
    bool cuda = false;         ///< ensembles on the cuda backend (--device cuda)
};

/// Trains with the learner and criterion named in config; defined once per pair in run_*.cpp so the
/// template instantiations compile in parallel. Returns the process exit code.
int run_oblivious_cosine(const gbrl::rl::on_policy_config& config, const run_options& options);
int run_oblivious_l2(const gbrl::rl::on_policy_config& config, const run_options& options);
int run_greedy_cosine(const gbrl::rl::on_policy_config& config, const run_options& options);
int run_greedy_l2(const gbrl::rl::on_policy_config& config, const run_options& options);
/// The same on the cuda backend (run_cuda.cpp; only in builds with gbrl::cuda).
int run_oblivious_cosine_cuda(const gbrl::rl::on_policy_config& config, const run_options& options);
int run_oblivious_l2_cuda(const gbrl::rl::on_policy_config& config, const run_options& options);
int run_greedy_cosine_cuda(const gbrl::rl::on_policy_config& config, const run_options& options);
int run_greedy_l2_cuda(const gbrl::rl::on_policy_config& config, const run_options& options);

} // namespace gbrl_train
