#pragma once
// What an algorithm does with its data, apart from the per-sample loss: how many environment steps
// it collects between training phases, how many transitions it keeps, when it starts training, and
// which minibatches of the kept transitions one phase fits a tree (or two) on.
//
// A loss declares its rule as `using update_rule = ...` (ppo: shuffled_epochs, a2c: whole_rollout,
// awr: replay_sampling); the trainer asks the rule, never the algorithm's name.

#include "gbrl/core/config.hpp"
#include "gbrl/core/error.hpp"
#include "gbrl/core/rng.hpp"
#include "gbrl/rl/trainers/on_policy_config.hpp"

#include <algorithm>
#include <concepts>
#include <cstdint>
#include <functional>
#include <numeric>
#include <span>
#include <vector>

namespace gbrl::rl {

/// The minibatches of one training phase, as row indices into the kept transitions.
using minibatch_visitor = std::function<void(std::span<const std::int32_t>)>;

template <class R>
concept update_rule = requires(const R& rule, const on_policy_config& config, long long steps, index_t stored,
                               rng& random, std::vector<std::int32_t>& scratch, const minibatch_visitor& visit) {
    { R::from(config) } -> std::same_as<R>;
    /// Vector steps (each one transition per environment copy) between training phases.
    { rule.steps_per_collection() } -> std::same_as<int>;
    /// Transitions kept; the oldest go first. A rule that keeps no more than one collection trains
    /// only on the transitions just collected.
    { rule.capacity() } -> std::same_as<index_t>;
    /// Whether a phase trains, once `steps` environment steps have been taken in all.
    { rule.trains_after(steps) } -> std::same_as<bool>;
    /// Calls visit with each minibatch of the phase, drawing what it draws from random.
    { rule.for_each_minibatch(stored, random, scratch, visit) } -> std::same_as<void>;
};

/// PPO's: n_epochs passes over the rollout just collected, each reshuffled, in minibatches of
/// batch_size (the last one shorter).
struct shuffled_epochs {
    int n_steps = 128;
    index_t rollout = 1024;
    int n_epochs = 1;
    int batch_size = 64;

    static shuffled_epochs from(const on_policy_config& config) {
        return {config.n_steps, static_cast<index_t>(config.n_envs) * config.n_steps, config.n_epochs,
                config.batch_size};
    }
    [[nodiscard]] int steps_per_collection() const { return n_steps; }
    [[nodiscard]] index_t capacity() const { return rollout; }
    [[nodiscard]] bool trains_after(long long) const { return true; }
    void for_each_minibatch(index_t stored, rng& random, std::vector<std::int32_t>& order,
                            const minibatch_visitor& visit) const {
        const auto total = static_cast<std::size_t>(stored);
        order.resize(total);
        std::iota(order.begin(), order.end(), 0);
        const auto batch = static_cast<std::size_t>(batch_size);
        for (int epoch = 0; epoch < n_epochs; ++epoch) {
            shuffle(std::span<std::int32_t>(order), random);
            for (std::size_t begin = 0; begin < total; begin += batch)
                visit(std::span<const std::int32_t>(order.data() + begin, std::min(batch, total - begin)));
        }
    }
};

/// A2C's: the rollout just collected is one batch, in collection order.
struct whole_rollout {
    int n_steps = 8;
    index_t rollout = 128;

    static whole_rollout from(const on_policy_config& config) {
        return {config.n_steps, static_cast<index_t>(config.n_envs) * config.n_steps};
    }
    [[nodiscard]] int steps_per_collection() const { return n_steps; }
    [[nodiscard]] index_t capacity() const { return rollout; }
    [[nodiscard]] bool trains_after(long long) const { return true; }
    void for_each_minibatch(index_t stored, rng&, std::vector<std::int32_t>& order,
                            const minibatch_visitor& visit) const {
        order.resize(static_cast<std::size_t>(stored));
        std::iota(order.begin(), order.end(), 0);
        visit(order);
    }
};

/// AWR's (off-policy): a FIFO replay buffer of buffer_size transitions; every train_freq
/// environment steps (counting every copy), once more than learning_starts steps have been taken,
/// gradient_steps minibatches of batch_size transitions drawn uniformly with replacement.
struct replay_sampling {
    int n_steps = 2000; ///< vector steps per collection: train_freq / n_envs, rounded up
    index_t buffer = 50000;
    long long learning_starts = 1000;
    int gradient_steps = 150;
    int batch_size = 1024;

    static replay_sampling from(const on_policy_config& config) {
        const int n_steps = (config.train_freq + config.n_envs - 1) / config.n_envs;
        // Whole vector steps, and never fewer than one collection (the transitions just collected).
        const index_t per_step = config.n_envs;
        const index_t buffer = std::max<index_t>(config.buffer_size / per_step, n_steps) * per_step;
        return {n_steps, buffer, config.learning_starts, config.gradient_steps, config.batch_size};
    }
    [[nodiscard]] int steps_per_collection() const { return n_steps; }
    [[nodiscard]] index_t capacity() const { return buffer; }
    /// As Stable-Baselines3: the first phase that trains comes after more than learning_starts steps.
    [[nodiscard]] bool trains_after(long long steps) const { return steps > learning_starts; }
    void for_each_minibatch(index_t stored, rng& random, std::vector<std::int32_t>& rows,
                            const minibatch_visitor& visit) const {
        detail::require(stored > 0, "replay sampling needs at least one stored transition");
        rows.resize(static_cast<std::size_t>(batch_size));
        for (int step = 0; step < gradient_steps; ++step) {
            for (std::int32_t& row : rows)
                row = static_cast<std::int32_t>(random.below(static_cast<std::uint64_t>(stored)));
            visit(rows);
        }
    }
};

static_assert(update_rule<shuffled_epochs> && update_rule<whole_rollout> && update_rule<replay_sampling>);

} // namespace gbrl::rl
