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
#include <gbrl/rl/trainers/checkpoint.hpp>
#include <gbrl/rl/trainers/from_config.hpp>
#include <gbrl/rl/trainers/on_policy_trainer.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "support/nan_env.hpp"
#include "support/temporary_folder.hpp"

namespace {

using ensemble_type = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;
using cartpole_env = gbrl::time_limit<gbrl::cartpole>;
using pendulum_env = gbrl::time_limit<gbrl::pendulum>;

using gbrl::rl::actor_critic_settings_of;
using gbrl::rl::ppo_of;

/// The paper's CartPole-v1 PPO settings (on_policy_config's defaults) with a shorter budget.
gbrl::rl::on_policy_config cartpole_config(long long steps, std::uint64_t seed) {
    gbrl::rl::on_policy_config c;
    c.total_steps = steps;
    c.seed = seed;
    return c;
}

/// A small Pendulum run that exercises the Gaussian policy, its log_std Adam and reward normalisation.
gbrl::rl::on_policy_config pendulum_config(long long steps) {
    gbrl::rl::on_policy_config c;
    c.env = "Pendulum-v1";
    c.n_envs = 2;
    c.n_steps = 64;
    c.batch_size = 32;
    c.n_epochs = 2;
    c.gamma = 0.9147;
    c.gae_lambda = 0.9376;
    c.policy_lr = 0.03125;
    c.value_lr = 0.01315;
    c.normalize_reward = true;
    c.total_steps = steps;
    c.seed = 3;
    return c;
}

/// A folder name of this process's own (CTest runs other test processes at the same time).
std::filesystem::path fresh_folder(const char* name) {
    const auto folder = gbrl_test::unique_temp_path(name);
    std::filesystem::remove_all(folder);
    return folder;
}

/// The trainer's state without its wall-clock fields and its progress reports, which depend on
/// when reports fell due. The environments' JSON states stay: equal runs have equal ones.
nlohmann::json without_timing(nlohmann::json state) {
    state.erase("seconds");
    state.erase("history");
    return state;
}

} // namespace

TEST_CASE("PPO with the paper's CartPole settings learns well above a random policy in 30k steps",
          "[rl][trainer][ppo]") {
    // A random policy averages about 22 steps. This seed and budget reach 143.25 (measured on the
    // development machine with gbrl_train --steps 30000 --seed 1); the bound leaves room for libm
    // differences between platforms.
    const auto config = cartpole_config(30000, 1);
    using trainer_type = gbrl::rl::on_policy_trainer<gbrl::rl::shared_actor_critic<ensemble_type>,
                                                     gbrl::rl::categorical, gbrl::rl::ppo, cartpole_env>;
    trainer_type trainer(config, gbrl::rl::shared_actor_critic<ensemble_type>(actor_critic_settings_of(config, 4, 2)),
                         gbrl::rl::categorical(2), ppo_of(config), cartpole_env{});
    trainer.train();
    const auto& last = trainer.history().back();
    INFO("mean return of the last 100 episodes: " << last.mean_return);
    CHECK(last.mean_return > 80);
    // One tree per minibatch: 1 epoch x 1024 / 64 minibatches per rollout.
    CHECK(last.trees == (trainer.steps() / 1024) * 16);
}

TEST_CASE("A2C on CartPole also improves on a random policy", "[rl][trainer][a2c]") {
    gbrl::rl::on_policy_config config;
    config.algo = "a2c";
    config.n_envs = 16;
    config.n_steps = 8;
    config.gamma = 0.99;
    config.gae_lambda = 1;
    config.policy_lr = 0.13523;
    config.value_lr = 0.04742;
    config.vf_coef = 0.5;
    config.max_policy_grad_norm = 0;
    config.max_value_grad_norm = 0;
    config.total_steps = 30000;
    config.seed = 2;
    const gbrl::rl::a2c loss = gbrl::rl::a2c_of(config);
    using trainer_type = gbrl::rl::on_policy_trainer<gbrl::rl::separate_actor_critic<ensemble_type>,
                                                     gbrl::rl::categorical, gbrl::rl::a2c, cartpole_env>;
    trainer_type trainer(config, gbrl::rl::separate_actor_critic<ensemble_type>(actor_critic_settings_of(config, 4, 2)),
                         gbrl::rl::categorical(2), loss, cartpole_env{});
    trainer.train();
    const auto& last = trainer.history().back();
    INFO("mean return of the last 100 episodes: " << last.mean_return);
    // Measured 203.94 (gbrl_train --algo a2c --steps 30000 --seed 2 --set actor_critic=separate); random is ~22.
    CHECK(last.mean_return > 40);
    // One tree per rollout in each of the two ensembles.
    CHECK(last.trees == 2 * (trainer.steps() / 128));
}

TEST_CASE("a run resumed from a checkpoint continues bit for bit like the uninterrupted run",
          "[rl][trainer][checkpoint]") {
    SECTION("CartPole, shared actor-critic") {
        const auto config = cartpole_config(4096, 5);
        using ac = gbrl::rl::shared_actor_critic<ensemble_type>;
        using trainer_type = gbrl::rl::on_policy_trainer<ac, gbrl::rl::categorical, gbrl::rl::ppo, cartpole_env>;
        const auto settings = actor_critic_settings_of(config, 4, 2);
        trainer_type whole(config, ac(settings), gbrl::rl::categorical(2), ppo_of(config), cartpole_env{});
        whole.train();

        trainer_type half(config, ac(settings), gbrl::rl::categorical(2), ppo_of(config), cartpole_env{});
        half.train_until(2048);
        const auto folder = fresh_folder("gbrl_checkpoint_cartpole");
        gbrl::rl::save_checkpoint(half, folder);
        auto resumed = gbrl::rl::load_checkpoint<trainer_type>(folder, config, settings, gbrl::rl::categorical(2),
                                                               ppo_of(config), cartpole_env{});
        REQUIRE(resumed.steps() == 2048);
        resumed.train();

        REQUIRE(resumed.steps() == whole.steps());
        CHECK(without_timing(resumed.state_json()) == without_timing(whole.state_json()));
        const gbrl::row_matrix probe = gbrl::row_matrix::Random(64, 4);
        CHECK(resumed.model().predict_raw(probe) == whole.model().predict_raw(probe));

        // The thread count is the resuming machine's choice (model files do not store it): a resume
        // with another one takes it and still continues bit for bit.
        auto other_threads = config;
        other_threads.n_threads = config.n_threads == 1 ? 2 : 1;
        const auto other_settings = actor_critic_settings_of(other_threads, 4, 2);
        auto on_other = gbrl::rl::load_checkpoint<trainer_type>(
            folder, other_threads, other_settings, gbrl::rl::categorical(2), ppo_of(other_threads), cartpole_env{});
        CHECK(on_other.model().ensemble().settings().n_threads == other_threads.n_threads);
        on_other.train();
        CHECK(on_other.model().predict_raw(probe) == whole.model().predict_raw(probe));
        CHECK(gbrl::to_json_document(on_other.model().ensemble()) == gbrl::to_json_document(whole.model().ensemble()));
        std::filesystem::remove_all(folder);
    }
    SECTION("Pendulum, separate actor-critic, Gaussian policy with reward normalisation") {
        const auto config = pendulum_config(512);
        using ac = gbrl::rl::separate_actor_critic<ensemble_type>;
        using trainer_type = gbrl::rl::on_policy_trainer<ac, gbrl::rl::diag_gaussian, gbrl::rl::ppo, pendulum_env>;
        const auto settings = actor_critic_settings_of(config, 3, 1);
        const gbrl::rl::diag_gaussian dist(1, -2);
        trainer_type whole(config, ac(settings), dist, ppo_of(config), pendulum_env{});
        whole.train();

        trainer_type half(config, ac(settings), dist, ppo_of(config), pendulum_env{});
        half.train_until(256);
        const auto folder = fresh_folder("gbrl_checkpoint_pendulum");
        gbrl::rl::save_checkpoint(half, folder);
        auto resumed =
            gbrl::rl::load_checkpoint<trainer_type>(folder, config, settings, dist, ppo_of(config), pendulum_env{});
        REQUIRE(resumed.steps() == 256);
        resumed.train();

        CHECK(resumed.distribution().log_std() == whole.distribution().log_std());
        CHECK(resumed.distribution().log_std() != std::vector<double>{-2.0});
        CHECK(without_timing(resumed.state_json()) == without_timing(whole.state_json()));
        const gbrl::row_matrix probe = gbrl::row_matrix::Random(64, 3);
        CHECK(resumed.model().predict_raw(probe) == whole.model().predict_raw(probe));
        std::filesystem::remove_all(folder);
    }
}

TEST_CASE("a checkpoint whose settings differ from the run's is rejected", "[rl][trainer][checkpoint]") {
    const auto config = cartpole_config(1024, 1);
    using ac = gbrl::rl::shared_actor_critic<ensemble_type>;
    using trainer_type = gbrl::rl::on_policy_trainer<ac, gbrl::rl::categorical, gbrl::rl::ppo, cartpole_env>;
    const auto settings = actor_critic_settings_of(config, 4, 2);
    trainer_type trainer(config, ac(settings), gbrl::rl::categorical(2), ppo_of(config), cartpole_env{});
    trainer.train();
    const auto folder = fresh_folder("gbrl_checkpoint_mismatch");
    gbrl::rl::save_checkpoint(trainer, folder);
    auto other = config;
    other.gamma = 0.5;
    CHECK_THROWS_AS(gbrl::rl::load_checkpoint<trainer_type>(folder, other, settings, gbrl::rl::categorical(2),
                                                            ppo_of(config), cartpole_env{}),
                    gbrl::model_file_error);
    std::filesystem::remove(gbrl::rl::checkpoint_part_path(folder, "trainer.cbor"));
    CHECK_THROWS_AS(gbrl::rl::load_checkpoint<trainer_type>(folder, config, settings, gbrl::rl::categorical(2),
                                                            ppo_of(config), cartpole_env{}),
                    gbrl::model_file_error);
    std::filesystem::remove_all(folder);
}

TEST_CASE("a trainer refuses a distribution that does not fit the model or the environment", "[rl][trainer]") {
    const auto config = cartpole_config(1024, 1);
    using ac = gbrl::rl::shared_actor_critic<ensemble_type>;
    using trainer_type = gbrl::rl::on_policy_trainer<ac, gbrl::rl::categorical, gbrl::rl::ppo, cartpole_env>;
    CHECK_THROWS_AS(trainer_type(config, ac(actor_critic_settings_of(config, 4, 2)), gbrl::rl::categorical(3),
                                 ppo_of(config), cartpole_env{}),
                    gbrl::shape_error);
    CHECK_THROWS_AS(trainer_type(config, ac(actor_critic_settings_of(config, 4, 3)), gbrl::rl::categorical(3),
                                 ppo_of(config), cartpole_env{}),
                    gbrl::shape_error);
    ac model(actor_critic_settings_of(config, 4, 2));
    CHECK_THROWS_AS(model.step(gbrl::row_matrix::Zero(8, 4), gbrl::row_matrix::Zero(8, 2), std::vector<float>(3)),
                    gbrl::shape_error);
}

TEST_CASE("a damaged or mixed-up checkpoint is refused", "[rl][trainer][checkpoint]") {
    const auto config = cartpole_config(2048, 1);
    using ac = gbrl::rl::shared_actor_critic<ensemble_type>;
    using trainer_type = gbrl::rl::on_policy_trainer<ac, gbrl::rl::categorical, gbrl::rl::ppo, cartpole_env>;
    const auto settings = actor_critic_settings_of(config, 4, 2);
    trainer_type trainer(config, ac(settings), gbrl::rl::categorical(2), ppo_of(config), cartpole_env{});
    trainer.train_until(1024);
    const auto early = fresh_folder("gbrl_checkpoint_early");
    gbrl::rl::save_checkpoint(trainer, early);
    trainer.train();
    const auto late = fresh_folder("gbrl_checkpoint_late");
    gbrl::rl::save_checkpoint(trainer, late);
    const auto load = [&](const std::filesystem::path& folder) {
        return gbrl::rl::load_checkpoint<trainer_type>(folder, config, settings, gbrl::rl::categorical(2),
                                                       ppo_of(config), cartpole_env{});
    };
    CHECK(load(late).steps() == trainer.steps());

    // The model of one moment beside the trainer state of another.
    std::filesystem::copy_file(gbrl::rl::checkpoint_part_path(early, "model.cbor"),
                               gbrl::rl::checkpoint_part_path(late, "model.cbor"),
                               std::filesystem::copy_options::overwrite_existing);
    CHECK_THROWS_WITH(load(late), Catch::Matchers::Contains("comes from another checkpoint"));

    // A flipped byte in the trainer state.
    std::fstream file(gbrl::rl::checkpoint_part_path(early, "trainer.cbor"),
                      std::ios::in | std::ios::out | std::ios::binary);
    file.seekg(0, std::ios::end);
    const auto size = static_cast<std::streamoff>(file.tellg());
    file.seekp(size / 2);
    file.put('\x5a');
    file.close();
    CHECK_THROWS_AS(load(early), gbrl::model_file_error);
    std::filesystem::remove_all(early);
    std::filesystem::remove_all(late);
}

TEST_CASE("a checkpoint commits in one rename, keeps one generation and loads the layout of before",
          "[rl][trainer][checkpoint]") {
    const auto config = cartpole_config(2048, 1);
    using ac = gbrl::rl::shared_actor_critic<ensemble_type>;
    using trainer_type = gbrl::rl::on_policy_trainer<ac, gbrl::rl::categorical, gbrl::rl::ppo, cartpole_env>;
    const auto settings = actor_critic_settings_of(config, 4, 2);
    trainer_type trainer(config, ac(settings), gbrl::rl::categorical(2), ppo_of(config), cartpole_env{});
    const auto folder = fresh_folder("gbrl_checkpoint_generations");
    const auto load = [&](const std::filesystem::path& from) {
        return gbrl::rl::load_checkpoint<trainer_type>(from, config, settings, gbrl::rl::categorical(2), ppo_of(config),
                                                       cartpole_env{});
    };
    CHECK_FALSE(gbrl::rl::has_checkpoint(folder));
    CHECK_THROWS_WITH(load(folder), Catch::Matchers::Contains("no checkpoint in"));
    trainer.train_until(512);
    gbrl::rl::save_checkpoint(trainer, folder);
    // A save that died before its commit left a generation folder and a temporary manifest behind.
    std::filesystem::create_directories(folder / "generation-000099");
    std::ofstream(folder / "generation-000099" / "model.cbor") << "half written";
    std::ofstream(folder / "manifest.json.tmp") << "{";
    CHECK(load(folder).steps() == trainer.steps());
    trainer.train_until(1024);
    gbrl::rl::save_checkpoint(trainer, folder);
    std::vector<std::string> entries;
    for (const auto& entry : std::filesystem::directory_iterator(folder))
        entries.push_back(entry.path().filename().string());
    std::sort(entries.begin(), entries.end());
    CHECK(entries == std::vector<std::string>{"generation-000002", "manifest.json"});
    const trainer_type resumed = load(folder);
    CHECK(resumed.steps() == trainer.steps());
    CHECK(gbrl::to_json_document(resumed.model().ensemble()) == gbrl::to_json_document(trainer.model().ensemble()));

    // The layout of before the manifest: the parts directly in the folder.
    const auto legacy = fresh_folder("gbrl_checkpoint_legacy");
    std::filesystem::create_directories(legacy);
    for (const char* part : {"model.cbor", "trainer.cbor"})
        std::filesystem::copy_file(gbrl::rl::checkpoint_part_path(folder, part), legacy / part);
    CHECK(load(legacy).steps() == trainer.steps());

    // A damaged manifest is named.
    std::ofstream(folder / "manifest.json", std::ios::app) << " ";
    CHECK_NOTHROW(load(folder)); // whitespace after the JSON changes nothing
    {
        std::string text;
        std::ifstream in(folder / "manifest.json");
        text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
        const auto at = text.find("\"steps\": ");
        REQUIRE(at != std::string::npos);
        text[at + 9] = text[at + 9] == '1' ? '2' : '1';
        std::ofstream(folder / "manifest.json", std::ios::trunc) << text;
    }
    CHECK_THROWS_WITH(load(folder), Catch::Matchers::Contains("manifest is damaged"));
    std::filesystem::remove_all(folder);
    std::filesystem::remove_all(legacy);
}

TEST_CASE("a non-finite observation during training names the environment, the copy and the step", "[rl][trainer]") {
    auto config = cartpole_config(4096, 0);
    config.n_envs = 4;
    config.n_steps = 16;
    config.batch_size = 32;
    gbrl_test::nan_env prototype;
    prototype.bad_seed = 2;  // copy 2 (seed 0 + 2)
    prototype.bad_step = 40; // in the third rollout of 16 steps
    using ac = gbrl::rl::shared_actor_critic<ensemble_type>;
    using trainer_type = gbrl::rl::on_policy_trainer<ac, gbrl::rl::categorical, gbrl::rl::ppo, gbrl_test::nan_env>;
    trainer_type trainer(config, ac(actor_critic_settings_of(config, 2, 2)), gbrl::rl::categorical(2), ppo_of(config),
                         prototype);
    CHECK_THROWS_WITH(trainer.train(), Catch::Contains("NaNAt-v0 (copy 2): observation component 1 is not finite") &&
                                           Catch::Contains("returned by step 40 of its episode") &&
                                           Catch::Contains("after training step 156") && Catch::Contains("seed 0"));
}
