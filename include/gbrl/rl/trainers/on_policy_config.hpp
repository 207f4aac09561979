#pragma once
// Every setting of a training run (PPO, A2C or AWR), with the paper's CartPole-v1 PPO values as
// defaults; examples/configs/ holds the per-environment files.

#include "gbrl/core/config.hpp"
#include "gbrl/core/error.hpp"

#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

namespace gbrl::rl {

struct on_policy_config {
    std::string env = "CartPole-v1";
    std::string algo = "ppo";            ///< ppo | a2c | awr
    std::string actor_critic = "shared"; ///< shared | separate
    std::string learner = "oblivious";   ///< oblivious | greedy
    std::string criterion = "cosine";    ///< cosine | l2
    int max_depth = 4;
    int n_bins = 250;
    static constexpr int k_max_n_envs = 65536;
    static constexpr long long k_max_rollout_steps = 1LL << 24;
    int n_envs = 8;
    int n_steps = 128;
    int batch_size = 64; ///< PPO's and AWR's minibatch; A2C always uses the whole rollout
    int n_epochs = 1;    ///< PPO epochs per rollout; A2C uses 1
    // AWR (off-policy; the reference's defaults): a FIFO replay buffer, a training phase every
    // train_freq environment steps (all copies) once learning_starts steps were taken, each phase
    // gradient_steps minibatches sampled with replacement; weights min(exp(A / awr_beta), weights_max).
    long long buffer_size = 50000;
    int train_freq = 2000;
    long long learning_starts = 1000;
    int gradient_steps = 150;
    double awr_beta = 0.05;
    double weights_max = 20;
    double gamma = 0.98;
    double gae_lambda = 0.8;
    bool normalize_advantage = true;
    double clip_range = 0.2;
    double clip_range_vf = 0; ///< 0: off
    double ent_coef = 0;
    double vf_coef = 0.871923;
    double policy_lr = 0.029;
    double value_lr = 0.015;
    double max_policy_grad_norm = 100; ///< 0: off
    double max_value_grad_norm = 10;   ///< 0: off
    double log_std_init = -2;          ///< Gaussian policies only
    double log_std_lr = 0.0017;        ///< Adam rate, decaying linearly to log_std_lr_final
    double log_std_lr_final = 0.000475;
    bool normalize_reward = false;
    long long total_steps = 1000000;
    std::uint64_t seed = 0;
    int n_threads = 0;
    double log_interval_seconds = 2;   ///< progress line interval
    long long checkpoint_interval = 0; ///< steps between checkpoints; 0: only at the end
    /// Predict each distinct observation once per rollout (environments with categorical columns;
    /// prediction_memo.hpp). The results are the same either way; off only to measure or to check that.
    bool memoize_predictions = true;

    void validate() const {
        auto positive = [](const char* name, double value) {
            detail::require(std::isfinite(value) && value > 0, "setting ", name, " must be > 0, got ", value);
        };
        auto non_negative = [](const char* name, double value) {
            detail::require(std::isfinite(value) && value >= 0, "setting ", name, " must be >= 0, got ", value);
        };
        detail::require(algo == "ppo" || algo == "a2c" || algo == "awr", "setting algo must be ppo, a2c or awr, got \"",
                        algo, "\"");
        detail::require(actor_critic == "shared" || actor_critic == "separate",
                        "setting actor_critic must be shared or separate, got \"", actor_critic, "\"");
        detail::require(learner == "oblivious" || learner == "greedy",
                        "setting learner must be oblivious or greedy, got \"", learner, "\"");
        detail::require(criterion == "cosine" || criterion == "l2", "setting criterion must be cosine or l2, got \"",
                        criterion, "\"");
        positive("n_envs", n_envs);
        positive("n_steps", n_steps);
        // A rollout is held in memory several times over (observations, outputs, gradients): cap it where
        // a typo (n_envs=1e9) would otherwise end in a bare std::bad_alloc.
        detail::require(n_envs <= k_max_n_envs, "setting n_envs must be at most ", k_max_n_envs, ", got ", n_envs);
        detail::require(static_cast<long long>(n_envs) * n_steps <= k_max_rollout_steps, "setting n_envs x n_steps (",
                        static_cast<long long>(n_envs) * n_steps, ") must be at most ", k_max_rollout_steps,
                        " steps per rollout");
        positive("batch_size", batch_size);
        positive("n_epochs", n_epochs);
        positive("total_steps", static_cast<double>(total_steps));
        positive("buffer_size", static_cast<double>(buffer_size));
        detail::require(buffer_size <= k_max_rollout_steps, "setting buffer_size must be at most ", k_max_rollout_steps,
                        ", got ", buffer_size);
        positive("train_freq", train_freq);
        detail::require(train_freq <= k_max_rollout_steps, "setting train_freq must be at most ", k_max_rollout_steps,
                        ", got ", train_freq);
        non_negative("learning_starts", static_cast<double>(learning_starts));
        positive("gradient_steps", gradient_steps);
        positive("awr_beta", awr_beta);
        positive("weights_max", weights_max);
        detail::require(gamma > 0 && gamma <= 1, "setting gamma must be in (0, 1], got ", gamma);
        detail::require(gae_lambda >= 0 && gae_lambda <= 1, "setting gae_lambda must be in [0, 1], got ", gae_lambda);
        positive("clip_range", clip_range);
        non_negative("clip_range_vf", clip_range_vf);
        detail::require(std::isfinite(ent_coef), "setting ent_coef must be finite, got ", ent_coef);
        non_negative("vf_coef", vf_coef);
        non_negative("policy_lr", policy_lr);
        non_negative("value_lr", value_lr);
        non_negative("max_policy_grad_norm", max_policy_grad_norm);
        non_negative("max_value_grad_norm", max_value_grad_norm);
        detail::require(std::isfinite(log_std_init), "setting log_std_init must be finite, got ", log_std_init);
        non_negative("log_std_lr", log_std_lr);
        non_negative("log_std_lr_final", log_std_lr_final);
        detail::require(n_threads >= 0 && n_threads <= 1024, "setting n_threads must be in [0, 1024], got ", n_threads);
        positive("log_interval_seconds", log_interval_seconds);
        non_negative("checkpoint_interval", static_cast<double>(checkpoint_interval));
        detail::require(max_depth >= 1 && max_depth <= k_max_tree_depth, "setting max_depth must be in [1, ",
                        k_max_tree_depth, "], got ", max_depth);
        detail::require(n_bins >= 1 && n_bins <= k_max_bins, "setting n_bins must be in [1, ", k_max_bins, "], got ",
                        n_bins);
    }

    NLOHMANN_DEFINE_TYPE_INTRUSIVE_WITH_DEFAULT(on_policy_config, env, algo, actor_critic, learner, criterion,
                                                max_depth, n_bins, n_envs, n_steps, batch_size, n_epochs, gamma,
                                                gae_lambda, normalize_advantage, clip_range, clip_range_vf, ent_coef,
                                                vf_coef, buffer_size, train_freq, learning_starts, gradient_steps,
                                                awr_beta, weights_max, policy_lr, value_lr, max_policy_grad_norm,
                                                max_value_grad_norm, log_std_init, log_std_lr, log_std_lr_final,
                                                normalize_reward, total_steps, seed, n_threads, log_interval_seconds,
                                                checkpoint_interval, memoize_predictions)
};

} // namespace gbrl::rl
