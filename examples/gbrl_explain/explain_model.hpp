#pragma once
// What gbrl_explain writes for one trained ensemble and the observations of its rollouts: the
// importance table, SHAP summary pictures, tree drawings and the standalone C export.

#include "rollout.hpp"
#include "svg_charts.hpp"

#include <gbrl/explain.hpp>
#include <gbrl/explain/feature_importance.hpp>
#include <gbrl/export/c_export.hpp>
#include <gbrl/export/graphviz.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <string>
#include <vector>

namespace gbrl_explain {

enum class shap_method { automatic, path_dependent, interventional };

struct explain_options {
    std::filesystem::path out;
    shap_method method = shap_method::automatic;
    gbrl::index_t background = 100; ///< interventional SHAP's background rows (from the rollouts)
    int drawn_trees = 3;            ///< the first trees drawn one by one in trees.dot
    bool fixed_point = false;       ///< also a fixed-point C export
    bool quiet = false;
    nlohmann::json description; ///< where the model came from, copied into explain.json
};

/// MiniGrid's observation: categorical columns "view i,j" for the 7x7 cells (i the column), then
/// direction and mission. Returns the first view column's feature index, or -1.
inline gbrl::index_t minigrid_view_start(const std::vector<std::string>& names) {
    for (std::size_t f = 0; f + 49 <= names.size(); ++f)
        if (names[f] == "view 0,0" && names[f + 48] == "view 6,6") return static_cast<gbrl::index_t>(f);
    return -1;
}

template <class Ensemble>
int explain_model(const Ensemble& model, const rollout_data& data, const std::vector<std::string>& output_names,
                  const explain_options& options) {
    namespace fs = std::filesystem;
    fs::create_directories(options.out);
    const gbrl::index_t n_features = model.settings().n_numeric + model.settings().n_categorical;
    const gbrl::index_t n_outputs = model.n_outputs();
    const gbrl::tree_range all{0, model.n_trees()};
    bool recorded = true;
    for (gbrl::index_t t = 0; t < model.n_trees(); ++t) recorded = recorded && model.forest().has_statistics(t);

    // SHAP over the visited observations.
    shap_method method = options.method;
    if (method == shap_method::automatic) method = recorded ? shap_method::path_dependent : shap_method::interventional;
    if (method == shap_method::path_dependent && !recorded)
        throw gbrl::value_error("--shap path needs a model whose trees recorded their covers (saved by this "
                                "version); this one comes from a version 1 file: use --shap interventional");
    const auto features = gbrl::feature_view::of(data.numeric, data.codes);
    const auto start = std::chrono::steady_clock::now();
    gbrl::shap_values values;
    gbrl::index_t background_rows = 0;
    if (method == shap_method::path_dependent) {
        values = gbrl::path_dependent_shap(model, features, all);
    } else {
        background_rows = std::min<gbrl::index_t>(options.background, data.numeric.rows());
        gbrl::row_matrix numeric(background_rows, data.numeric.cols());
        gbrl::code_matrix codes(background_rows, data.codes.cols());
        for (gbrl::index_t b = 0; b < background_rows; ++b) { // evenly spread over the samples
            const gbrl::index_t from = b * data.numeric.rows() / background_rows;
            numeric.row(b) = data.numeric.row(from);
            codes.row(b) = data.codes.row(from);
        }
        values = gbrl::interventional_shap(model, features, gbrl::feature_view::of(numeric, codes), all);
    }
    const double shap_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const gbrl::row_matrix mean_shap = gbrl::mean_absolute_shap(values);
    const gbrl::split_importance splits = gbrl::split_importances(
        model, all, recorded ? gbrl::importance_gains::required : gbrl::importance_gains::skipped);

    // importance.csv, rows by total mean |SHAP| over the outputs.
    std::vector<gbrl::index_t> order(static_cast<std::size_t>(n_features));
    std::iota(order.begin(), order.end(), 0);
    const auto total_shap = [&](gbrl::index_t f) { return mean_shap.row(f).cast<double>().sum(); };
    std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return total_shap(a) > total_shap(b); });
    {
        std::ofstream csv(options.out / "importance.csv");
        csv << "feature,kind,split_count,total_gain";
        for (const auto& name : output_names) csv << ",mean_abs_shap " << name;
        csv << '\n';
        for (const gbrl::index_t f : order) {
            const auto k = static_cast<std::size_t>(f);
            csv << '"' << data.feature_names[k] << "\"," << (f < model.settings().n_numeric ? "numeric" : "categorical")
                << ',' << splits.split_count[k] << ',';
            if (recorded) csv << splits.total_gain[k];
            for (gbrl::index_t d = 0; d < n_outputs; ++d) csv << ',' << mean_shap(f, d);
            csv << '\n';
        }
    }

    // shap_summary.svg: the 20 features with the largest mean |SHAP|, one segment per output.
    {
        std::vector<std::string> rows;
        std::vector<std::vector<double>> bars;
        for (std::size_t r = 0; r < std::min<std::size_t>(20, order.size()); ++r) {
            rows.push_back(data.feature_names[static_cast<std::size_t>(order[r])]);
            bars.emplace_back();
            for (gbrl::index_t d = 0; d < n_outputs; ++d) bars.back().push_back(mean_shap(order[r], d));
        }
        write_svg(options.out / "shap_summary.svg",
                  stacked_bars_svg(options.description.value("title", std::string("policy")) + ": mean |SHAP| over " +
                                       std::to_string(values.n_samples()) + " visited states",
                                   rows, output_names, bars,
                                   "mean |SHAP|, summed over the outputs (logits and value)"));
    }

    // shap_view.svg for MiniGrid: the 7x7 view as a heatmap per output.
    if (const gbrl::index_t view = minigrid_view_start(data.feature_names); view >= 0) {
        std::vector<std::vector<std::vector<double>>> maps;
        std::vector<std::string> captions;
        for (gbrl::index_t d = 0; d < n_outputs; ++d) {
            maps.emplace_back(7, std::vector<double>(7, 0.0));
            for (int i = 0; i < 7; ++i)
                for (int j = 0; j < 7; ++j)
                    maps.back()[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] =
                        mean_shap(view + i * 7 + j, d);
            std::string caption;
            for (gbrl::index_t f = view + 49; f < n_features; ++f)
                caption += (caption.empty() ? "" : ", ") + data.feature_names[static_cast<std::size_t>(f)] + " " +
                           svg_number(mean_shap(f, d));
            captions.push_back(caption);
        }
        write_svg(
            options.out / "shap_view.svg",
            heatmaps_svg(options.description.value("title", std::string("policy")) + ": mean |SHAP| of the view cells",
                         output_names, maps, 3, 6, captions));
    }

    // Drawings: the first trees, and the whole ensemble summarised.
    gbrl::dot_options dot;
    dot.feature_names = data.feature_names;
    dot.output_names = output_names;
    const gbrl::index_t drawn = std::min<gbrl::index_t>(options.drawn_trees, model.n_trees());
    if (drawn > 0) {
        std::ofstream(options.out / "trees.dot") << gbrl::trees_to_dot(model, {0, drawn}, dot);
        std::ofstream(options.out / "summary.dot") << gbrl::ensemble_summary_to_dot(model, all, dot);
    }

    // The standalone C export.
    gbrl::c_export_settings c_settings;
    c_settings.prefix = "gbrl_policy";
    const gbrl::c_export_files c_float = gbrl::export_c(model, c_settings);
    gbrl::write_c_export(c_float, options.out / "c");
    std::size_t fixed_bytes = 0;
    if (options.fixed_point) {
        c_settings.prefix = "gbrl_policy_fixed";
        c_settings.format = gbrl::c_number_format::fixed_point;
        const gbrl::c_export_files c_fixed = gbrl::export_c(model, c_settings);
        gbrl::write_c_export(c_fixed, options.out / "c");
        fixed_bytes = c_fixed.table_bytes;
    }

    nlohmann::json summary = options.description;
    summary["trees"] = model.n_trees();
    summary["outputs"] = output_names;
    summary["episodes"] = data.returns.size();
    summary["episode_returns"] = data.returns;
    summary["samples"] = values.n_samples();
    summary["shap_method"] = method == shap_method::path_dependent ? "path_dependent" : "interventional";
    if (background_rows > 0) summary["background_rows"] = background_rows;
    summary["shap_seconds"] = shap_seconds;
    summary["expected_value"] = std::vector<float>(values.expected_value().data(),
                                                   values.expected_value().data() + values.expected_value().size());
    summary["growth_statistics"] = recorded;
    summary["c_export_table_bytes"] = c_float.table_bytes;
    if (options.fixed_point) summary["c_export_fixed_point_table_bytes"] = fixed_bytes;
    std::ofstream(options.out / "explain.json") << summary.dump(2) << '\n';

    if (!options.quiet) {
        const double mean_return =
            data.returns.empty() ? 0.0
                                 : std::accumulate(data.returns.begin(), data.returns.end(), 0.0) / data.returns.size();
        std::printf("%zu episodes (mean return %.2f), %lld states explained by %s SHAP in %.2f s over %lld trees\n",
                    data.returns.size(), mean_return, static_cast<long long>(values.n_samples()),
                    method == shap_method::path_dependent ? "path-dependent" : "interventional", shap_seconds,
                    static_cast<long long>(model.n_trees()));
        std::printf("%-28s %8s", "feature (by mean |SHAP|)", "splits");
        for (const auto& name : output_names) std::printf(" %12.12s", name.c_str());
        std::printf("\n");
        for (std::size_t r = 0; r < std::min<std::size_t>(10, order.size()); ++r) {
            const gbrl::index_t f = order[r];
            std::printf("%-28.28s %8lld", data.feature_names[static_cast<std::size_t>(f)].c_str(),
                        static_cast<long long>(splits.split_count[static_cast<std::size_t>(f)]));
            for (gbrl::index_t d = 0; d < n_outputs; ++d) std::printf(" %12.4g", mean_shap(f, d));
            std::printf("\n");
        }
        std::printf("wrote importance.csv, shap_summary.svg%s, trees.dot, summary.dot, c/ and explain.json to %s\n",
                    minigrid_view_start(data.feature_names) >= 0 ? ", shap_view.svg" : "",
                    options.out.string().c_str());
    }
    return 0;
}

} // namespace gbrl_explain
