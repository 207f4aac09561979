// gbrl_train: trains a tree actor-critic on a built-in environment with the paper's settings.
//
//   gbrl_train --env CartPole-v1 --algo ppo
//   gbrl_train --env Pendulum-v1 --algo ppo --seed 2 --steps 200000 --set actor_critic=separate
//   gbrl_train --resume --out runs/CartPole-v1-ppo-seed0 --steps 2000000

#include "embedded_configs.hpp"
#include "run_options.hpp"

#if defined(GBRL_TRAIN_WITH_CUDA)
#include <gbrl/backend/cuda.hpp>
#endif

#include <gbrl/core/error.hpp>
#include <gbrl/io/durable_file.hpp>
#include <gbrl/rl/envs/registry.hpp>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace {

nlohmann::json read_json_file(const std::string& path) {
    std::ifstream in(path);
    gbrl::detail::require(in.good(), "cannot read config file ", path);
    try {
        return nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& failure) {
        throw gbrl::value_error(gbrl::detail::concat("config file ", path, " is not valid JSON: ", failure.what()));
    }
}

/// The built-in config for an environment and algorithm: examples/configs/<algo>_<env>.json, or for a
/// MiniGrid task the family's <algo>_MiniGrid.json (the paper uses one setting for all of them).
nlohmann::json builtin_config(const std::string& env, const std::string& algo) {
    gbrl::visit_registered_environment(env, [](const auto&) { return 0; }); // throws, listing the known ids
    const std::string family = env.rfind("MiniGrid-", 0) == 0 ? "MiniGrid" : env;
    for (const std::string& name : {algo + "_" + env, algo + "_" + family})
        for (const auto& [config_name, text] : gbrl_train::k_embedded_configs)
            if (config_name == name) {
                nlohmann::json config = nlohmann::json::parse(text);
                config["env"] = env;
                return config;
            }
    throw gbrl::value_error(gbrl::detail::concat("no built-in config for algorithm \"", algo, "\" on ", env,
                                                 "; algorithms: ppo, a2c, awr"));
}

/// Applies key=value; the value is read as JSON (numbers, true/false) or else taken as a string.
void apply_override(nlohmann::json& config, const std::string& assignment) {
    const auto equals = assignment.find('=');
    gbrl::detail::require(equals != std::string::npos && equals > 0, "--set expects key=value, got \"", assignment,
                          "\"");
    const std::string key = assignment.substr(0, equals);
    const std::string text = assignment.substr(equals + 1);
    gbrl::detail::require(config.contains(key) || nlohmann::json(gbrl::rl::on_policy_config{}).contains(key),
                          "unknown setting \"", key, "\"");
    nlohmann::json value;
    try {
        value = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception&) {
        value = text;
    }
    config[key] = value;
}

/// A config with every member present and of the right type; extra members are errors.
gbrl::rl::on_policy_config to_config(const nlohmann::json& json) {
    const nlohmann::json defaults = gbrl::rl::on_policy_config{};
    for (const auto& [key, value] : json.items())
        gbrl::detail::require(defaults.contains(key), "unknown setting \"", key, "\"");
    gbrl::rl::on_policy_config config;
    try {
        config = json.get<gbrl::rl::on_policy_config>();
    } catch (const nlohmann::json::exception& failure) {
        throw gbrl::value_error(gbrl::detail::concat("bad setting: ", failure.what()));
    }
    for (const auto& [key, value] : json.items())
        gbrl::detail::require(nlohmann::json(config)[key] == value, "setting \"", key,
                              "\" has a value of the wrong type: ", value.dump());
    config.validate();
    return config;
}

int run(const gbrl::rl::on_policy_config& config, const gbrl_train::run_options& options) {
#if defined(GBRL_TRAIN_WITH_CUDA)
    if (options.cuda) {
        if (config.learner == "oblivious")
            return config.criterion == "cosine" ? gbrl_train::run_oblivious_cosine_cuda(config, options)
                                                : gbrl_train::run_oblivious_l2_cuda(config, options);
        return config.criterion == "cosine" ? gbrl_train::run_greedy_cosine_cuda(config, options)
                                            : gbrl_train::run_greedy_l2_cuda(config, options);
    }
#endif
    if (config.learner == "oblivious")
        return config.criterion == "cosine" ? gbrl_train::run_oblivious_cosine(config, options)
                                            : gbrl_train::run_oblivious_l2(config, options);
    return config.criterion == "cosine" ? gbrl_train::run_greedy_cosine(config, options)
                                        : gbrl_train::run_greedy_l2(config, options);
}

} // namespace

int main(int argc, char** argv) {
    CLI::App app{"Trains a gradient-boosted tree actor-critic (GBRL) on a built-in environment with the paper's "
                 "hyperparameters for that environment and algorithm."};
    std::string env = "CartPole-v1";
    std::string algo = "ppo";
    std::string config_path;
    std::string out;
    std::string device = "cpu";
    long long steps = 0;
    long long seed = -1;
    int eval_episodes = 10;
    bool resume = false;
    bool quiet = false;
    std::vector<std::string> overrides;
    app.add_option("--env", env,
                   "environment id: CartPole-v1, Acrobot-v1, MountainCar-v0, MountainCarContinuous-v0, "
                   "Pendulum-v1, LunarLander-v2, LunarLanderContinuous-v2 (builds with Box2D), or a MiniGrid task "
                   "(MiniGrid-DoorKey-5x5-v0, MiniGrid-Empty-Random-5x5-v0, MiniGrid-Fetch-5x5-N2-v0, "
                   "MiniGrid-GoToDoor-5x5-v0, MiniGrid-FourRooms-v0, ...)")
        ->capture_default_str();
    app.add_option("--algo", algo, "ppo, a2c or awr")->capture_default_str();
    app.add_option("--config", config_path, "JSON config file replacing the built-in one for --env and --algo");
    app.add_option("--seed", seed, "random seed (default: the config's)");
    app.add_option("--steps", steps, "environment steps to train for (default: the config's total_steps)");
    app.add_option("--out", out, "run folder (default: runs/<env>-<algo>-seed<seed>)");
    app.add_flag("--resume", resume, "continue the run saved in --out from its checkpoint");
    app.add_option("--eval-episodes", eval_episodes, "deterministic evaluation episodes at the end (0: none)")
        ->capture_default_str();
    app.add_option("--set", overrides, "override one setting, key=value (repeatable), e.g. --set n_envs=16");
    app.add_option("--device", device,
                   "cpu, or cuda: the ensembles on the GPU (builds with gbrl::cuda; see docs/cuda.md)")
        ->capture_default_str();
    app.add_flag("--quiet", quiet, "no progress output");
    CLI11_PARSE(app, argc, argv);

    try {
        gbrl::detail::require(device == "cpu" || device == "cuda", "--device must be cpu or cuda, got ", device);
#if defined(GBRL_TRAIN_WITH_CUDA)
        gbrl::detail::require(
            device == "cpu" || gbrl::cuda_detail::device_available(),
            "--device cuda is not available: no GPU can be used here: ", gbrl::cuda_detail::device_description());
#else
        gbrl::detail::require(device == "cpu", "--device cuda is not available: this gbrl_train was built without "
                                               "the CUDA backend (gbrl::cuda is built where CMake finds a CUDA "
                                               "compiler and GBRL_ENABLE_CUDA is ON)");
#endif
        gbrl::detail::require(eval_episodes >= 0, "--eval-episodes must be >= 0, got ", eval_episodes);
        gbrl_train::run_options options;
        options.eval_episodes = eval_episodes;
        options.quiet = quiet;
        options.resume = resume;
        options.cuda = device == "cuda";

        nlohmann::json json;
        if (resume) {
            gbrl::detail::require(!out.empty(), "--resume needs --out, the run folder to continue");
            gbrl::detail::require(app.count("--env") == 0 && app.count("--algo") == 0 && config_path.empty() &&
                                      app.count("--seed") == 0 && overrides.empty(),
                                  "--resume continues a run with its own settings; only --steps, --eval-episodes "
                                  "and --quiet may be given with it");
            json = read_json_file((std::filesystem::path(out) / "config.json").string());
        } else {
            json = config_path.empty() ? builtin_config(env, algo) : read_json_file(config_path);
        }
        for (const auto& assignment : overrides) apply_override(json, assignment);
        // Given options are used as given, never clamped or taken for "not given".
        if (app.count("--seed") > 0) {
            gbrl::detail::require(seed >= 0, "--seed must be a non-negative integer, got ", seed);
            json["seed"] = seed;
        }
        if (app.count("--steps") > 0) {
            gbrl::detail::require(steps > 0, "--steps must be positive, got ", steps);
            json["total_steps"] = steps;
        }
        const gbrl::rl::on_policy_config config = to_config(json);

        options.out = out.empty() ? std::filesystem::path("runs") /
                                        (config.env + "-" + config.algo + "-seed" + std::to_string(config.seed))
                                  : std::filesystem::path(out);
        std::filesystem::create_directories(options.out);
        // The resolved settings, rewritten on resume so the folder states the run's current step budget.
        gbrl::write_file_durably(options.out / "config.json", nlohmann::json(config).dump(2) + "\n");
        if (!quiet)
            std::printf("gbrl_train: %s %s, %s actor-critic, %s trees (%s), %lld steps, seed %llu -> %s\n",
                        config.env.c_str(), config.algo.c_str(), config.actor_critic.c_str(), config.learner.c_str(),
                        config.criterion.c_str(), config.total_steps, static_cast<unsigned long long>(config.seed),
                        options.out.string().c_str());
        return run(config, options);
    } catch (const std::exception& failure) {
        std::fprintf(stderr, "gbrl_train: error: %s\n", failure.what());
        return 2;
    }
}
