#pragma once
// SHAP values: path-dependent TreeSHAP of K depth-4 trees over N samples with 4 numeric
// features, the target case being K 10,000 and N 1,000 in at most 2 s on 2 cores; and
// interventional TreeSHAP against a background set. Each set of cases is timed round-robin with
// ensemble.predict of the same trees on the same rows, and every entry carries the arithmetic
// bound of Algorithm 2, K x N x L x D^2 (L = 2^depth leaves, D = depth), and its time per unit.

#include "harness.hpp"
#include "session.hpp"
#include "synthetic_data.hpp"

#include <gbrl/explain.hpp>
#include <gbrl/gbrl.hpp>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace gbrl::bench {

inline constexpr index_t k_shap_features = 4;
inline constexpr int k_shap_depth = 4;
inline constexpr index_t k_shap_build_rows = 256;
inline constexpr std::uint64_t k_shap_seed = 20261221;

/// One grown ensemble behind a type-erased face (greedy and oblivious ones differ in type).
struct shap_model {
    std::string learner;
    int outputs = 1;
    double build_seconds = 0;
    std::function<void(int)> use_threads;
    std::function<std::function<void()>(const row_matrix&, index_t)> path_dependent_call;
    std::function<std::function<void()>(const row_matrix&, const row_matrix&, index_t)> interventional_call;
    std::function<std::function<void()>(const row_matrix&, index_t)> predict_call;
};

/// \tparam Learner models tree_learner.
template <class Learner> shap_model make_shap_model(int outputs, index_t trees, std::uint64_t seed) {
    using model_type = ensemble<Learner>;
    ensemble_settings settings;
    settings.n_outputs = outputs;
    settings.n_numeric = static_cast<int>(k_shap_features);
    settings.tree.max_depth = k_shap_depth;
    settings.tree.n_bins = 32;
    settings.n_threads = 1;
    rng random(seed);
    const row_matrix build_rows = gaussian_matrix(k_shap_build_rows, k_shap_features, random);
    const auto start = std::chrono::steady_clock::now();
    auto model = std::make_shared<std::shared_ptr<const model_type>>();
    {
        model_type grown(settings);
        for (index_t t = 0; t < trees; ++t) grown.step(build_rows, gaussian_matrix(build_rows.rows(), outputs, random));
        *model = std::make_shared<const model_type>(std::move(grown));
    }
    shap_model out;
    out.learner = std::string(Learner::name);
    out.outputs = outputs;
    out.build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    out.use_threads = [model](int threads) {
        const model_type& current = **model;
        ensemble_settings copy = current.settings();
        copy.n_threads = threads;
        *model = std::make_shared<const model_type>(copy, current.bias(), current.categories(), current.forest());
    };
    out.path_dependent_call = [model](const row_matrix& x, index_t k) {
        return std::function<void()>([current = *model, &x, k] {
            keep(path_dependent_shap(*current, x, tree_range{0, k}).data()[0]);
        });
    };
    out.interventional_call = [model](const row_matrix& x, const row_matrix& background, index_t k) {
        return std::function<void()>([current = *model, &x, &background, k] {
            keep(interventional_shap(*current, x, background, tree_range{0, k}).data()[0]);
        });
    };
    out.predict_call = [model](const row_matrix& x, index_t k) {
        return std::function<void()>([current = *model, &x, k] { keep(current->predict(x, tree_range{0, k})(0, 0)); });
    };
    return out;
}

inline std::string shap_name(const std::string& kind, const std::string& learner, int outputs, index_t trees,
                             index_t rows, index_t background, int threads) {
    std::string name = "shap/" + kind + "/" + learner + "/D" + std::to_string(outputs) + "/K" + std::to_string(trees) +
                       "/N" + std::to_string(rows);
    if (background > 0) name += "/B" + std::to_string(background);
    return name + "/t" + std::to_string(threads);
}

inline void run_explain_cases(session& s) {
    const bool quick = s.options().quick;
    const index_t path_trees = quick ? 1000 : 10000;
    const index_t path_rows = quick ? 100 : 1000;
    const index_t intervention_trees = quick ? 100 : 1000;
    const index_t intervention_rows = quick ? 10 : 100;
    const index_t background_rows = quick ? 10 : 100;
    struct spec {
        std::string learner;
        int outputs;
    };
    const std::vector<spec> specs = {{"greedy", 1}, {"greedy", 3}, {"oblivious", 1}, {"oblivious", 3}};
    const auto names_of = [&](const spec& m, int t) {
        return std::vector<std::string>{shap_name("path_dependent", m.learner, m.outputs, path_trees, path_rows, 0, t),
                                        shap_name("interventional", m.learner, m.outputs, intervention_trees,
                                                  intervention_rows, background_rows, t)};
    };
    std::vector<bool> needed(specs.size(), false);
    for (std::size_t m = 0; m < specs.size(); ++m)
        for (const int t : s.options().threads)
            for (const std::string& name : names_of(specs[m], t))
                if (s.selected(name)) {
                    needed[m] = true;
                    if (s.listing()) s.list(name);
                }
    if (s.listing()) return;

    bool any = false;
    for (const bool n : needed) any = any || n;
    if (!any) return;
    rng data_random(k_shap_seed);
    const row_matrix path_x = gaussian_matrix(path_rows, k_shap_features, data_random);
    const row_matrix intervention_x = gaussian_matrix(intervention_rows, k_shap_features, data_random);
    const row_matrix background = gaussian_matrix(background_rows, k_shap_features, data_random);

    s.section("shap: growing the ensembles (" + std::to_string(path_trees) + " depth-4 trees each, untimed)");
    nlohmann::json build_notes = nlohmann::json::array();
    for (std::size_t m = 0; m < specs.size(); ++m) {
        if (!needed[m]) continue;
        const std::uint64_t seed = k_shap_seed + 31 * (m + 1);
        shap_model model = specs[m].learner == "greedy"
                               ? make_shap_model<greedy<cosine>>(specs[m].outputs, path_trees, seed)
                               : make_shap_model<oblivious<cosine>>(specs[m].outputs, path_trees, seed);
        build_notes.push_back({{"learner", model.learner},
                               {"outputs", model.outputs},
                               {"trees", path_trees},
                               {"seconds", model.build_seconds}});
        for (const int t : s.options().threads) {
            model.use_threads(t);
            const std::vector<std::string> names = names_of(specs[m], t);
            const index_t leaves = index_t{1} << k_shap_depth;
            const struct {
                const std::string& name;
                const char* kind;
                index_t trees;
                index_t rows;
                index_t background;
                std::function<void()> call;
            } jobs[] = {
                {names[0], "path_dependent", path_trees, path_rows, 0, model.path_dependent_call(path_x, path_trees)},
                {names[1], "interventional", intervention_trees, intervention_rows, background_rows,
                 model.interventional_call(intervention_x, background, intervention_trees)}};
            for (const auto& job : jobs) {
                if (!s.selected(job.name)) continue;
                const row_matrix& x = job.background > 0 ? intervention_x : path_x;
                s.section("shap " + std::string(job.kind) + ": " + model.learner + ", D " +
                          std::to_string(model.outputs) + ", K " + std::to_string(job.trees) + ", N " +
                          std::to_string(job.rows) +
                          (job.background > 0 ? ", B " + std::to_string(job.background) : "") + ", " +
                          std::to_string(t) + " thread(s), with predict of the same trees and rows");
                const timed_case cases[] = {{job.call, {}}, {model.predict_call(x, job.trees), {}}};
                const std::vector<timing> timings = measure_cases(cases, s.options().repeat);
                // Algorithm 2's bound: every leaf of every tree, for each sample, sums up to D unwound
                // weights of up to D terms; interventional SHAP walks a tree once per background row.
                const double bound =
                    job.background > 0
                        ? static_cast<double>(job.trees * job.rows * job.background * leaves)
                        : static_cast<double>(job.trees * job.rows * leaves * k_shap_depth * k_shap_depth);
                nlohmann::json entry = {
                    {"name", job.name},
                    {"case", "shap"},
                    {"kind", job.kind},
                    {"library", "gbrl"},
                    {"learner", model.learner},
                    {"criterion", "cosine"},
                    {"outputs", model.outputs},
                    {"trees", job.trees},
                    {"rows", job.rows},
                    {"background_rows", job.background},
                    {"features", k_shap_features},
                    {"depth", k_shap_depth},
                    {"threads", t},
                    {"timing", timings[0]},
                    {"predict_timing", timings[1]},
                    {"shap_over_predict", timings[0].median / timings[1].median},
                    {"bound_units", bound},
                    {"ns_per_bound_unit", timings[0].median / bound * 1e9},
                    {"ns_per_sample_tree",
                     timings[0].median /
                         static_cast<double>(job.trees * job.rows * std::max<index_t>(1, job.background)) * 1e9}};
                char text[160];
                std::snprintf(text, sizeof text, "  %.2f ns per sample-tree%s, %.3f ns per bound unit, %.0fx predict",
                              entry["ns_per_sample_tree"].get<double>(), job.background > 0 ? "-background row" : "",
                              entry["ns_per_bound_unit"].get<double>(), entry["shap_over_predict"].get<double>());
                s.record(std::move(entry), timing_line(job.name, timings[0]) + text);
            }
        }
    }
    s.note("shap_models", build_notes);
}

} // namespace gbrl::bench
