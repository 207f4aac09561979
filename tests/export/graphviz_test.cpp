// Graphviz drawings: every node and edge of the trees appears once with its test, categorical tests
// show the category's string, names and escaping are applied, bad options are refused, and (where
// Debian's graphviz is installed) `dot` accepts what is written. Also the split importances the
// drawings' summary shares its counting with.

#include <catch2/catch.hpp>
#include <gbrl/explain/feature_importance.hpp>
#include <gbrl/export/graphviz.hpp>
#include <gbrl/gbrl.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <vector>

#include "support/temporary_folder.hpp"
#include "support/test_support.hpp"
#include "support/version_one_model.hpp"

namespace {

using Catch::Matchers::Contains;
using gbrl::index_t;

/// A model with 2 numeric columns and one categorical column whose categories need escaping.
template <class Ensemble> Ensemble drawn_model(int n_trees) {
    gbrl::ensemble_settings s;
    s.n_outputs = 2;
    s.n_numeric = 2;
    s.n_categorical = 1;
    s.tree.max_depth = 3;
    s.tree.n_bins = 16;
    s.learning_rates = {{0, 2, gbrl_test::constant(0.3)}};
    s.n_threads = 1;
    Ensemble model(s);
    gbrl::rng random(5);
    const std::vector<std::string> words{"say \"hi\"", "back\\slash", "plain", "two\nlines"};
    for (int t = 0; t < n_trees; ++t) {
        gbrl::row_matrix x(300, 2), g(300, 2);
        gbrl::string_matrix strings(300, 1);
        for (index_t i = 0; i < 300; ++i) {
            x(i, 0) = static_cast<float>(random.uniform());
            x(i, 1) = static_cast<float>(random.uniform());
            const auto word = random.below(4);
            strings(i, 0) = words[static_cast<std::size_t>(word)];
            g(i, 0) = static_cast<float>((x(i, 0) > 0.5 ? 1.0 : -1.0) + (word == 0 ? 2.0 : 0.0));
            g(i, 1) = static_cast<float>(x(i, 1) - (word == 1 ? 1.5 : 0.0));
        }
        model.step(x, strings, g);
    }
    return model;
}

index_t count_of(const std::string& text, const std::regex& pattern) {
    return std::distance(std::sregex_iterator(text.begin(), text.end(), pattern), std::sregex_iterator());
}

using ensembles = std::tuple<gbrl::ensemble<gbrl::greedy<gbrl::l2>>, gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>>;

/// Nodes a drawing of tree t must have (edges: one fewer).
index_t expected_nodes(const gbrl::greedy_forest& forest, index_t t) {
    return forest.node_begin()[static_cast<std::size_t>(t) + 1] - forest.node_begin()[static_cast<std::size_t>(t)];
}
index_t expected_nodes(const gbrl::oblivious_forest& forest, index_t t) { return (index_t{2} << forest.depth(t)) - 1; }

template <class Ensemble> Ensemble without_statistics(const Ensemble& model) {
    return gbrl::from_json_document<Ensemble>(gbrl_test::version_one_document(model));
}

} // namespace

TEMPLATE_LIST_TEST_CASE("a tree drawing has every node and edge of the tree with its test and statistics",
                        "[export][graphviz]", ensembles) {
    const TestType model = drawn_model<TestType>(4);
    gbrl::dot_options options;
    options.feature_names = {"speed", "angle", "word"};
    options.output_names = {"left", "right"};
    for (index_t t = 0; t < model.n_trees(); ++t) {
        const std::string dot = gbrl::tree_to_dot(model, t, options);
        INFO(dot);
        const index_t nodes = expected_nodes(model.forest(), t);
        CHECK(count_of(dot, std::regex(R"(\n\s*t\d+_n\d+ \[label=)")) == nodes);
        CHECK(count_of(dot, std::regex("->")) == nodes - 1);
        CHECK(count_of(dot, std::regex(R"re(label="no")re")) == (nodes - 1) / 2);
        CHECK(count_of(dot, std::regex(R"(\\nn = )")) == nodes); // every node's cover
        CHECK_THAT(dot, Contains("left = ") && Contains("right = "));
        CHECK_THAT(dot, !Contains("x0") && !Contains("out0"));
    }
    const std::string all = gbrl::trees_to_dot(model, {0, model.n_trees()});
    CHECK(count_of(all, std::regex("subgraph cluster_")) == model.n_trees());
    // Default names, and the categorical column's strings escaped for DOT.
    CHECK_THAT(all, Contains("x0 > ") || Contains("x1 > "));
    CHECK_THAT(all, Contains(R"(c0 == say \"hi\")") || Contains(R"(c0 == back\\slash)") ||
                        Contains(R"(c0 == two\nlines)") || Contains("c0 == plain"));
    CHECK_THAT(all, !Contains("two\nlines"));
    options.show_statistics = false;
    CHECK_THAT(gbrl::trees_to_dot(model, {0, 2}, options), !Contains("n = ") && !Contains("gain = "));
    // A tree without statistics is drawn without them.
    CHECK_THAT(gbrl::trees_to_dot(without_statistics(model), {0, 2}), !Contains("n = ") && !Contains("gain = "));
}

TEMPLATE_LIST_TEST_CASE("the ensemble summary counts the splits per feature and each tree's first split",
                        "[export][graphviz]", ensembles) {
    const TestType model = drawn_model<TestType>(6);
    const std::string dot = gbrl::ensemble_summary_to_dot(model, {0, model.n_trees()});
    INFO(dot);
    const gbrl::split_importance importance = gbrl::split_importances(model, {0, model.n_trees()});
    for (index_t f = 0; f < 3; ++f) {
        const index_t splits = importance.split_count[static_cast<std::size_t>(f)];
        const std::string name = f < 2 ? gbrl::detail::concat("x", f) : std::string("c0");
        if (splits > 0) CHECK_THAT(dot, Contains(name + "\\n" + gbrl::detail::concat(splits) + " splits"));
    }
    index_t root_count = 0;
    const std::regex root_edge(R"re(root -> f\d+ \[label="(\d+)")re");
    for (auto it = std::sregex_iterator(dot.begin(), dot.end(), root_edge); it != std::sregex_iterator(); ++it)
        root_count += std::stoi((*it)[1]);
    CHECK(root_count == model.n_trees());
}

TEMPLATE_LIST_TEST_CASE("drawings refuse wrong names, precisions and tree ranges", "[export][graphviz]", ensembles) {
    const TestType model = drawn_model<TestType>(2);
    gbrl::dot_options options;
    options.feature_names = {"one", "two"};
    CHECK_THROWS_WITH(gbrl::tree_to_dot(model, 0, options), Contains("2 feature names for 3 features"));
    options.feature_names.clear();
    options.output_names = {"a", "b", "c"};
    CHECK_THROWS_AS(gbrl::tree_to_dot(model, 0, options), gbrl::value_error);
    options.output_names.clear();
    options.precision = 0;
    CHECK_THROWS_WITH(gbrl::tree_to_dot(model, 0, options), Contains("precision"));
    options.precision = 4;
    options.summary_min_edge_fraction = -0.5;
    CHECK_THROWS_WITH(gbrl::ensemble_summary_to_dot(model, {0, 1}, options), Contains("summary_min_edge_fraction"));
    options.summary_min_edge_fraction = 0.01;
    CHECK_THROWS_WITH(gbrl::tree_to_dot(model, 2), Contains("tree range [2, 3)"));
    CHECK_THROWS_AS(gbrl::trees_to_dot(model, {1, 1}), gbrl::value_error);
    CHECK_THROWS_AS(gbrl::ensemble_summary_to_dot(model, {-1, 1}), gbrl::value_error);
}

TEMPLATE_LIST_TEST_CASE("importances count splits and sum gains, and refuse gains of trees without statistics",
                        "[explain][importance]", ensembles) {
    const TestType model = drawn_model<TestType>(5);
    const auto all = gbrl::split_importances(model, {0, model.n_trees()});
    index_t total_splits = 0;
    double total_gain = 0;
    for (index_t t = 0; t < model.n_trees(); ++t)
        gbrl::for_each_split(model.forest(), t, [&](const gbrl::split_condition&, float gain) {
            ++total_splits;
            total_gain += gain;
        });
    index_t counted = 0;
    double summed = 0;
    for (std::size_t f = 0; f < 3; ++f) {
        counted += all.split_count[f];
        summed += all.total_gain[f];
    }
    CHECK(total_splits > 0);
    CHECK(counted == total_splits);
    CHECK(summed == Approx(total_gain).epsilon(1e-12));
    const auto first = gbrl::split_importances(model, {0, 2});
    const auto rest = gbrl::split_importances(model, {2, model.n_trees()});
    for (std::size_t f = 0; f < 3; ++f) CHECK(first.split_count[f] + rest.split_count[f] == all.split_count[f]);
    CHECK_THROWS_AS(gbrl::split_importances(model, {0, model.n_trees() + 1}), gbrl::value_error);

    // A version 1 model: counts work, gains are refused with the reason.
    const TestType loaded = without_statistics(model);
    CHECK_THROWS_WITH(gbrl::split_importances(loaded, {0, 1}), Contains("tree 0 has no recorded growth statistics"));
    CHECK(gbrl::split_importances(loaded, {0, loaded.n_trees()}, gbrl::importance_gains::skipped).split_count ==
          all.split_count);
}

TEST_CASE("mean absolute SHAP averages the magnitudes per feature and output", "[explain][importance]") {
    gbrl::shap_values values(3, 2, 2);
    const float v[3][2][2] = {{{1, -2}, {0, 3}}, {{-1, 2}, {0.5f, -3}}, {{4, 0}, {0, 0}}};
    for (index_t i = 0; i < 3; ++i)
        for (index_t f = 0; f < 2; ++f)
            for (index_t d = 0; d < 2; ++d) values(i, f, d) = v[i][f][d];
    const gbrl::row_matrix mean = gbrl::mean_absolute_shap(values);
    CHECK(mean(0, 0) == Approx(2.0));
    CHECK(mean(0, 1) == Approx(4.0 / 3));
    CHECK(mean(1, 0) == Approx(0.5 / 3));
    CHECK(mean(1, 1) == Approx(2.0));
    CHECK_THROWS_AS(gbrl::mean_absolute_shap(gbrl::shap_values(0, 2, 2)), gbrl::value_error);
}

// Hidden: run as CTest's export.graphviz_render, skipped (77) where graphviz's dot is not installed.
TEST_CASE("dot renders the drawings without errors", "[.dot_render]") {
    if (std::system("command -v dot > /dev/null 2>&1") != 0) {
        std::cout << "dot_render: SKIPPED, graphviz's dot is not installed (apt-get install graphviz)" << std::endl;
        std::exit(77);
    }
    const auto greedy = drawn_model<gbrl::ensemble<gbrl::greedy<gbrl::l2>>>(3);
    const auto oblivious = drawn_model<gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>>(3);
    const auto folder = gbrl_test::unique_temp_path("gbrl-graphviz-test");
    std::filesystem::create_directories(folder);
    const std::vector<std::pair<std::string, std::string>> drawings{
        {"greedy", gbrl::trees_to_dot(greedy, {0, 3})},
        {"oblivious", gbrl::trees_to_dot(oblivious, {0, 3})},
        {"summary", gbrl::ensemble_summary_to_dot(greedy, {0, 3})}};
    for (const auto& [name, dot] : drawings) {
        INFO(name);
        const auto path = folder / (name + ".dot");
        std::ofstream(path) << dot;
        const auto svg = folder / (name + ".svg");
        const auto err = folder / (name + ".err");
        const std::string command =
            "dot -Tsvg '" + path.string() + "' -o '" + svg.string() + "' 2> '" + err.string() + "'";
        CHECK(std::system(command.c_str()) == 0);
        std::ifstream errors(err);
        const std::string text((std::istreambuf_iterator<char>(errors)), std::istreambuf_iterator<char>());
        CHECK(text.empty());
        CHECK(std::filesystem::file_size(svg) > 200);
    }
    std::filesystem::remove_all(folder);
}
