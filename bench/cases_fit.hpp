#pragma once
// Fit one tree: what ensemble::step(X, G) costs on one batch, as every gbrl training step pays it,
// binning the batch included (thresholds from this batch's quantiles, numeric bins, categorical
// candidates), then the histograms, the split search, the leaves and appending the tree. G is
// standard normal. Each sweep point is timed together with XGBoost's round on the same X.

#include "harness.hpp"
#include "session.hpp"
#include "synthetic_data.hpp"
#if defined(GBRL_BENCH_WITH_XGBOOST)
#include "xgboost_runner.hpp"
#endif

#include <gbrl/gbrl.hpp>

#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <tuple>
#include <vector>

namespace gbrl::bench {

inline constexpr int k_fit_bins = 256;
inline constexpr index_t k_categorical_features = 51;
inline constexpr std::int32_t k_categories_per_feature = 20;
inline constexpr std::uint64_t k_fit_seed = 20240601;

/// The observations of one (N, features) point of the sweep, and gradients for every D.
struct fit_data {
    bool categorical = false;
    row_matrix numeric;                  ///< N x F; N x 0 in the categorical case
    code_matrix codes;                   ///< N x 51 in the categorical case; N x 0 otherwise
    row_matrix codes_as_floats;          ///< the codes as XGBoost reads them (categorical case)
    std::map<int, row_matrix> gradients; ///< N x D, by D
};

/// One point of the sweep; features counts numeric columns, or categorical ones where categorical.
struct fit_point {
    index_t rows = 0;
    index_t features = 0;
    bool categorical = false;
    int depth = 4;
    int threads = 1;

    [[nodiscard]] std::string feature_label() const {
        return categorical ? "C" + std::to_string(features) + "x" + std::to_string(k_categories_per_feature)
                           : "F" + std::to_string(features);
    }
    /// The part of a case's name after its library, learner and outputs.
    [[nodiscard]] std::string suffix() const { return "N" + std::to_string(rows) + "/" + feature_label(); }
    [[nodiscard]] std::string tail() const { return "/depth" + std::to_string(depth) + "/t" + std::to_string(threads); }
    [[nodiscard]] nlohmann::json to_json() const {
        return {{"rows", rows},
                {"features", features},
                {"feature_kind", categorical ? "categorical" : "numeric"},
                {"depth", depth},
                {"threads", threads},
                {"bins", k_fit_bins},
                {"categories_per_feature", categorical ? k_categories_per_feature : 0}};
    }
};

inline fit_data make_fit_data(index_t rows, index_t features, bool categorical) {
    rng random(k_fit_seed + static_cast<std::uint64_t>(rows) * 1000003u + static_cast<std::uint64_t>(features) * 101u +
               (categorical ? 7u : 0u));
    fit_data data;
    data.categorical = categorical;
    if (categorical) {
        data.numeric = row_matrix(rows, 0);
        data.codes = uniform_codes(rows, features, k_categories_per_feature, random);
        data.codes_as_floats = data.codes.cast<float>();
    } else {
        data.numeric = gaussian_matrix(rows, features, random);
        data.codes = code_matrix(rows, 0);
    }
    for (const int outputs : {1, 3, 20}) data.gradients[outputs] = gaussian_matrix(rows, outputs, random);
    return data;
}

/// One gbrl configuration of the sweep, and how to make its timed step.
struct fit_variant {
    std::string learner;
    std::string criterion;
    int outputs = 1;
    /// The batch's numeric bins made once, before timing: the tree's growth alone, what XGBoost's
    /// later round does (a step on a fresh batch bins it first).
    bool prebinned = false;
    std::function<timed_case(const fit_data&, const fit_point&)> make;

    [[nodiscard]] std::string name(const fit_point& point) const {
        return std::string(prebinned ? "fit_prebinned/" : "fit/") + learner + "/" + criterion + "/" + point.suffix() +
               "/D" + std::to_string(outputs) + point.tail();
    }
    /// The task XGBoost also does (see xgboost_runner.hpp): depth-wise growth, squared error, one output.
    [[nodiscard]] bool same_task_as_xgboost() const { return learner == "greedy" && criterion == "l2" && outputs == 1; }
};

/// A fresh ensemble whose timed call is one step on the whole batch. Every call adds a tree, so the
/// repetitions time consecutive steps of one ensemble, as training does.
/// \tparam Learner models tree_learner.
template <class Learner>
timed_case gbrl_step_case(const fit_data& data, const fit_point& point, int outputs, bool prebinned) {
    ensemble_settings settings;
    settings.n_outputs = outputs;
    settings.n_numeric = static_cast<int>(data.numeric.cols());
    settings.n_categorical = static_cast<int>(data.codes.cols());
    settings.tree.max_depth = point.depth;
    settings.tree.n_bins = k_fit_bins;
    settings.n_threads = point.threads;
    auto model = std::make_shared<ensemble<Learner>>(settings);
    // Codes must be ones the dictionary knows, as they are where a caller encodes strings up front.
    for (int c = 0; c < settings.n_categorical; ++c)
        for (std::int32_t k = 0; k < k_categories_per_feature; ++k)
            (void)model->categories().encode(c, "category " + std::to_string(k), unseen_category::add);
    const row_matrix& gradients = data.gradients.at(outputs);
    if (prebinned) {
        const feature_view view = feature_view::of(data.numeric, data.codes);
        auto bins = std::make_shared<binned_matrix>(model->bin_numeric_features(view));
        return {[model, view, bins, &gradients] { model->step(view, *bins, gradients); }, {}};
    }
    if (data.categorical) return {[model, &data, &gradients] { model->step(data.numeric, data.codes, gradients); }, {}};
    return {[model, &data, &gradients] { model->step(data.numeric, gradients); }, {}};
}

template <class Learner> fit_variant fit_variant_of(int outputs, bool prebinned = false) {
    return {std::string(Learner::name), std::string(Learner::criterion::name), outputs, prebinned,
            [outputs, prebinned](const fit_data& data, const fit_point& point) {
                return gbrl_step_case<Learner>(data, point, outputs, prebinned);
            }};
}

inline std::vector<fit_variant> fit_variants() {
    std::vector<fit_variant> variants;
    variants.push_back(fit_variant_of<greedy<l2>>(1));
    for (const int outputs : {3, 20}) {
        variants.push_back(fit_variant_of<greedy<l2>>(outputs));
        variants.push_back(fit_variant_of<greedy<cosine>>(outputs));
        variants.push_back(fit_variant_of<oblivious<l2>>(outputs));
        variants.push_back(fit_variant_of<oblivious<cosine>>(outputs));
    }
    variants.push_back(fit_variant_of<greedy<l2>>(1, true));
    for (const int outputs : {3, 20}) {
        variants.push_back(fit_variant_of<greedy<l2>>(outputs, true));
        variants.push_back(fit_variant_of<oblivious<cosine>>(outputs, true));
    }
    return variants;
}

inline std::string xgboost_fit_name(const fit_point& point, const char* round) {
    return std::string("fit/xgboost/") + round + "/" + point.suffix() + "/D1" + point.tail();
}

#if defined(GBRL_BENCH_WITH_XGBOOST)
inline xgb::hist_settings xgboost_fit_settings(const fit_point& point) {
    xgb::hist_settings settings;
    settings.max_depth = point.depth;
    settings.max_bin = k_fit_bins;
    settings.base_score = 0;
    settings.n_threads = point.threads;
    settings.categorical = point.categorical;
    return settings;
}

inline void make_xgboost_train(const fit_data& data, int threads, xgb::matrix& out) {
    const row_matrix& table = data.categorical ? data.codes_as_floats : data.numeric;
    xgb::make_matrix(table, threads, out);
    if (data.categorical) xgb::mark_categorical(out, table.cols());
}

/// What XGBoost's rounds read: gbrl's D = 1 gradients, unit hessians (squared error).
struct xgboost_fit_state {
    std::vector<float> gradients;
    std::vector<float> hessians;
    xgb::matrix train;
    xgb::booster booster; ///< trained one round on train, so its sketch and bin indices exist
};

/// The first round on a new batch: making the DMatrix, the booster and its parameters, then one
/// round, in which XGBoost sketches the quantiles and bins the matrix; freeing both at the end.
/// A later round: one more round on the same DMatrix, whose sketch and bins XGBoost keeps.
inline std::vector<timed_case> xgboost_fit_cases(const fit_data& data, const fit_point& point) {
    auto state = std::make_shared<xgboost_fit_state>();
    const row_matrix& gradients = data.gradients.at(1);
    state->gradients.assign(gradients.data(), gradients.data() + gradients.size());
    state->hessians.assign(state->gradients.size(), 1.0f);
    make_xgboost_train(data, point.threads, state->train);
    xgb::make_booster(state->train, xgboost_fit_settings(point), state->booster);
    xgb::boost_one_iter(state->booster, state->train, state->gradients, state->hessians);
    const timed_case first{[state, &data, point] {
                               xgb::matrix train;
                               make_xgboost_train(data, point.threads, train);
                               xgb::booster booster;
                               xgb::make_booster(train, xgboost_fit_settings(point), booster);
                               xgb::boost_one_iter(booster, train, state->gradients, state->hessians);
                           },
                           {}};
    const timed_case later{
        [state] { xgb::boost_one_iter(state->booster, state->train, state->gradients, state->hessians); }, {}};
    return {first, later};
}
#endif

/// Times every selected variant at one point, round-robin with XGBoost's two rounds, and records them.
inline void run_fit_point(session& s, const fit_data& data, const fit_point& point,
                          const std::vector<fit_variant>& variants) {
    std::vector<const fit_variant*> chosen;
    for (const auto& variant : variants)
        if (s.selected(variant.name(point))) chosen.push_back(&variant);
    const std::string first_name = xgboost_fit_name(point, "first_round");
    const std::string later_name = xgboost_fit_name(point, "later_round");
    const bool with_xgboost = k_with_xgboost && (!chosen.empty() || s.selected(first_name) || s.selected(later_name));
    if (chosen.empty() && !with_xgboost) return;
    if (s.listing()) {
        for (const fit_variant* variant : chosen) s.list(variant->name(point));
        if (with_xgboost) {
            s.list(first_name, !s.selected(first_name));
            s.list(later_name, !s.selected(later_name));
        }
        return;
    }
    s.section("fit one tree: N " + std::to_string(point.rows) + ", " + point.feature_label() + ", depth " +
              std::to_string(point.depth) + ", " + std::to_string(point.threads) + " thread(s)");

    std::vector<timed_case> cases;
    for (const fit_variant* variant : chosen) cases.push_back(variant->make(data, point));
#if defined(GBRL_BENCH_WITH_XGBOOST)
    if (with_xgboost)
        for (timed_case& c : xgboost_fit_cases(data, point)) cases.push_back(std::move(c));
#endif
    const std::vector<timing> timings = measure_cases(cases, s.options().repeat);

    const timing* first = with_xgboost ? &timings[chosen.size()] : nullptr;
    const timing* later = with_xgboost ? &timings[chosen.size() + 1] : nullptr;
    for (std::size_t k = 0; k < chosen.size(); ++k) {
        const fit_variant& variant = *chosen[k];
        const timing& t = timings[k];
        nlohmann::json entry = point.to_json();
        entry.update({{"name", variant.name(point)},
                      {"case", "fit"},
                      {"library", "gbrl"},
                      {"learner", variant.learner},
                      {"criterion", variant.criterion},
                      {"outputs", variant.outputs},
                      {"prebinned", variant.prebinned},
                      {"timing", t}});
        std::string line = timing_line(variant.name(point), t);
        if (with_xgboost) {
            entry["xgboost_ratio_later_round"] = t.median / later->median;
            entry["xgboost_ratio_first_round"] = t.median / first->median;
            entry["same_task_as_xgboost"] = variant.same_task_as_xgboost();
            char text[160];
            std::snprintf(text, sizeof text, "  gbrl/xgboost %.2f (later round), %.2f (first round)%s",
                          t.median / later->median, t.median / first->median,
                          variant.same_task_as_xgboost() ? ", same task" : ", vs its 1-output tree");
            line += text;
        }
        s.record(std::move(entry), line);
    }
    if (with_xgboost)
        for (const auto& [name, round, t] :
             {std::tuple{first_name, "first", first}, std::tuple{later_name, "later", later}}) {
            nlohmann::json entry = point.to_json();
            entry.update({{"name", name},
                          {"case", "fit"},
                          {"library", "xgboost"},
                          {"round", round},
                          {"outputs", 1},
                          {"timing", *t}});
            s.record(std::move(entry), timing_line(name, *t));
        }
}

/// The fit sweep: N x features x depth x threads, each point with every variant.
inline void run_fit_cases(session& s) {
    const bool quick = s.options().quick;
    const std::vector<index_t> row_counts =
        quick ? std::vector<index_t>{512} : std::vector<index_t>{512, 2048, 16384, 131072};
    struct feature_spec {
        index_t features;
        bool categorical;
    };
    const std::vector<feature_spec> feature_specs =
        quick ? std::vector<feature_spec>{{4, false}, {k_categorical_features, true}}
              : std::vector<feature_spec>{{4, false}, {64, false}, {128, false}, {k_categorical_features, true}};
    const std::vector<fit_variant> variants = fit_variants();
    for (const index_t rows : row_counts)
        for (const feature_spec& spec : feature_specs) {
            std::vector<fit_point> points;
            for (const int depth : {4, 6})
                for (const int threads : s.options().threads)
                    points.push_back({rows, spec.features, spec.categorical, depth, threads});
            // Data is made only for points that have a selected case; the big ones take a while.
            std::vector<std::string> names;
            for (const fit_point& point : points) {
                for (const auto& variant : variants) names.push_back(variant.name(point));
                if (k_with_xgboost) {
                    names.push_back(xgboost_fit_name(point, "first_round"));
                    names.push_back(xgboost_fit_name(point, "later_round"));
                }
            }
            if (!s.any_selected(names)) continue;
            const fit_data data = s.listing() ? fit_data{} : make_fit_data(rows, spec.features, spec.categorical);
            for (const fit_point& point : points) run_fit_point(s, data, point, variants);
        }
}

} // namespace gbrl::bench
