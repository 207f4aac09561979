// Path-dependent and interventional TreeSHAP against brute-force Shapley values (every feature
// subset) on random hand-built and fitted models of both tree kinds, with numeric and categorical
// features, several outputs and random tree ranges; local accuracy; symmetry and dummy; covers of
// zero; models without covers; thread counts.

#include <catch2/catch.hpp>
#include <gbrl/explain.hpp>
#include <gbrl/gbrl.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "explain/shap_reference.hpp"
#include "support/test_support.hpp"

namespace {

using gbrl::index_t;
using shap_reference::point;

constexpr std::int32_t k_categories = 4;

/// Observations: numeric uniform in [-1, 1), codes uniform in [0, k_categories), and now and then
/// an unseen code (k_unseen_category), which takes every split's "not equal" branch.
struct observations {
    gbrl::row_matrix numeric;
    gbrl::code_matrix codes;
    [[nodiscard]] gbrl::feature_view view() const { return gbrl::feature_view::of(numeric, codes); }
};

observations random_observations(gbrl::rng& random, index_t rows, int n_numeric, int n_categorical) {
    observations out{gbrl_test::uniform_matrix(random, rows, n_numeric), gbrl::code_matrix(rows, n_categorical)};
    for (index_t i = 0; i < out.codes.size(); ++i)
        out.codes.data()[i] =
            random.uniform() < 0.05 ? gbrl::k_unseen_category : static_cast<std::int32_t>(random.below(k_categories));
    return out;
}

gbrl::split_condition random_condition(gbrl::rng& random, int n_numeric, int n_categorical) {
    gbrl::split_condition c;
    c.feature = static_cast<std::int32_t>(random.below(static_cast<std::uint64_t>(n_numeric + n_categorical)));
    if (c.feature < n_numeric)
        c.threshold = static_cast<float>(1.6 * random.uniform() - 0.8);
    else
        c.category = static_cast<std::int32_t>(random.below(k_categories));
    return c;
}

/// A random cover: a few rows, sometimes none (zero_chance), as a node no training row reached.
float random_cover(gbrl::rng& random, double zero_chance) {
    return random.uniform() < zero_chance ? 0.0f : static_cast<float>(1 + random.below(20));
}

/// A random greedy tree: every node below max_depth splits with probability 0.8 (the root always),
/// leaves get random covers and inner nodes the sum of their children's.
gbrl::greedy_tree random_greedy_tree(gbrl::rng& random, int n_numeric, int n_categorical, int n_outputs, int max_depth,
                                     double zero_chance) {
    gbrl::greedy_tree tree;
    std::vector<int> depth{0};
    tree.nodes.emplace_back();
    for (std::size_t k = 0; k < tree.nodes.size(); ++k) {
        if (depth[k] < max_depth && (k == 0 || random.uniform() < 0.8)) {
            tree.nodes[k].condition = random_condition(random, n_numeric, n_categorical);
            tree.nodes[k].left = static_cast<std::int32_t>(tree.nodes.size());
            tree.nodes.emplace_back();
            tree.nodes.emplace_back();
            depth.push_back(depth[k] + 1);
            depth.push_back(depth[k] + 1);
        }
    }
    std::int32_t n_leaves = 0;
    for (auto& node : tree.nodes)
        if (node.left < 0) node.leaf = n_leaves++;
    tree.leaf_values.resize(static_cast<std::size_t>(n_leaves * n_outputs));
    for (float& v : tree.leaf_values) v = static_cast<float>(2 * random.uniform() - 1);
    tree.covers.assign(tree.nodes.size(), 0.0f);
    tree.gains.assign(tree.nodes.size(), 0.0f);
    for (std::size_t k = tree.nodes.size(); k-- > 0;) {
        const auto& node = tree.nodes[k];
        tree.covers[k] = node.is_leaf() ? random_cover(random, zero_chance)
                                        : tree.covers[static_cast<std::size_t>(node.left)] +
                                              tree.covers[static_cast<std::size_t>(node.left) + 1];
    }
    return tree;
}

gbrl::oblivious_tree random_oblivious_tree(gbrl::rng& random, int n_numeric, int n_categorical, int n_outputs,
                                           int depth, double zero_chance) {
    gbrl::oblivious_tree tree;
    for (int l = 0; l < depth; ++l) tree.levels.push_back(random_condition(random, n_numeric, n_categorical));
    const std::size_t n_leaves = std::size_t{1} << depth;
    tree.leaf_values.resize(n_leaves * static_cast<std::size_t>(n_outputs));
    for (float& v : tree.leaf_values) v = static_cast<float>(2 * random.uniform() - 1);
    for (std::size_t leaf = 0; leaf < n_leaves; ++leaf) tree.leaf_covers.push_back(random_cover(random, zero_chance));
    tree.level_gains.assign(static_cast<std::size_t>(depth), 0.0f);
    return tree;
}

/// A hand-built ensemble of n_trees random trees with covers, as a model restored from its parts.
template <class Model>
Model random_model(gbrl::rng& random, int n_numeric, int n_categorical, int n_outputs, int n_trees, int max_depth,
                   double zero_chance) {
    gbrl::ensemble_settings settings;
    settings.n_outputs = n_outputs;
    settings.n_numeric = n_numeric;
    settings.n_categorical = n_categorical;
    settings.n_threads = 1;
    typename Model::forest_type forest(n_outputs, n_numeric);
    for (int t = 0; t < n_trees; ++t) {
        const int depth = 1 + static_cast<int>(random.below(static_cast<std::uint64_t>(max_depth)));
        if constexpr (std::is_same_v<typename Model::forest_type, gbrl::greedy_forest>)
            forest.append(random_greedy_tree(random, n_numeric, n_categorical, n_outputs, depth, zero_chance));
        else
            forest.append(random_oblivious_tree(random, n_numeric, n_categorical, n_outputs, depth, zero_chance));
    }
    gbrl::category_dictionary categories(n_categorical);
    std::vector<std::string> names;
    for (std::int32_t k = 0; k < k_categories; ++k) names.push_back(gbrl_test::label("v", k));
    for (int c = 0; c < n_categorical; ++c)
        for (const std::string& name : names) categories.encode(c, name, gbrl::unseen_category::add);
    gbrl::output_vector bias(n_outputs);
    for (int d = 0; d < n_outputs; ++d) bias[d] = static_cast<float>(d) - 0.5f;
    return Model(settings, bias, std::move(categories), std::move(forest));
}

gbrl::tree_range random_range(gbrl::rng& random, index_t n_trees) {
    index_t a = static_cast<index_t>(random.below(static_cast<std::uint64_t>(n_trees + 1)));
    index_t b = static_cast<index_t>(random.below(static_cast<std::uint64_t>(n_trees + 1)));
    if (a > b) std::swap(a, b);
    return {a, b};
}

/// |a - b| within tolerance, relative to the larger of 1 and |b|.
bool close(double a, double b, double tolerance = 1e-5) {
    return std::abs(a - b) <= tolerance * std::max(1.0, std::abs(b));
}

/// Expected value plus the sum of the SHAP values is the prediction, for every sample and output.
template <class Model>
void check_local_accuracy(const Model& model, const observations& x, const gbrl::shap_values& shap,
                          gbrl::tree_range range) {
    const gbrl::row_matrix predicted = model.predict(x.numeric, x.codes, range);
    for (index_t i = 0; i < x.numeric.rows(); ++i)
        for (index_t d = 0; d < predicted.cols(); ++d) {
            double sum = shap.expected_value()[d];
            for (index_t f = 0; f < shap.n_features(); ++f) sum += shap(i, f, d);
            INFO("sample " << i << ", output " << d << ": expected + sum " << sum << ", prediction "
                           << predicted(i, d));
            REQUIRE(close(sum, predicted(i, d)));
        }
}

template <class Model>
void check_path_dependent_against_brute_force(const Model& model, const observations& x, gbrl::tree_range range) {
    const gbrl::shap_values shap = gbrl::path_dependent_shap(model, x.numeric, x.codes, range);
    const int n_features = static_cast<int>(x.numeric.cols() + x.codes.cols());
    REQUIRE(shap.n_samples() == x.numeric.rows());
    REQUIRE(shap.n_features() == n_features);
    REQUIRE(shap.n_outputs() == model.n_outputs());
    for (index_t i = 0; i < x.numeric.rows(); ++i) {
        std::vector<double> expected;
        const std::vector<double> phi = shap_reference::path_dependent(
            model.forest(), range.first, range.last, shap_reference::point_of(x.view(), i), n_features, &expected);
        for (int f = 0; f < n_features; ++f)
            for (int d = 0; d < model.n_outputs(); ++d) {
                INFO("sample " << i << ", feature " << f << ", output " << d << ", trees [" << range.first << ", "
                               << range.last << ")");
                REQUIRE(std::isfinite(shap(i, f, d)));
                REQUIRE(close(shap(i, f, d), phi[static_cast<std::size_t>(f * model.n_outputs() + d)]));
            }
        if (i == 0)
            for (int d = 0; d < model.n_outputs(); ++d)
                REQUIRE(close(shap.expected_value()[d], model.bias()[d] + expected[static_cast<std::size_t>(d)]));
    }
    check_local_accuracy(model, x, shap, range);
}

template <class Model>
void check_interventional_against_brute_force(const Model& model, const observations& x, const observations& background,
                                              gbrl::tree_range range) {
    const gbrl::shap_values shap =
        gbrl::interventional_shap(model, x.numeric, x.codes, background.numeric, background.codes, range);
    const int n_features = static_cast<int>(x.numeric.cols() + x.codes.cols());
    std::vector<point> rows;
    for (index_t b = 0; b < background.numeric.rows(); ++b)
        rows.push_back(shap_reference::point_of(background.view(), b));
    for (index_t i = 0; i < x.numeric.rows(); ++i) {
        const std::vector<double> phi = shap_reference::interventional(
            model.forest(), range.first, range.last, shap_reference::point_of(x.view(), i), rows, n_features);
        for (int f = 0; f < n_features; ++f)
            for (int d = 0; d < model.n_outputs(); ++d) {
                INFO("sample " << i << ", feature " << f << ", output " << d << ", trees [" << range.first << ", "
                               << range.last << ")");
                REQUIRE(close(shap(i, f, d), phi[static_cast<std::size_t>(f * model.n_outputs() + d)]));
            }
    }
    const gbrl::row_matrix background_predictions = model.predict(background.numeric, background.codes, range);
    for (int d = 0; d < model.n_outputs(); ++d)
        REQUIRE(close(shap.expected_value()[d], background_predictions.col(d).cast<double>().mean()));
    check_local_accuracy(model, x, shap, range);
}

using greedy_model = gbrl::ensemble<gbrl::greedy<gbrl::l2>>;
using oblivious_model = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;

} // namespace

TEMPLATE_TEST_CASE("path-dependent SHAP equals brute-force Shapley values on random hand-built models",
                   "[explain][shap][path_dependent]", greedy_model, oblivious_model) {
    gbrl::rng random(17);
    for (int trial = 0; trial < 40; ++trial) {
        const int n_numeric = static_cast<int>(random.below(4)) + (trial % 3 == 0 ? 0 : 1);
        const int n_categorical = static_cast<int>(random.below(3)) + (n_numeric == 0 ? 1 : 0);
        const int n_outputs = 1 + static_cast<int>(random.below(3));
        const int n_trees = 1 + static_cast<int>(random.below(6));
        const double zero_chance = trial % 2 == 0 ? 0.0 : 0.3;
        const auto model = random_model<TestType>(random, n_numeric, n_categorical, n_outputs, n_trees, 5, zero_chance);
        const observations x = random_observations(random, 6, n_numeric, n_categorical);
        check_path_dependent_against_brute_force(model, x, {0, model.n_trees()});
        check_path_dependent_against_brute_force(model, x, random_range(random, model.n_trees()));
    }
}

TEMPLATE_TEST_CASE("interventional SHAP equals brute-force Shapley values on random hand-built models",
                   "[explain][shap][interventional]", greedy_model, oblivious_model) {
    gbrl::rng random(29);
    for (int trial = 0; trial < 30; ++trial) {
        const int n_numeric = static_cast<int>(random.below(4)) + (trial % 3 == 0 ? 0 : 1);
        const int n_categorical = static_cast<int>(random.below(3)) + (n_numeric == 0 ? 1 : 0);
        const int n_outputs = 1 + static_cast<int>(random.below(3));
        const int n_trees = 1 + static_cast<int>(random.below(6));
        const auto model = random_model<TestType>(random, n_numeric, n_categorical, n_outputs, n_trees, 5, 0.2);
        const observations x = random_observations(random, 5, n_numeric, n_categorical);
        const observations background =
            random_observations(random, 1 + static_cast<index_t>(random.below(6)), n_numeric, n_categorical);
        check_interventional_against_brute_force(model, x, background, {0, model.n_trees()});
        check_interventional_against_brute_force(model, x, background, random_range(random, model.n_trees()));
    }
}

namespace {

/// A fitted model: steps on gradients that depend on numeric feature 0 and categorical features 0
/// and 1, so that its trees split on both kinds.
template <class Model>
Model fitted_model(gbrl::rng& random, const observations& train, int n_outputs, int n_trees, int depth) {
    gbrl::ensemble_settings settings;
    settings.n_outputs = n_outputs;
    settings.n_numeric = static_cast<int>(train.numeric.cols());
    settings.n_categorical = static_cast<int>(train.codes.cols());
    settings.tree.max_depth = depth;
    settings.tree.n_bins = 16;
    settings.n_threads = 1;
    Model model(settings);
    for (int c = 0; c < settings.n_categorical; ++c)
        for (std::int32_t k = 0; k < k_categories; ++k)
            model.categories().encode(c, gbrl_test::label("v", k), gbrl::unseen_category::add);
    gbrl::code_matrix codes = train.codes.cwiseMax(0); // training codes are known ones
    for (int t = 0; t < n_trees; ++t) {
        gbrl::row_matrix gradients(train.numeric.rows(), n_outputs);
        for (index_t i = 0; i < gradients.rows(); ++i)
            for (int d = 0; d < n_outputs; ++d) {
                double g = 0.3 * (2 * random.uniform() - 1) + std::sin(3.0 * train.numeric(i, 0) + d);
                if (codes(i, 0) == 1) g += 1.5 * (d + 1);
                if (codes.cols() > 1 && codes(i, 1) == 2) g -= 1.0;
                gradients(i, d) = static_cast<float>(g);
            }
        model.step(train.numeric, codes, gradients);
    }
    return model;
}

} // namespace

TEMPLATE_TEST_CASE("SHAP of fitted models equals brute-force Shapley values and is locally accurate", "[explain][shap]",
                   greedy_model, oblivious_model, gbrl::ensemble<gbrl::greedy<gbrl::cosine>>,
                   gbrl::ensemble<gbrl::oblivious<gbrl::l2>>) {
    gbrl::rng random(41);
    for (const int n_outputs : {1, 3}) {
        const observations train = random_observations(random, 300, 3, 2);
        const TestType model = fitted_model<TestType>(random, train, n_outputs, 12, 4);
        for (index_t t = 0; t < model.n_trees(); ++t) REQUIRE(model.forest().has_statistics(t));
        const observations x = random_observations(random, 8, 3, 2);
        const observations background = random_observations(random, 6, 3, 2);
        for (const gbrl::tree_range range :
             {gbrl::tree_range{0, model.n_trees()}, random_range(random, model.n_trees()), gbrl::tree_range{0, 3},
              gbrl::tree_range{9, 12}}) {
            check_path_dependent_against_brute_force(model, x, range);
            check_interventional_against_brute_force(model, x, background, range);
        }
        // Local accuracy on a larger model, where brute force would be slow: every training row too.
        const TestType larger = fitted_model<TestType>(random, train, n_outputs, 150, 5);
        const gbrl::tree_range all{0, larger.n_trees()};
        check_local_accuracy(larger, train, gbrl::path_dependent_shap(larger, train.numeric, train.codes, all), all);
        check_local_accuracy(
            larger, x, gbrl::interventional_shap(larger, x.numeric, x.codes, background.numeric, background.codes, all),
            all);
    }
}

TEST_CASE("two features used symmetrically get equal SHAP values, and a feature never split on gets 0",
          "[explain][shap][symmetry][dummy]") {
    // Features 0 and 1 enter every tree alike (f(x) = g(x0 > 0.2) + g(x1 > 0.2) plus an interaction,
    // both with the same covers); feature 2 is never split on.
    gbrl::greedy_forest greedy(2, 3);
    gbrl::oblivious_forest oblivious(2, 3);
    const auto numeric = [](std::int32_t feature, float threshold) {
        gbrl::split_condition c;
        c.feature = feature;
        c.threshold = threshold;
        return c;
    };
    for (const std::int32_t first : {0, 1}) {
        const std::int32_t second = 1 - first;
        // Leaves (00, 01, 10, 11) with the value symmetric under swapping the two features.
        const std::vector<float> values = {0.1f, -0.4f, 0.7f, 0.2f, 0.7f, 0.2f, 1.5f, -0.9f};
        const std::vector<float> covers = {6, 3, 3, 2};
        gbrl::greedy_tree tree;
        tree.nodes.resize(7);
        tree.nodes[0] = {numeric(first, 0.2f), 1, -1};
        tree.nodes[1] = {numeric(second, 0.2f), 3, -1};
        tree.nodes[2] = {numeric(second, 0.2f), 5, -1};
        for (std::int32_t leaf = 0; leaf < 4; ++leaf) tree.nodes[static_cast<std::size_t>(3 + leaf)].leaf = leaf;
        tree.leaf_values = values;
        tree.covers = {14, 9, 5, covers[0], covers[1], covers[2], covers[3]};
        tree.gains.assign(7, 0.0f);
        greedy.append(tree);
        oblivious.append({{numeric(first, 0.2f), numeric(second, 0.2f)}, values, covers, {0, 0}});
    }
    gbrl::ensemble_settings settings;
    settings.n_outputs = 2;
    settings.n_numeric = 3;
    const gbrl::output_vector bias = gbrl::output_vector::Zero(2);
    const greedy_model greedy_ensemble(settings, bias, gbrl::category_dictionary(0), greedy);
    const gbrl::ensemble<gbrl::oblivious<gbrl::l2>> oblivious_ensemble(settings, bias, gbrl::category_dictionary(0),
                                                                       oblivious);
    gbrl::row_matrix x(4, 3);
    x << 0.5f, 0.5f, 9.0f, -1.0f, -1.0f, 0.3f, 0.2f, 0.2f, -2.0f, 0.9f, 0.9f, 0.9f;
    // The background holds each row with its two features swapped too, so that it is symmetric.
    gbrl::row_matrix background(4, 3);
    background << 0.5f, -0.5f, 1.0f, -0.5f, 0.5f, 1.0f, 0.3f, 0.1f, -3.0f, 0.1f, 0.3f, -3.0f;
    const auto check = [&](const gbrl::shap_values& shap) {
        for (index_t i = 0; i < x.rows(); ++i)
            for (index_t d = 0; d < 2; ++d) {
                CHECK(shap(i, 0, d) == Approx(shap(i, 1, d)).margin(1e-6));
                CHECK(shap(i, 2, d) == 0.0f);
            }
    };
    check(gbrl::path_dependent_shap(greedy_ensemble, x));
    check(gbrl::path_dependent_shap(oblivious_ensemble, x));
    check(gbrl::interventional_shap(greedy_ensemble, x, background));
    check(gbrl::interventional_shap(oblivious_ensemble, x, background));
    // Not a vacuous symmetry: the features do carry attributions.
    CHECK(std::abs(gbrl::path_dependent_shap(greedy_ensemble, x)(0, 0, 0)) > 0.01);
}

TEST_CASE("path-dependent SHAP of a tree without covers names it and points to interventional SHAP",
          "[explain][shap][errors]") {
    gbrl::rng random(3);
    gbrl::greedy_forest forest(1, 2);
    forest.append(random_greedy_tree(random, 2, 0, 1, 3, 0.0));
    gbrl::greedy_tree bare = random_greedy_tree(random, 2, 0, 1, 3, 0.0);
    bare.covers.clear();
    bare.gains.clear();
    forest.append(bare);
    gbrl::ensemble_settings settings;
    settings.n_numeric = 2;
    const greedy_model model(settings, gbrl::output_vector::Zero(1), gbrl::category_dictionary(0), forest);
    const gbrl::row_matrix x = gbrl_test::uniform_matrix(random, 3, 2);
    REQUIRE_THROWS_WITH(gbrl::path_dependent_shap(model, x),
                        "path-dependent SHAP needs a model saved with covers; tree 1 has none; use interventional "
                        "SHAP with a background set");
    REQUIRE_THROWS_AS(gbrl::path_dependent_shap(model, x), gbrl::missing_covers_error);
    REQUIRE_THROWS_AS(gbrl::path_dependent_shap(model, x), gbrl::error);
    // The tree before it has covers, and interventional SHAP needs none.
    REQUIRE_NOTHROW(gbrl::path_dependent_shap(model, x, gbrl::tree_range{0, 1}));
    const gbrl::shap_values shap = gbrl::interventional_shap(model, x, x);
    check_local_accuracy(model, observations{x, gbrl::code_matrix(3, 0)}, shap, {0, 2});
}

TEST_CASE("SHAP rejects bad ranges, shapes and an empty background", "[explain][shap][errors]") {
    gbrl::rng random(5);
    const auto model = random_model<greedy_model>(random, 2, 1, 2, 3, 3, 0.0);
    const observations x = random_observations(random, 4, 2, 1);
    REQUIRE_THROWS_AS(gbrl::path_dependent_shap(model, x.numeric, x.codes, gbrl::tree_range{2, 4}), gbrl::value_error);
    REQUIRE_THROWS_AS(gbrl::path_dependent_shap(model, x.numeric), gbrl::shape_error);
    REQUIRE_THROWS_AS(
        gbrl::interventional_shap(model, x.numeric, x.codes, gbrl::row_matrix(0, 2), gbrl::code_matrix(0, 1)),
        gbrl::shape_error);
    const gbrl::shap_values empty = gbrl::path_dependent_shap(model, x.numeric, x.codes, gbrl::tree_range{1, 1});
    for (const float v : empty.data()) REQUIRE(v == 0.0f);
    REQUIRE(empty.expected_value() == model.bias());
}

TEST_CASE("SHAP values are the same bit for bit with one thread and two", "[explain][shap][threads]") {
    gbrl::rng random(11);
    const auto one = random_model<oblivious_model>(random, 3, 2, 3, 200, 5, 0.1);
    gbrl::ensemble_settings two_threads = one.settings();
    two_threads.n_threads = 2;
    const oblivious_model two(two_threads, one.bias(), one.categories(), one.forest());
    const observations x = random_observations(random, 100, 3, 2);
    const observations background = random_observations(random, 10, 3, 2);
    const auto a = gbrl::path_dependent_shap(one, x.numeric, x.codes);
    const auto b = gbrl::path_dependent_shap(two, x.numeric, x.codes);
    REQUIRE(std::equal(a.data().begin(), a.data().end(), b.data().begin(), b.data().end()));
    const auto c = gbrl::interventional_shap(one, x.numeric, x.codes, background.numeric, background.codes);
    const auto d = gbrl::interventional_shap(two, x.numeric, x.codes, background.numeric, background.codes);
    REQUIRE(std::equal(c.data().begin(), c.data().end(), d.data().begin(), d.data().end()));
    check_local_accuracy(one, x, a, {0, one.n_trees()});
    check_local_accuracy(one, x, c, {0, one.n_trees()});
}

TEST_CASE("SHAP of categorical strings equals SHAP of their codes, unknown strings included",
          "[explain][shap][categorical]") {
    gbrl::rng random(23);
    const observations train = random_observations(random, 200, 2, 2);
    const auto model = fitted_model<greedy_model>(random, train, 2, 6, 3);
    const observations x = random_observations(random, 9, 2, 2);
    gbrl::string_matrix strings(x.codes.rows(), x.codes.cols());
    for (index_t i = 0; i < x.codes.rows(); ++i)
        for (index_t c = 0; c < x.codes.cols(); ++c)
            strings(i, c) = x.codes(i, c) == gbrl::k_unseen_category ? std::string("never seen")
                                                                     : gbrl_test::label("v", x.codes(i, c));
    const gbrl::tree_range range{1, 5};
    const auto from_codes = gbrl::path_dependent_shap(model, x.numeric, x.codes, range);
    const auto from_strings = gbrl::path_dependent_shap(model, x.numeric, strings, range);
    REQUIRE(std::equal(from_codes.data().begin(), from_codes.data().end(), from_strings.data().begin(),
                       from_strings.data().end()));
    const auto against_codes = gbrl::interventional_shap(model, x.numeric, x.codes, train.numeric.topRows(5),
                                                         train.codes.topRows(5).cwiseMax(0), range);
    gbrl::string_matrix background(5, 2);
    for (index_t i = 0; i < 5; ++i)
        for (index_t c = 0; c < 2; ++c) background(i, c) = gbrl_test::label("v", std::max(0, train.codes(i, c)));
    const auto against_strings =
        gbrl::interventional_shap(model, x.numeric, strings, train.numeric.topRows(5), background, range);
    REQUIRE(std::equal(against_codes.data().begin(), against_codes.data().end(), against_strings.data().begin(),
                       against_strings.data().end()));
    // Categorical columns carry attributions: the gradients depend on categorical features 0 and 1.
    double categorical = 0;
    for (index_t i = 0; i < x.codes.rows(); ++i)
        categorical += std::abs(from_codes(i, 2, 0)) + std::abs(from_codes(i, 3, 0));
    CHECK(categorical > 0);
}

TEST_CASE("interventional SHAP of greedy trees too large for a bit word of decisions equals brute force",
          "[explain][shap][interventional]") {
    gbrl::rng random(31);
    index_t largest = 0;
    for (int trial = 0; trial < 6; ++trial) {
        const auto model = random_model<greedy_model>(random, 3, 1, 2, 3, 8, 0.1);
        for (index_t t = 0; t < model.n_trees(); ++t)
            largest = std::max(largest, model.forest().node_begin()[static_cast<std::size_t>(t) + 1] -
                                            model.forest().node_begin()[static_cast<std::size_t>(t)]);
        const observations x = random_observations(random, 4, 3, 1);
        const observations background = random_observations(random, 3, 3, 1);
        check_interventional_against_brute_force(model, x, background, {0, model.n_trees()});
        check_path_dependent_against_brute_force(model, x, {0, model.n_trees()});
    }
    REQUIRE(largest > 64); // some tree took the walk that tests the rows at every split
}
