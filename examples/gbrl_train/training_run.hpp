#pragma once
// The body of a gbrl_train run for one learner type: turns the run-time names in the config into
// the environment, distribution, loss and actor-critic types (once, here), trains, and writes the
// run folder.

#include "progress_printer.hpp"
#include "run_options.hpp"

#include <gbrl/gbrl.hpp>
#include <gbrl/io/durable_file.hpp>
#include <gbrl/rl/actor_critic.hpp>
#include <gbrl/rl/distributions/categorical.hpp>
#include <gbrl/rl/distributions/diag_gaussian.hpp>
#include <gbrl/rl/envs/registry.hpp>
#include <gbrl/rl/envs/time_limit.hpp>
#include <gbrl/rl/trainers/checkpoint.hpp>
#include <gbrl/rl/trainers/from_config.hpp>
#include <gbrl/rl/trainers/on_policy_trainer.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <type_traits>

namespace gbrl_train {

template <class Trainer, class Env>
int train_and_record(Trainer& trainer, const Env& prototype, const run_options& options) {
    const auto& config = trainer.config();
    const auto& out = options.out;
    progress_printer printer(config.total_steps, options.quiet);
    // The log holds exactly the rows up to the checkpoint trained from (none for a new run); rows are
    // appended as they come, and a row cut by a kill is dropped by the next resumption's trim.
    gbrl::rl::trim_progress_csv(out / "progress.csv", trainer.steps());
    std::ofstream csv(out / "progress.csv", std::ios::app);
    // A new run commits a checkpoint of its start at once, so a run killed at any moment resumes.
    if (trainer.steps() == 0) gbrl::rl::save_checkpoint(trainer, out / "checkpoint");
    const auto start = std::chrono::steady_clock::now();
    long long next_checkpoint = config.checkpoint_interval > 0 ? trainer.steps() + config.checkpoint_interval : -1;

    trainer.train(
        [&](const gbrl::rl::progress_record& record) {
            printer.line(record);
            csv << gbrl::rl::to_csv_row(record) << '\n' << std::flush;
        },
        [&] {
            printer.bar(trainer.steps(),
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
            if (next_checkpoint > 0 && trainer.steps() >= next_checkpoint) {
                gbrl::rl::save_checkpoint(trainer, out / "checkpoint");
                next_checkpoint += config.checkpoint_interval;
            }
        });
    printer.clear_bar();
    gbrl::rl::save_checkpoint(trainer, out / "checkpoint");
    const std::string title =
        config.env + " " + config.algo + " (" + config.actor_critic + ", seed " + std::to_string(config.seed) + ")";
    gbrl::rl::write_learning_curve_svg(out / "curve.svg", trainer.history(), title);

    nlohmann::json summary;
    const auto& last = trainer.history().back();
    summary["steps"] = trainer.steps();
    summary["seconds"] = trainer.seconds();
    summary["steps_per_second"] = static_cast<double>(trainer.steps()) / trainer.seconds();
    summary["mean_return_last_100"] = last.mean_return;
    summary["trees"] = last.trees;
    // Wall seconds per phase of this process's training (a resumed run counts from its restart).
    summary["time_breakdown"] = trainer.timing();
    if (options.eval_episodes > 0) {
        const auto evaluation = trainer.evaluate(options.eval_episodes, config.seed + 1000003, prototype);
        summary["eval_mean_return"] = evaluation.mean_return;
        summary["eval_std_return"] = evaluation.std_return;
        summary["eval_episodes"] = evaluation.episodes;
        if (!options.quiet)
            std::printf("evaluation over %d episodes (mode action): return %.2f +- %.2f, length %.1f\n",
                        evaluation.episodes, evaluation.mean_return, evaluation.std_return, evaluation.mean_length);
    }
    gbrl::write_file_durably(out / "summary.json", summary.dump(2) + "\n");
    if (!options.quiet)
        std::printf("done: %lld steps in %.1f s (%.0f steps/s), %lld trees, mean return of the last 100 episodes "
                    "%.2f; results in %s\n",
                    trainer.steps(), trainer.seconds(), static_cast<double>(trainer.steps()) / trainer.seconds(),
                    static_cast<long long>(last.trees), last.mean_return, out.string().c_str());
    return 0;
}

/// Dispatches environment, algorithm and actor-critic layout for one ensemble type.
template <class Ensemble> int run_with(const gbrl::rl::on_policy_config& config, const run_options& options) {
    return gbrl::visit_registered_environment(config.env, [&]<class Env>(const Env& prototype) -> int {
        const auto dispatch_loss = [&](auto dist) -> int {
            using Dist = decltype(dist);
            const auto dispatch_model = [&](auto loss) -> int {
                using Loss = decltype(loss);
                const auto settings = gbrl::rl::actor_critic_settings_for(config, prototype, dist.n_params());
                const auto run = [&]<class ActorCritic>(std::type_identity<ActorCritic>) -> int {
                    using Trainer = gbrl::rl::on_policy_trainer<ActorCritic, Dist, Loss, Env>;
                    // A run killed before its first checkpoint committed starts again from the beginning.
                    const bool restore = options.resume && gbrl::rl::has_checkpoint(options.out / "checkpoint");
                    if (options.resume && !restore && !options.quiet)
                        std::printf("gbrl_train: no checkpoint in %s yet; starting the run from the beginning\n",
                                    (options.out / "checkpoint").string().c_str());
                    Trainer trainer = restore ? gbrl::rl::load_checkpoint<Trainer>(options.out / "checkpoint", config,
                                                                                   settings, dist, loss, prototype)
                                              : Trainer(config, ActorCritic(settings), dist, loss, prototype);
                    trainer.set_total_steps(config.total_steps);
                    return train_and_record(trainer, prototype, options);
                };
                if (config.actor_critic == "shared")
                    return run(std::type_identity<gbrl::rl::shared_actor_critic<Ensemble>>{});
                return run(std::type_identity<gbrl::rl::separate_actor_critic<Ensemble>>{});
            };
            if (config.algo == "ppo") return dispatch_model(gbrl::rl::ppo_of(config));
            if (config.algo == "awr") return dispatch_model(gbrl::rl::awr_of(config));
            return dispatch_model(gbrl::rl::a2c_of(config));
        };
        if constexpr (gbrl::has_discrete_actions<Env>)
            return dispatch_loss(gbrl::rl::categorical(static_cast<int>(prototype.action_space().n)));
        else
            return dispatch_loss(
                gbrl::rl::diag_gaussian(static_cast<int>(prototype.action_space().size()), config.log_std_init));
    });
}

} // namespace gbrl_train
