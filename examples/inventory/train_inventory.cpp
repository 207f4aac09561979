// Trains PPO on the inventory example (examples/inventory/inventory.hpp, docs/environments.md): an
// environment of its own with numeric, closed categorical and open categorical columns, driven by the
// library's trainer exactly as the built-in environments are.
//
//   train_inventory [run-folder]

#include "inventory.hpp"

#include <gbrl/gbrl.hpp>
#include <gbrl/rl/actor_critic.hpp>
#include <gbrl/rl/distributions/categorical.hpp>
#include <gbrl/rl/envs/time_limit.hpp>
#include <gbrl/rl/losses/ppo.hpp>
#include <gbrl/rl/trainers/checkpoint.hpp>
#include <gbrl/rl/trainers/from_config.hpp>
#include <gbrl/rl/trainers/on_policy_trainer.hpp>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

int main(int argc, char** argv) {
    using shop = gbrl::time_limit<inventory_example::inventory>; // 28-day episodes
    using model = gbrl::rl::shared_actor_critic<gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>>;
    using trainer = gbrl::rl::on_policy_trainer<model, gbrl::rl::categorical, gbrl::rl::ppo, shop>;
    try {
        const std::filesystem::path folder = argc > 1 ? argv[1] : "runs/inventory";
        gbrl::rl::on_policy_config config;
        config.env = std::string(inventory_example::inventory::k_id);
        config.n_envs = 8;
        config.n_steps = 56;
        config.batch_size = 112;
        config.n_epochs = 4;
        config.gamma = 0.95;
        config.gae_lambda = 0.95;
        config.policy_lr = 0.1;
        config.value_lr = 0.05;
        config.total_steps = 100000;
        config.log_interval_seconds = 1;

        // The actor-critic's columns and dictionaries come from the environment's declared spaces.
        const auto settings = gbrl::rl::actor_critic_settings_for(config, shop{}, 4);
        trainer run(config, model(settings), gbrl::rl::categorical(4), gbrl::rl::ppo_of(config), shop{});
        const auto before = run.evaluate(200, 12345, shop{});
        run.train([](const gbrl::rl::progress_record& r) {
            std::printf("steps %7lld | return %7.2f | trees %5lld\n", r.steps, r.mean_return, r.trees);
        });
        const auto after = run.evaluate(200, 12345, shop{});
        gbrl::rl::save_checkpoint(run, folder / "checkpoint");
        std::printf("mean return over 200 evaluation episodes (mode action): untrained %.2f, trained %.2f\n",
                    before.mean_return, after.mean_return);
        std::printf("promotion names interned while training: %d\n", run.model().categories().size(2) - 1);
        std::printf("checkpoint in %s\n", (folder / "checkpoint").string().c_str());
        return 0;
    } catch (const std::exception& failure) {
        std::fprintf(stderr, "train_inventory: error: %s\n", failure.what());
        return 2;
    }
}
