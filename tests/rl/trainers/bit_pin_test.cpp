// Short PPO and A2C runs whose final figures are pinned to the values this trainer gave before its
// update rules became policies of their own (and before AWR joined it): any change of what PPO or A2C
// computes, or of the order in which they draw random numbers, changes these numbers.
//
// Each run's fingerprint is FNV-1a over the bytes of the model's predictions on fixed observations, a
// Gaussian policy's log_std and the run's last mean return: equal only when every tree, leaf and
// parameter is equal bit for bit.
#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>
#include <gbrl/rl/actor_critic.hpp>
#include <gbrl/rl/distributions/categorical.hpp>
#include <gbrl/rl/distributions/diag_gaussian.hpp>
#include <gbrl/rl/envs/cartpole.hpp>
#include <gbrl/rl/envs/pendulum.hpp>
#include <gbrl/rl/envs/time_limit.hpp>
#include <gbrl/rl/losses/a2c.hpp>
#include <gbrl/rl/losses/ppo.hpp>
#include <gbrl/rl/trainers/from_config.hpp>
#include <gbrl/rl/trainers/on_policy_trainer.hpp>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <span>

namespace {

using ensemble_type = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;
using greedy_ensemble = gbrl::ensemble<gbrl::greedy<gbrl::l2>>;
using cartpole_env = gbrl::time_limit<gbrl::cartpole>;
using pendulum_env = gbrl::time_limit<gbrl::pendulum>;

struct fingerprint {
    std::uint64_t hash = 0xcbf29ce484222325ULL;
    void add(const void* data, std::size_t bytes) {
        const auto* p = static_cast<const unsigned char*>(data);
        for (std::size_t k = 0; k < bytes; ++k) hash = (hash ^ p[k]) * 0x100000001b3ULL;
    }
};

/// Observations spread over the environment's usual range, the same on every run.
gbrl::row_matrix probe_observations(int columns) {
    gbrl::row_matrix x(64, columns);
    gbrl::rng random(99);
    for (gbrl::index_t i = 0; i < x.rows(); ++i)
        for (int c = 0; c < columns; ++c) x(i, c) = static_cast<float>(2 * random.uniform() - 1);
    return x;
}

template <class Trainer> std::uint64_t fingerprint_of(const Trainer& trainer, int columns) {
    fingerprint f;
    const gbrl::row_matrix raw = trainer.model().predict_raw(probe_observations(columns));
    f.add(raw.data(), sizeof(float) * static_cast<std::size_t>(raw.size()));
    const double mean_return = trainer.history().back().mean_return;
    f.add(&mean_return, sizeof mean_return);
    return f.hash;
}

template <class Trainer> void report(const char* name, const Trainer& trainer, std::uint64_t hash) {
    std::printf("%s: steps %lld, trees %lld, mean return %a, fingerprint 0x%016llx\n", name, trainer.steps(),
                static_cast<long long>(trainer.model().n_trees()), trainer.history().back().mean_return,
                static_cast<unsigned long long>(hash));
}

} // namespace

TEST_CASE("PPO on CartPole (shared, two epochs) gives the pinned trees", "[rl][trainer][pinned]") {
    gbrl::rl::on_policy_config config;
    config.n_epochs = 2;
    config.total_steps = 8192;
    config.seed = 5;
    config.n_threads = 1;
    using trainer_type = gbrl::rl::on_policy_trainer<gbrl::rl::shared_actor_critic<ensemble_type>,
                                                     gbrl::rl::categorical, gbrl::rl::ppo, cartpole_env>;
    trainer_type trainer(config,
                         gbrl::rl::shared_actor_critic<ensemble_type>(gbrl::rl::actor_critic_settings_of(config, 4, 2)),
                         gbrl::rl::categorical(2), gbrl::rl::ppo_of(config), cartpole_env{});
    trainer.train();
    const std::uint64_t hash = fingerprint_of(trainer, 4);
    report("ppo cartpole", trainer, hash);
    CHECK(trainer.model().n_trees() == 256);
    CHECK(hash == 0x1b15e218422a14acULL);
}

TEST_CASE("PPO on Pendulum (separate, Gaussian, reward normalisation) gives the pinned trees and log_std",
          "[rl][trainer][pinned]") {
    gbrl::rl::on_policy_config config;
    config.env = "Pendulum-v1";
    config.n_envs = 2;
    config.n_steps = 64;
    config.batch_size = 32;
    config.n_epochs = 2;
    config.gamma = 0.9147;
    config.gae_lambda = 0.9376;
    config.policy_lr = 0.03125;
    config.value_lr = 0.01315;
    config.normalize_reward = true;
    config.ent_coef = 0.01;
    config.total_steps = 2048;
    config.seed = 3;
    config.n_threads = 1;
    using trainer_type = gbrl::rl::on_policy_trainer<gbrl::rl::separate_actor_critic<ensemble_type>,
                                                     gbrl::rl::diag_gaussian, gbrl::rl::ppo, pendulum_env>;
    trainer_type trainer(
        config, gbrl::rl::separate_actor_critic<ensemble_type>(gbrl::rl::actor_critic_settings_of(config, 3, 1)),
        gbrl::rl::diag_gaussian(1, config.log_std_init), gbrl::rl::ppo_of(config), pendulum_env{});
    trainer.train();
    std::uint64_t hash = fingerprint_of(trainer, 3);
    const std::vector<double>& log_std = trainer.distribution().log_std();
    std::printf("pendulum log_std %a\n", log_std[0]);
    report("ppo pendulum", trainer, hash);
    CHECK(log_std[0] == -0x1.f4e1b64399fdap+0);
    CHECK(hash == 0x991d6258e752bb7bULL);
}

TEST_CASE("A2C on CartPole (greedy l2 trees) gives the pinned trees", "[rl][trainer][pinned]") {
    gbrl::rl::on_policy_config config;
    config.algo = "a2c";
    config.learner = "greedy";
    config.criterion = "l2";
    config.n_envs = 16;
    config.n_steps = 8;
    config.gamma = 0.99;
    config.gae_lambda = 1;
    config.policy_lr = 0.13523;
    config.value_lr = 0.04742;
    config.vf_coef = 0.5;
    config.total_steps = 6144;
    config.seed = 2;
    config.n_threads = 1;
    using trainer_type = gbrl::rl::on_policy_trainer<gbrl::rl::shared_actor_critic<greedy_ensemble>,
                                                     gbrl::rl::categorical, gbrl::rl::a2c, cartpole_env>;
    trainer_type trainer(
        config, gbrl::rl::shared_actor_critic<greedy_ensemble>(gbrl::rl::actor_critic_settings_of(config, 4, 2)),
        gbrl::rl::categorical(2), gbrl::rl::a2c_of(config), cartpole_env{});
    trainer.train();
    const std::uint64_t hash = fingerprint_of(trainer, 4);
    report("a2c cartpole", trainer, hash);
    CHECK(trainer.model().n_trees() == 48);
    CHECK(hash == 0x8a0e136361e2fb39ULL);
}
