// Determinism (same seed and data: the same ensemble bit for bit, whatever the thread count) and deep
// trees.

#include <catch2/catch.hpp>
#include <gbrl/boosting/ensemble.hpp>
#include <gbrl/boosting/supervised_fit.hpp>
#include <gbrl/core/rng.hpp>
#include <gbrl/core/threading.hpp>
#include <gbrl/learners/greedy.hpp>
#include <gbrl/learners/oblivious.hpp>
#include <gbrl/split/cosine.hpp>
#include <gbrl/split/l2.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include "support/test_support.hpp"

namespace {

using gbrl::index_t;
using gbrl_test::all_conditions;

constexpr index_t k_rows = 3000;
constexpr int k_numeric = 4;
constexpr int k_categorical = 2;
constexpr int k_outputs = 3;

struct data_set {
    gbrl::row_matrix numeric;
    gbrl::string_matrix strings;
    gbrl::row_matrix targets;
    gbrl::row_matrix gradients; // for one extra RL-style step
};

data_set make_data(std::uint64_t seed) {
    gbrl::rng random(seed);
    data_set data{gbrl::row_matrix(k_rows, k_numeric), gbrl::string_matrix(k_rows, k_categorical),
                  gbrl::row_matrix(k_rows, k_outputs), gbrl::row_matrix(k_rows, k_outputs)};
    for (index_t i = 0; i < k_rows; ++i) {
        for (index_t f = 0; f < k_numeric; ++f)
            data.numeric(i, f) = f == 3 ? static_cast<float>(random.below(6)) : static_cast<float>(random.uniform());
        const auto a = random.below(12);
        const auto b = random.below(30);
        data.strings(i, 0) = "colour" + std::to_string(a);
        data.strings(i, 1) = "shape" + std::to_string(b);
        for (index_t d = 0; d < k_outputs; ++d) {
            double y = std::sin(6 * data.numeric(i, d)) + 0.5 * data.numeric(i, 3);
            y += static_cast<index_t>(a % 3) == d ? 1.5 : 0.0;
            y += b < 5 ? -1.0 : 0.0;
            data.targets(i, d) = static_cast<float>(y + 0.2 * (random.uniform() - 0.5));
            data.gradients(i, d) = static_cast<float>(2 * random.uniform() - 1 + (a == 4 ? 1.0 : 0.0));
        }
    }
    return data;
}

gbrl::ensemble_settings settings_for(int n_threads, int max_depth) {
    gbrl::ensemble_settings s;
    s.n_outputs = k_outputs;
    s.n_numeric = k_numeric;
    s.n_categorical = k_categorical;
    s.tree.max_depth = max_depth;
    s.tree.n_bins = 64;
    s.tree.min_data_in_leaf = 3;
    s.tree.max_categorical_candidates = 30; // fewer than the 42 pairs present: the ranking is exercised
    s.feature_weights = {1.0, 0.8, 1.2, 1.0, 1.0, 0.9};
    s.n_threads = n_threads;
    s.seed = 1234;
    return s;
}

void check_identical(const gbrl::greedy_forest& a, const gbrl::greedy_forest& b) {
    CHECK(a.n_trees() == b.n_trees());
    CHECK(a.nodes() == b.nodes());
    CHECK(a.leaf_values() == b.leaf_values());
    CHECK(a.node_begin() == b.node_begin());
    CHECK(a.leaf_begin() == b.leaf_begin());
}

void check_identical(const gbrl::oblivious_forest& a, const gbrl::oblivious_forest& b) {
    CHECK(a.n_trees() == b.n_trees());
    CHECK(a.conditions() == b.conditions());
    CHECK(a.leaf_values() == b.leaf_values());
    CHECK(a.level_begin() == b.level_begin());
    CHECK(a.leaf_begin() == b.leaf_begin());
}

/// Depth of each greedy tree: the longest root-to-leaf path.
std::vector<int> greedy_depths(const gbrl::greedy_forest& forest) {
    std::vector<int> depths;
    for (index_t t = 0; t < forest.n_trees(); ++t) {
        const index_t begin = forest.node_begin()[static_cast<std::size_t>(t)];
        const index_t end = forest.node_begin()[static_cast<std::size_t>(t + 1)];
        std::vector<int> depth(static_cast<std::size_t>(end - begin), 0);
        int deepest = 0;
        for (index_t k = 0; k < end - begin; ++k) {
            const auto& node = forest.nodes()[static_cast<std::size_t>(begin + k)];
            deepest = std::max(deepest, depth[static_cast<std::size_t>(k)]);
            if (node.is_leaf()) continue;
            depth[static_cast<std::size_t>(node.left)] = depth[static_cast<std::size_t>(k)] + 1;
            depth[static_cast<std::size_t>(node.left + 1)] = depth[static_cast<std::size_t>(k)] + 1;
        }
        depths.push_back(deepest);
    }
    return depths;
}

int depth_of(const gbrl::greedy_forest& forest, index_t tree) {
    return greedy_depths(forest)[static_cast<std::size_t>(tree)];
}
int depth_of(const gbrl::oblivious_forest& forest, index_t tree) { return static_cast<int>(forest.depth(tree)); }

index_t n_leaves_of(const gbrl::greedy_forest& forest, index_t tree) {
    const auto t = static_cast<std::size_t>(tree);
    return (forest.leaf_begin()[t + 1] - forest.leaf_begin()[t]) / forest.n_outputs();
}
index_t n_leaves_of(const gbrl::oblivious_forest& forest, index_t tree) {
    const auto t = static_cast<std::size_t>(tree);
    return (forest.leaf_begin()[t + 1] - forest.leaf_begin()[t]) / forest.n_outputs();
}

} // namespace

TEMPLATE_TEST_CASE("the same seed and data give a bit-identical ensemble with one thread and with two",
                   "[learners][determinism]", gbrl::greedy<gbrl::l2>, gbrl::greedy<gbrl::cosine>,
                   gbrl::oblivious<gbrl::l2>, gbrl::oblivious<gbrl::cosine>) {
#if defined(_OPENMP)
    REQUIRE(gbrl::resolve_threads(2) == 2); // the two-thread run really takes the parallel paths
#endif
    const data_set data = make_data(77);
    gbrl::fit_settings fit;
    fit.iterations = 2;
    fit.batch_size = 1500; // minibatches in an order drawn from the seed

    gbrl::ensemble<TestType> one(settings_for(1, 4));
    gbrl::ensemble<TestType> two(settings_for(2, 4));
    const std::vector<double> history_one = gbrl::fit(one, data.numeric, data.strings, data.targets, fit);
    const std::vector<double> history_two = gbrl::fit(two, data.numeric, data.strings, data.targets, fit);
    one.step(data.numeric, data.strings, data.gradients);
    two.step(data.numeric, data.strings, data.gradients);

    REQUIRE(one.n_trees() == 3);
    CHECK(history_one == history_two);
    CHECK(history_one.back() < history_one.front()); // the fit learns something
    CHECK(one.bias() == two.bias());
    for (int c = 0; c < k_categorical; ++c) CHECK(one.categories().names(c) == two.categories().names(c));
    check_identical(one.forest(), two.forest());

    const gbrl::row_matrix predicted_one = one.predict(data.numeric, data.strings);
    const gbrl::row_matrix predicted_two = two.predict(data.numeric, data.strings);
    CHECK(predicted_one == predicted_two);

    // The trees are real ones that use numeric and categorical features.
    const auto conditions = all_conditions(one.forest());
    const auto categorical = std::count_if(conditions.begin(), conditions.end(),
                                           [](const gbrl::split_condition& c) { return c.feature >= k_numeric; });
    CHECK(conditions.size() >= 3 * 3);
    CHECK(categorical > 0);
    CHECK(categorical < static_cast<std::ptrdiff_t>(conditions.size()));
}

TEMPLATE_TEST_CASE("trees of max_depth 10 reach depth 10 on data that supports it", "[learners][depth]",
                   gbrl::greedy<gbrl::l2>, gbrl::greedy<gbrl::cosine>, gbrl::oblivious<gbrl::l2>,
                   gbrl::oblivious<gbrl::cosine>) {
    const data_set data = make_data(78);
    auto settings = settings_for(1, 10);
    settings.tree.n_bins = 256;
    settings.tree.min_data_in_leaf = 0;
    settings.feature_weights.clear(); // weights below 1 would stop nodes whose gain turns negative
    gbrl::ensemble<TestType> model(settings);
    model.step(data.numeric, data.strings, data.gradients);
    REQUIRE(model.n_trees() == 1);
    CHECK(depth_of(model.forest(), 0) == 10);
    const index_t n_leaves = n_leaves_of(model.forest(), 0);
    if constexpr (std::is_same_v<typename TestType::forest_type, gbrl::oblivious_forest>)
        CHECK(n_leaves == 1024);
    else
        CHECK(n_leaves > 128); // depth 10 alone needs only 11 leaves

    // The deep tree routes every training sample to a leaf whose value is its leaf's mean gradient
    // times -lr: summed over the samples of each leaf, predictions reproduce the gradient totals.
    const gbrl::row_matrix predicted = model.predict(data.numeric, data.strings);
    double predicted_sum = 0;
    double gradient_sum = 0;
    for (index_t i = 0; i < k_rows; ++i)
        for (index_t d = 0; d < k_outputs; ++d) {
            predicted_sum += predicted(i, d);
            gradient_sum += data.gradients(i, d);
        }
    CHECK(predicted_sum == Approx(-0.1 * gradient_sum).epsilon(1e-4));
}
