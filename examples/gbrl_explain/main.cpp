// gbrl_explain: explains a trained GBRL policy. It loads a gbrl_train run folder (or a model file and
// its environment), rolls out a few episodes with the policy's mode actions, and writes into --out:
// importance.csv (split counts, total gain, mean |SHAP| per output), shap_summary.svg (and for
// MiniGrid shap_view.svg, the 7x7 view as heatmaps), trees.dot and summary.dot, the standalone C
// export c/gbrl_policy.{h,c}, and explain.json. docs/explain.md shows the results.

#include "explain_model.hpp"
#include "rollout.hpp"

#include <CLI/CLI.hpp>
#include <gbrl/io/model_file.hpp>
#include <gbrl/rl/envs/registry.hpp>
#include <gbrl/rl/trainers/checkpoint.hpp>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct model_source {
    fs::path model_file;
    std::string env;
    std::string learner;
    std::string criterion;
    bool shared = true; ///< the last output is the value (a shared actor-critic)
};

nlohmann::json read_json(const fs::path& path) {
    std::ifstream in(path);
    gbrl::detail::require(in.good(), "cannot read ", path.string());
    try {
        return nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& failure) {
        throw gbrl::value_error(gbrl::detail::concat(path.string(), " is not valid JSON: ", failure.what()));
    }
}

/// A run folder of gbrl_train: config.json names the environment, learner, criterion and layout; the
/// checkpoint holds the model (shared) or the policy and value models (separate: the policy is explained).
model_source from_run_folder(const fs::path& run) {
    const nlohmann::json config = read_json(run / "config.json");
    model_source source;
    try {
        source.env = config.at("env").get<std::string>();
        source.learner = config.at("learner").get<std::string>();
        source.criterion = config.at("criterion").get<std::string>();
        source.shared = config.at("actor_critic").get<std::string>() == "shared";
    } catch (const nlohmann::json::exception& failure) {
        throw gbrl::value_error(gbrl::detail::concat((run / "config.json").string(), ": ", failure.what()));
    }
    source.model_file =
        gbrl::rl::checkpoint_part_path(run / "checkpoint", source.shared ? "model.cbor" : "policy.cbor");
    return source;
}

/// A model file on its own: its learner and criterion are read from the file.
model_source from_model_file(fs::path file, const std::string& env, bool value_output) {
    if (fs::is_directory(file)) // a checkpoint folder: its current model
        file = gbrl::rl::checkpoint_part_path(file, value_output ? "model.cbor" : "policy.cbor");
    gbrl::detail::require<gbrl::model_file_error>(fs::is_regular_file(file), "cannot open model file ", file.string());
    const nlohmann::json document = gbrl::parse_model_bytes(gbrl::read_file_bytes(file));
    model_source source;
    try {
        source.learner = document.at("model").at("learner").get<std::string>();
        source.criterion = document.at("model").at("criterion").get<std::string>();
    } catch (const nlohmann::json::exception& failure) {
        throw gbrl::model_file_error(gbrl::detail::concat(file.string(), ": ", failure.what()));
    }
    source.model_file = file;
    source.env = env;
    source.shared = value_output;
    return source;
}

template <class Ensemble>
int explain_with(const model_source& source, int episodes, gbrl::index_t samples, std::uint64_t seed,
                 gbrl_explain::explain_options options) {
    const Ensemble model = gbrl::load<Ensemble>(source.model_file);
    return gbrl::visit_registered_environment(source.env, [&]<class Env>(const Env& prototype) -> int {
        std::vector<std::string> outputs = gbrl::action_names_of(prototype);
        if constexpr (!gbrl::has_discrete_actions<Env>)
            for (auto& name : outputs) name += " (mean)";
        if (source.shared) outputs.push_back("value");
        gbrl::detail::require(static_cast<gbrl::index_t>(outputs.size()) == model.n_outputs(),
                              source.model_file.string(), " has ", model.n_outputs(), " outputs, but ", source.env,
                              " with a ", source.shared ? "shared" : "separate", " actor-critic needs ",
                              outputs.size());
        gbrl::detail::require(model.settings().n_numeric == gbrl::observation_size<Env> &&
                                  model.settings().n_categorical == gbrl::categorical_size<Env>,
                              source.model_file.string(), " takes ", model.settings().n_numeric, " numeric and ",
                              model.settings().n_categorical, " categorical columns, but ", source.env, " has ",
                              gbrl::observation_size<Env>, " and ", gbrl::categorical_size<Env>);
        const gbrl_explain::rollout_data data = gbrl_explain::roll_out(prototype, model, episodes, samples, seed);
        options.description["env"] = source.env;
        options.description["model_file"] = source.model_file.string();
        options.description["learner"] = source.learner;
        options.description["criterion"] = source.criterion;
        options.description["title"] = source.env + " " + source.learner + " " + source.criterion;
        return gbrl_explain::explain_model(model, data, outputs, options);
    });
}

int explain(const model_source& source, int episodes, gbrl::index_t samples, std::uint64_t seed,
            const gbrl_explain::explain_options& options) {
    gbrl::detail::require(source.learner == "oblivious" || source.learner == "greedy", "unknown learner \"",
                          source.learner, "\"");
    gbrl::detail::require(source.criterion == "cosine" || source.criterion == "l2", "unknown criterion \"",
                          source.criterion, "\"");
    if (source.learner == "oblivious")
        return source.criterion == "cosine"
                   ? explain_with<gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>>(source, episodes, samples, seed,
                                                                                 options)
                   : explain_with<gbrl::ensemble<gbrl::oblivious<gbrl::l2>>>(source, episodes, samples, seed, options);
    return source.criterion == "cosine"
               ? explain_with<gbrl::ensemble<gbrl::greedy<gbrl::cosine>>>(source, episodes, samples, seed, options)
               : explain_with<gbrl::ensemble<gbrl::greedy<gbrl::l2>>>(source, episodes, samples, seed, options);
}

} // namespace

int main(int argc, char** argv) {
    CLI::App app{"Explains a trained GBRL policy: importances, SHAP pictures, tree drawings and a C export."};
    std::string run_folder, model_file, env, out, method = "auto";
    int episodes = 5;
    long long samples = 1000;
    long long background = 100;
    long long seed = 2024;
    int trees = 3;
    bool no_value = false;
    bool fixed_point = false;
    bool quiet = false;
    app.add_option("run", run_folder, "a gbrl_train run folder (config.json and checkpoint/)");
    app.add_option("--model", model_file, "a model file, or a checkpoint folder, instead of a run folder (with --env)");
    app.add_option("--env", env, "the model's environment id (with --model)");
    app.add_flag("--no-value", no_value, "with --model: the model has policy outputs only (a separate actor-critic)");
    app.add_option("--out", out, "output folder (default: RUN/explain)");
    app.add_option("--episodes", episodes, "episodes rolled out with the policy's mode actions")->capture_default_str();
    app.add_option("--samples", samples, "visited states explained, spread evenly over the episodes")
        ->capture_default_str();
    app.add_option("--shap", method,
                   "auto, path (path-dependent TreeSHAP: needs recorded covers) or "
                   "interventional (against a background of visited states)")
        ->capture_default_str();
    app.add_option("--background", background, "background states of interventional SHAP")->capture_default_str();
    app.add_option("--trees", trees, "trees drawn one by one in trees.dot")->capture_default_str();
    app.add_option("--seed", seed, "seed of the first episode")->capture_default_str();
    app.add_flag("--fixed-point", fixed_point, "also write the fixed-point C export");
    app.add_flag("--quiet", quiet, "print nothing but errors");
    CLI11_PARSE(app, argc, argv);
    try {
        gbrl::detail::require(run_folder.empty() != model_file.empty(), "give a run folder or --model FILE --env ID");
        gbrl::detail::require(model_file.empty() || !env.empty(), "--model needs --env");
        gbrl::detail::require(episodes > 0, "--episodes must be positive, got ", episodes);
        gbrl::detail::require(samples > 0, "--samples must be positive, got ", samples);
        gbrl::detail::require(background > 0, "--background must be positive, got ", background);
        gbrl::detail::require(trees >= 0, "--trees must not be negative, got ", trees);
        gbrl::detail::require(seed >= 0, "--seed must not be negative, got ", seed);
        gbrl_explain::explain_options options;
        gbrl::detail::require(method == "auto" || method == "path" || method == "interventional",
                              "--shap must be auto, path or interventional, got \"", method, "\"");
        options.method = method == "path"             ? gbrl_explain::shap_method::path_dependent
                         : method == "interventional" ? gbrl_explain::shap_method::interventional
                                                      : gbrl_explain::shap_method::automatic;
        options.background = background;
        options.drawn_trees = trees;
        options.fixed_point = fixed_point;
        options.quiet = quiet;
        const model_source source =
            run_folder.empty() ? from_model_file(model_file, env, !no_value) : from_run_folder(run_folder);
        options.out = !out.empty() ? fs::path(out) : fs::path(run_folder.empty() ? "explain" : run_folder) / "explain";
        return explain(source, episodes, samples, static_cast<std::uint64_t>(seed), options);
    } catch (const std::exception& failure) {
        std::fprintf(stderr, "gbrl_explain: %s\n", failure.what());
        return 1;
    }
}
