// AWR and the parts the trainer composes it from: the update rules' minibatches, the transition
// buffer's FIFO against a plain reference, the AWR loss, and AWR runs (learning, the replay buffer's
// predictions staying those of the current model, resuming bit for bit).
#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>
#include <gbrl/rl/actor_critic.hpp>
#include <gbrl/rl/buffers/transition_buffer.hpp>
#include <gbrl/rl/distributions/categorical.hpp>
#include <gbrl/rl/distributions/diag_gaussian.hpp>
#include <gbrl/rl/envs/cartpole.hpp>
#include <gbrl/rl/envs/pendulum.hpp>
#include <gbrl/rl/envs/time_limit.hpp>
#include <gbrl/rl/losses/awr.hpp>
#include <gbrl/rl/trainers/actor_critic_trainer.hpp>
#include <gbrl/rl/trainers/checkpoint.hpp>
#include <gbrl/rl/trainers/from_config.hpp>
#include <gbrl/rl/trainers/update_rules.hpp>

#include <cmath>
#include <deque>
#include <filesystem>
#include <map>
#include <vector>

#include "support/temporary_folder.hpp"

namespace {

using ensemble_type = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;
using cartpole_env = gbrl::time_limit<gbrl::cartpole>;
using pendulum_env = gbrl::time_limit<gbrl::pendulum>;
using gbrl::index_t;

/// AWR on CartPole with the reference's settings, scaled down so that a run takes seconds.
gbrl::rl::on_policy_config awr_cartpole(long long steps, std::uint64_t seed) {
    gbrl::rl::on_policy_config c;
    c.algo = "awr";
    c.n_envs = 2;
    c.buffer_size = 4000;
    c.train_freq = 500;
    c.learning_starts = 1000;
    c.gradient_steps = 10;
    c.batch_size = 256;
    c.gamma = 0.99;
    c.gae_lambda = 0.95;
    c.normalize_advantage = false;
    c.normalize_reward = true;
    c.vf_coef = 0.56;
    c.policy_lr = 0.05074;
    c.value_lr = 0.10527;
    c.max_policy_grad_norm = 0;
    c.max_value_grad_norm = 0;
    c.total_steps = steps;
    c.seed = seed;
    c.n_threads = 1;
    return c;
}

std::vector<std::vector<std::int32_t>> minibatches_of(const auto& rule, index_t stored, std::uint64_t seed) {
    gbrl::rng random(seed);
    std::vector<std::int32_t> scratch;
    std::vector<std::vector<std::int32_t>> out;
    rule.for_each_minibatch(stored, random, scratch,
                            [&](std::span<const std::int32_t> rows) { out.emplace_back(rows.begin(), rows.end()); });
    return out;
}

/// A buffer row that says where it came from: observation column 0 holds its collection's number,
/// column 1 its row within that collection.
gbrl::rl::transition_buffer collection(int n_envs, index_t rows, int number) {
    gbrl::rl::transition_buffer b(n_envs, 2, 1, 3, 1);
    b.resize(rows);
    for (index_t i = 0; i < rows; ++i) {
        b.observations(i, 0) = static_cast<float>(number);
        b.observations(i, 1) = static_cast<float>(i);
        b.codes(i, 0) = number;
        b.outputs.row(i).setConstant(static_cast<float>(number * 1000 + i));
        b.actions(i, 0) = static_cast<float>(i % 2);
        b.log_probs[static_cast<std::size_t>(i)] = -0.5 * static_cast<double>(i);
        b.values[static_cast<std::size_t>(i)] = number + 0.25;
        b.rewards[static_cast<std::size_t>(i)] = 1.0 / (1.0 + static_cast<double>(i));
        b.starts[static_cast<std::size_t>(i)] = i % 5 == 0 ? 1 : 0;
    }
    // Every seventh row is the end of a truncated episode, its final observation marked by its row.
    for (index_t i = 3; i < rows; i += 7) {
        const Eigen::RowVector2f final_observation(static_cast<float>(number), static_cast<float>(-i));
        const Eigen::Matrix<std::int32_t, 1, 1> final_code(number);
        b.add_final(i, final_observation, final_code);
    }
    return b;
}

} // namespace

TEST_CASE("PPO's shuffled epochs visit every row once per epoch", "[rl][update_rule]") {
    for (const auto& [rows, batch, epochs] : {std::tuple{1024, 64, 1}, std::tuple{1000, 64, 3}, std::tuple{7, 10, 2}}) {
        const gbrl::rl::shuffled_epochs rule{1, rows, epochs, batch};
        const auto batches = minibatches_of(rule, rows, 4);
        const int per_epoch = (rows + batch - 1) / batch;
        REQUIRE(static_cast<int>(batches.size()) == epochs * per_epoch);
        for (int e = 0; e < epochs; ++e) {
            std::vector<int> seen(static_cast<std::size_t>(rows), 0);
            for (int b = 0; b < per_epoch; ++b) {
                const auto& minibatch = batches[static_cast<std::size_t>(e * per_epoch + b)];
                CHECK(static_cast<int>(minibatch.size()) == std::min(batch, rows - b * batch));
                for (const std::int32_t row : minibatch) ++seen[static_cast<std::size_t>(row)];
            }
            CHECK(std::all_of(seen.begin(), seen.end(), [](int n) { return n == 1; }));
        }
        if (rows > batch) CHECK(batches != minibatches_of(rule, rows, 5)); // the order is the generator's
    }
}

TEST_CASE("A2C's whole rollout is one batch in collection order", "[rl][update_rule]") {
    const auto config = [] {
        gbrl::rl::on_policy_config c;
        c.n_envs = 16;
        c.n_steps = 8;
        return c;
    }();
    const auto rule = gbrl::rl::whole_rollout::from(config);
    CHECK(rule.capacity() == 128);
    const auto batches = minibatches_of(rule, 128, 1);
    REQUIRE(batches.size() == 1);
    for (std::int32_t i = 0; i < 128; ++i) CHECK(batches[0][static_cast<std::size_t>(i)] == i);
}

TEST_CASE("AWR's replay sampling draws gradient_steps batches uniformly with replacement", "[rl][update_rule][awr]") {
    gbrl::rl::on_policy_config config = awr_cartpole(1000, 0);
    config.n_envs = 3;
    config.train_freq = 1000;
    config.buffer_size = 50000;
    config.gradient_steps = 40;
    config.batch_size = 500;
    const auto rule = gbrl::rl::replay_sampling::from(config);
    CHECK(rule.steps_per_collection() == 334); // 1000 / 3 rounded up
    CHECK(rule.capacity() == 49998);           // whole vector steps
    CHECK_FALSE(rule.trains_after(1000));
    CHECK(rule.trains_after(1001));
    const index_t stored = 10;
    const auto batches = minibatches_of(rule, stored, 7);
    REQUIRE(batches.size() == 40);
    std::vector<int> counts(stored, 0);
    for (const auto& batch : batches) {
        REQUIRE(batch.size() == 500);
        for (const std::int32_t row : batch) {
            REQUIRE(row >= 0);
            REQUIRE(row < stored);
            ++counts[static_cast<std::size_t>(row)];
        }
    }
    // 20,000 draws over 10 rows: each count is 2,000 +- 4.3 standard deviations (sd 42.4).
    for (const int n : counts) CHECK(std::abs(n - 2000) < 180);
    CHECK(batches == minibatches_of(rule, stored, 7));
    CHECK(batches != minibatches_of(rule, stored, 8));
    // A buffer never smaller than one collection, whatever buffer_size says.
    config.buffer_size = 10;
    CHECK(gbrl::rl::replay_sampling::from(config).capacity() == 334 * 3);
}

TEST_CASE("the transition buffer keeps the newest whole steps, first in first out, with their finals", "[rl][buffer]") {
    const int n_envs = 2;
    const index_t capacity = 10;
    gbrl::rl::transition_buffer buffer(n_envs, 2, 1, 3, 1);
    // The reference: every row ever appended, the oldest dropped while more than capacity are held.
    std::deque<std::pair<int, index_t>> reference;
    const std::vector<index_t> sizes = {4, 4, 6, 2, 10, 12, 0, 2};
    for (std::size_t k = 0; k < sizes.size(); ++k) {
        const int number = static_cast<int>(k);
        gbrl::rl::transition_buffer recent = collection(n_envs, sizes[k], number);
        for (index_t i = 0; i < sizes[k]; ++i) reference.emplace_back(number, i);
        while (static_cast<index_t>(reference.size()) > capacity) reference.pop_front();
        buffer.append(recent, capacity);
        INFO("after collection " << k << " of " << sizes[k] << " rows");
        REQUIRE(buffer.size() == static_cast<index_t>(reference.size()));
        std::size_t finals = 0;
        for (index_t r = 0; r < buffer.size(); ++r) {
            const auto [from, i] = reference[static_cast<std::size_t>(r)];
            const auto s = static_cast<std::size_t>(r);
            CHECK(buffer.observations(r, 0) == static_cast<float>(from));
            CHECK(buffer.observations(r, 1) == static_cast<float>(i));
            CHECK(buffer.codes(r, 0) == from);
            CHECK(buffer.outputs(r, 2) == static_cast<float>(from * 1000 + i));
            CHECK(buffer.actions(r, 0) == static_cast<float>(i % 2));
            CHECK(buffer.log_probs[s] == -0.5 * static_cast<double>(i));
            CHECK(buffer.values[s] == from + 0.25);
            CHECK(buffer.rewards[s] == 1.0 / (1.0 + static_cast<double>(i)));
            CHECK(buffer.starts[s] == (i % 5 == 0 ? 1 : 0));
            if (i >= 3 && (i - 3) % 7 == 0) {
                REQUIRE(finals < buffer.final_rows.size());
                CHECK(buffer.final_rows[finals] == r);
                CHECK(buffer.final_observations(static_cast<index_t>(finals), 1) == static_cast<float>(-i));
                CHECK(buffer.final_codes(static_cast<index_t>(finals), 0) == from);
                ++finals;
            }
        }
        CHECK(finals == buffer.final_rows.size());
    }
}

TEST_CASE("the transition buffer's JSON restores it exactly, and damaged JSON is refused", "[rl][buffer]") {
    gbrl::rl::transition_buffer buffer(2, 2, 1, 3, 1);
    gbrl::rl::transition_buffer recent = collection(2, 8, 3);
    buffer.append(recent, 20);
    const nlohmann::json saved = nlohmann::json::parse(buffer.to_json().dump());
    gbrl::rl::transition_buffer restored(2, 2, 1, 3, 1);
    restored.restore(saved, 20);
    CHECK(restored.to_json() == buffer.to_json());
    CHECK(restored.outputs == buffer.outputs);
    CHECK(restored.final_observations == buffer.final_observations);

    const auto refused = [&](const char* field, const nlohmann::json& value, const char* says) {
        nlohmann::json damaged = saved;
        damaged[field] = value;
        gbrl::rl::transition_buffer target(2, 2, 1, 3, 1);
        INFO(field << " = " << value.dump());
        CHECK_THROWS_WITH(target.restore(damaged, 20), Catch::Contains(says));
        CHECK_THROWS_AS(target.restore(damaged, 20), gbrl::model_file_error);
    };
    refused("rows", 7, "not whole steps");
    refused("rows", 22, "capacity");
    refused("rows", 1.5, "rows");
    refused("n_envs", 3, "3 environments");
    refused("starts", std::vector<int>{0, 1, 2, 0, 0, 0, 0, 0}, "not 0 or 1");
    refused("starts", std::vector<int>{0, 1}, "wrong length");
    refused("final_rows", std::vector<int>{9}, "names row 9");
    refused("log_probs", std::vector<double>{1.0}, "buffer.log_probs");
    refused("outputs", std::vector<double>{0.5, 0.25}, "buffer.outputs");
    refused("observations", std::vector<double>(16, 0.1), "buffer.observations"); // 0.1 is no float
}

TEST_CASE("the AWR loss weighs the log-likelihood by min(exp(A / beta), weights_max)", "[rl][losses][awr]") {
    const gbrl::rl::awr loss{0.05, 20, 0, 0.56};
    for (const double advantage : {-1.0, -0.01, 0.0, 0.02, 0.1, 0.2, 5.0, 1e6}) {
        const double w = std::min(std::exp(advantage / 0.05), 20.0);
        const auto term = loss.policy_term(-0.7, -0.9, advantage);
        INFO("advantage " << advantage);
        CHECK(term.value.loss == Approx(-w * -0.7).epsilon(1e-14));
        CHECK(term.value.derivative == -w);
        CHECK(term.clipped == (w >= 20));
        CHECK(term.ratio == Approx(std::exp(0.2)));
        // The derivative is d/d log p of the loss (the weight does not depend on log p).
        const double h = 1e-6;
        CHECK((loss.policy_term(-0.7 + h, -0.9, advantage).value.loss -
               loss.policy_term(-0.7 - h, -0.9, advantage).value.loss) /
                  (2 * h) ==
              Approx(term.value.derivative).epsilon(1e-6));
    }
    const auto value = loss.value_term(1.5, 0, 0.25);
    CHECK(value.loss == 0.5 * 1.25 * 1.25);
    CHECK(value.derivative == 1.25);
    CHECK_THROWS_AS((gbrl::rl::awr{0, 20, 0, 0.5}.validate()), gbrl::value_error);
    CHECK_THROWS_AS((gbrl::rl::awr{0.05, -1, 0, 0.5}.validate()), gbrl::value_error);
}

TEST_CASE("AWR learns CartPole, keeps the replay buffer's predictions current, and grows one tree per gradient step",
          "[rl][trainer][awr]") {
    const auto config = awr_cartpole(16000, 1);
    using ac = gbrl::rl::shared_actor_critic<ensemble_type>;
    using trainer_type = gbrl::rl::actor_critic_trainer<ac, gbrl::rl::categorical, gbrl::rl::awr, cartpole_env>;
    trainer_type trainer(config, ac(gbrl::rl::actor_critic_settings_of(config, 4, 2)), gbrl::rl::categorical(2),
                         gbrl::rl::awr_of(config), cartpole_env{});
    trainer.train_until(1000);
    CHECK(trainer.model().n_trees() == 0); // learning_starts: the first phase comes after 1000 steps
    CHECK(trainer.transitions().size() == 1000);
    trainer.train();
    // 500 steps a phase; the first that trains is the one after step 1000: 30 phases of 10 gradient steps.
    CHECK(trainer.model().n_trees() == 30 * 10);
    const gbrl::rl::transition_buffer& buffer = trainer.transitions();
    REQUIRE(buffer.size() == 4000);
    // Every kept row's outputs are the current model's, bit for bit (cache updates, never re-predicted).
    CHECK(buffer.outputs == trainer.model().predict_raw(buffer.observations));
    const auto& last = trainer.history().back();
    INFO("mean return of the last 100 episodes: " << last.mean_return);
    // A random policy averages about 22; measured on the development machine: 129.07 (seed 1).
    CHECK(last.mean_return > 60);
}

TEST_CASE("AWR resumed from a checkpoint continues bit for bit, replay buffer included", "[rl][trainer][awr]") {
    SECTION("CartPole, separate actor-critic") {
        const auto config = awr_cartpole(5000, 2);
        using ac = gbrl::rl::separate_actor_critic<ensemble_type>;
        using trainer_type = gbrl::rl::actor_critic_trainer<ac, gbrl::rl::categorical, gbrl::rl::awr, cartpole_env>;
        const auto settings = gbrl::rl::actor_critic_settings_of(config, 4, 2);
        trainer_type whole(config, ac(settings), gbrl::rl::categorical(2), gbrl::rl::awr_of(config), cartpole_env{});
        whole.train();

        trainer_type half(config, ac(settings), gbrl::rl::categorical(2), gbrl::rl::awr_of(config), cartpole_env{});
        half.train_until(3000);
        REQUIRE(half.transitions().size() == 3000);
        const auto folder = gbrl_test::unique_temp_path("gbrl_checkpoint_awr");
        std::filesystem::remove_all(folder);
        gbrl::rl::save_checkpoint(half, folder);
        auto resumed = gbrl::rl::load_checkpoint<trainer_type>(folder, config, settings, gbrl::rl::categorical(2),
                                                               gbrl::rl::awr_of(config), cartpole_env{});
        CHECK(resumed.transitions().to_json() == half.transitions().to_json());
        resumed.train();
        REQUIRE(resumed.steps() == whole.steps());
        CHECK(resumed.transitions().to_json() == whole.transitions().to_json());
        CHECK(gbrl::to_json_document(resumed.model().policy_ensemble()) ==
              gbrl::to_json_document(whole.model().policy_ensemble()));
        CHECK(gbrl::to_json_document(resumed.model().value_ensemble()) ==
              gbrl::to_json_document(whole.model().value_ensemble()));
        std::filesystem::remove_all(folder);
    }
    SECTION("Pendulum, Gaussian policy: log_std trained and restored") {
        auto config = awr_cartpole(3000, 3);
        config.env = "Pendulum-v1";
        config.normalize_advantage = true;
        config.gamma = 0.9;
        config.gae_lambda = 0.9;
        config.policy_lr = 0.003788; // the reference's Pendulum rates
        config.value_lr = 0.07354;
        config.log_std_lr = 0.000532;
        config.log_std_lr_final = 0.000532;
        using ac = gbrl::rl::shared_actor_critic<ensemble_type>;
        using trainer_type = gbrl::rl::actor_critic_trainer<ac, gbrl::rl::diag_gaussian, gbrl::rl::awr, pendulum_env>;
        const auto settings = gbrl::rl::actor_critic_settings_of(config, 3, 1);
        const gbrl::rl::diag_gaussian dist(1, -2);
        trainer_type whole(config, ac(settings), dist, gbrl::rl::awr_of(config), pendulum_env{});
        whole.train();
        CHECK(whole.distribution().log_std() != std::vector<double>{-2.0});

        trainer_type half(config, ac(settings), dist, gbrl::rl::awr_of(config), pendulum_env{});
        half.train_until(2000);
        const auto folder = gbrl_test::unique_temp_path("gbrl_checkpoint_awr_pendulum");
        std::filesystem::remove_all(folder);
        gbrl::rl::save_checkpoint(half, folder);
        auto resumed = gbrl::rl::load_checkpoint<trainer_type>(folder, config, settings, dist, gbrl::rl::awr_of(config),
                                                               pendulum_env{});
        resumed.train();
        CHECK(resumed.distribution().log_std() == whole.distribution().log_std());
        CHECK(gbrl::to_json_document(resumed.model().ensemble()) == gbrl::to_json_document(whole.model().ensemble()));
        std::filesystem::remove_all(folder);
    }
}
