#pragma once
// End to end: PPO on CartPole-v1 with the paper's settings (on_policy_config's defaults: oblivious
// trees, cosine criterion, depth 4, 8 environments x 128 steps, minibatches of 64), for 1M steps,
// with the shared and with the separate actor-critic. One run per layout and thread count, not
// repeated: a run takes minutes, and its figures are rates over the whole run.
//
// Each run is a child process (this program again, with --ppo-child), so that its peak resident
// memory is its own and not that of the cases run before it in the same process.

#include "harness.hpp"
#include "session.hpp"

#include <gbrl/gbrl.hpp>
#include <gbrl/rl/actor_critic.hpp>
#include <gbrl/rl/distributions/categorical.hpp>
#include <gbrl/rl/envs/cartpole.hpp>
#include <gbrl/rl/envs/time_limit.hpp>
#include <gbrl/rl/trainers/from_config.hpp>
#include <gbrl/rl/trainers/on_policy_trainer.hpp>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <spawn.h> // for posix_spawn
#include <string>
#include <sys/wait.h> // for waitpid
#include <unistd.h>   // for getpid
#include <utility>
#include <vector>

extern char** environ; // for posix_spawn: the child gets this process's environment

namespace gbrl::bench {

inline constexpr long long k_ppo_quick_steps = 16384;

inline std::string ppo_name(const std::string& layout, int threads) {
    return "ppo/cartpole/" + layout + "/t" + std::to_string(threads);
}

/// Steps per second over the last tenth of a run, from (steps, seconds) marks taken after every
/// rollout: the rate once the ensemble has nearly all its trees, which the overall rate averages away.
inline double last_tenth_rate(const std::vector<std::pair<long long, double>>& marks) {
    if (marks.size() < 2) return 0;
    const auto& [end_steps, end_seconds] = marks.back();
    const double from = 0.9 * static_cast<double>(end_steps);
    std::size_t k = 0;
    while (k + 1 < marks.size() && static_cast<double>(marks[k + 1].first) <= from) ++k;
    const double seconds = end_seconds - marks[k].second;
    return seconds > 0 ? static_cast<double>(end_steps - marks[k].first) / seconds : 0;
}

/// This process's peak resident memory in MiB. Not getrusage's ru_maxrss: Linux carries that across
/// exec from the process that spawned it (posix_spawn shares the parent's memory until exec), so a
/// child would report the parent's peak. VmHWM belongs to the memory the process has since exec.
inline double peak_rss_mib() {
    const std::string kib = proc_field("/proc/self/status", "VmHWM"); // "8976 kB"
    return kib.empty() ? std::nan("") : std::atof(kib.c_str()) / 1024.0;
}

/// \tparam ActorCritic shared_actor_critic<...> or separate_actor_critic<...>.
template <class ActorCritic> nlohmann::json train_ppo_cartpole(const rl::on_policy_config& config) {
    using env_type = time_limit<cartpole>;
    const env_type prototype{};
    const rl::categorical dist(static_cast<int>(prototype.action_space().n));
    const auto settings =
        rl::actor_critic_settings_of(config, static_cast<int>(prototype.observation_space().size()), dist.n_params());
    const auto start = std::chrono::steady_clock::now();
    const auto since = [](std::chrono::steady_clock::time_point from) {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - from).count();
    };
    rl::on_policy_trainer<ActorCritic, rl::categorical, rl::ppo, env_type> trainer(config, ActorCritic(settings), dist,
                                                                                   rl::ppo_of(config), prototype);
    std::vector<std::pair<long long, double>> marks{{0, 0.0}};
    const auto train_start = std::chrono::steady_clock::now();
    trainer.train({}, [&] { marks.emplace_back(trainer.steps(), since(train_start)); });
    const double train_seconds = since(train_start);
    const double wall_seconds = since(start);
    const auto& last = trainer.history().back();
    return {{"steps", trainer.steps()},
            {"wall_s", wall_seconds},
            {"train_s", train_seconds},
            {"steps_per_s", static_cast<double>(trainer.steps()) / train_seconds},
            {"steps_per_s_last_tenth", last_tenth_rate(marks)},
            {"peak_rss_mib", peak_rss_mib()},
            {"trees", last.trees},
            {"episodes", last.episodes},
            {"mean_return_last_100", std::isfinite(last.mean_return) ? nlohmann::json(last.mean_return) : nullptr}};
}

/// The child's side: one run, its result written as JSON to `out`.
inline int run_ppo_child(const std::string& layout, int threads, long long steps, const std::filesystem::path& out) {
    rl::on_policy_config config; // the paper's CartPole-v1 PPO settings
    detail::require(config.env == "CartPole-v1" && config.algo == "ppo" && config.learner == "oblivious" &&
                        config.criterion == "cosine",
                    "on_policy_config's defaults are no longer CartPole-v1 PPO with oblivious cosine trees");
    config.actor_critic = layout;
    config.n_threads = threads;
    config.total_steps = steps;
    config.log_interval_seconds = 1e9; // one progress record, at the end: nothing is printed anyway
    config.validate();
    using model_type = ensemble<oblivious<cosine>>;
    nlohmann::json result = layout == "shared" ? train_ppo_cartpole<rl::shared_actor_critic<model_type>>(config)
                                               : train_ppo_cartpole<rl::separate_actor_critic<model_type>>(config);
    result["config"] = config;
    write_json(out, result);
    return 0;
}

/// Runs this program as a PPO child and returns what it wrote, or an error entry.
inline nlohmann::json spawn_ppo_child(const std::filesystem::path& self, const std::string& layout, int threads,
                                      long long steps) {
    const std::filesystem::path result = std::filesystem::temp_directory_path() /
                                         ("gbrl_bench_ppo_" + std::to_string(getpid()) + "_" + layout + ".json");
    std::vector<std::string> arguments = {
        self.string(), "--ppo-child",         layout,  "--threads",    std::to_string(threads),
        "--ppo-steps", std::to_string(steps), "--out", result.string()};
    std::vector<char*> argv;
    for (std::string& argument : arguments) argv.push_back(argument.data());
    argv.push_back(nullptr);
    pid_t child = 0;
    if (const int error = posix_spawn(&child, argv[0], nullptr, nullptr, argv.data(), environ); error != 0)
        return {{"error", std::string("posix_spawn failed: ") + std::strerror(error)}};
    int status = 0;
    while (waitpid(child, &status, 0) < 0)
        if (errno != EINTR) return {{"error", std::string("waitpid failed: ") + std::strerror(errno)}};
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
        return {{"error", "the child exited with status " + std::to_string(status)}};
    std::ifstream in(result);
    nlohmann::json parsed = nlohmann::json::parse(in);
    in.close();
    std::filesystem::remove(result);
    return parsed;
}

inline void run_ppo_cases(session& s) {
    const long long steps = s.options().quick ? k_ppo_quick_steps : s.options().ppo_steps;
    for (const char* layout : {"shared", "separate"})
        for (const int threads : s.options().threads) {
            const std::string name = ppo_name(layout, threads);
            if (!s.selected(name)) continue;
            if (s.listing()) {
                s.list(name);
                continue;
            }
            s.section("end to end: PPO CartPole-v1, " + std::string(layout) + " actor-critic, " +
                      std::to_string(steps) + " steps, " + std::to_string(threads) + " thread(s) (a child process)");
            nlohmann::json run = spawn_ppo_child(s.options().self, layout, threads, steps);
            nlohmann::json entry = {{"name", name},         {"case", "ppo"},    {"library", "gbrl"},
                                    {"env", "CartPole-v1"}, {"layout", layout}, {"threads", threads}};
            char line[320];
            if (run.contains("error")) {
                std::snprintf(line, sizeof line, "%-54s failed: %s", name.c_str(),
                              run["error"].get<std::string>().c_str());
            } else {
                const double return_last_100 =
                    run["mean_return_last_100"].is_null() ? std::nan("") : run["mean_return_last_100"].get<double>();
                std::snprintf(line, sizeof line,
                              "%-54s %9.1f s wall  %8.0f steps/s (last tenth %.0f)  peak RSS %.1f MiB  "
                              "return %.1f, %lld trees",
                              name.c_str(), run["wall_s"].get<double>(), run["steps_per_s"].get<double>(),
                              run["steps_per_s_last_tenth"].get<double>(), run["peak_rss_mib"].get<double>(),
                              return_last_100, run["trees"].get<long long>());
            }
            entry.update(run);
            s.record(std::move(entry), line);
        }
}

} // namespace gbrl::bench
