// Learning-rate slices and schedules: each new tree's leaves hold -lr_d(t) * (mean raw gradient of the
// leaf's samples), with the rate of output d's slice at tree t, recomputed here from the step's samples.

#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "support/test_support.hpp"

namespace {

using gbrl::index_t;
using gbrl_test::constant;
using gbrl_test::label;

using greedy_l2 = gbrl::ensemble<gbrl::greedy<gbrl::l2>>;
using oblivious_cosine = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;

gbrl::lr_schedule linear(double init, double stop, long long n_trees) {
    return {gbrl::schedule_kind::linear, init, stop, n_trees};
}

/// Leaf index (within the tree) that the newest greedy tree gives one sample, walked from the arrays.
index_t leaf_of(const gbrl::greedy_forest& forest, index_t tree, const float* numeric, const std::int32_t* codes) {
    const auto& nodes = forest.nodes();
    const auto root = static_cast<std::size_t>(forest.node_begin()[static_cast<std::size_t>(tree)]);
    std::size_t node = 0;
    while (nodes[root + node].leaf < 0) {
        const gbrl::split_condition& c = nodes[root + node].condition;
        const bool right = c.feature < forest.n_numeric() ? numeric[c.feature] > c.threshold
                                                          : codes[c.feature - forest.n_numeric()] == c.category;
        node = static_cast<std::size_t>(nodes[root + node].left) + (right ? 1 : 0);
    }
    return nodes[root + node].leaf;
}

index_t leaf_of(const gbrl::oblivious_forest& forest, index_t tree, const float* numeric, const std::int32_t* codes) {
    const auto t = static_cast<std::size_t>(tree);
    index_t leaf = 0;
    for (index_t l = forest.level_begin()[t]; l < forest.level_begin()[t + 1]; ++l) {
        const gbrl::split_condition& c = forest.conditions()[static_cast<std::size_t>(l)];
        const bool right = c.feature < forest.n_numeric() ? numeric[c.feature] > c.threshold
                                                          : codes[c.feature - forest.n_numeric()] == c.category;
        leaf = 2 * leaf + (right ? 1 : 0);
    }
    return leaf;
}

/// Steps once on a random batch and checks every leaf of the new tree against -lr_d(t) * mean gradient,
/// with rates(t, d) the rate the test expects. Returns the number of non-empty leaves.
template <class Ensemble, class Rates>
index_t step_and_check_leaves(Ensemble& model, gbrl::rng& random, index_t rows, Rates rates) {
    const int n_outputs = model.n_outputs();
    gbrl::row_matrix numeric(rows, 2);
    gbrl::string_matrix strings(rows, 1);
    gbrl::row_matrix gradients(rows, n_outputs);
    for (index_t i = 0; i < rows; ++i) {
        numeric(i, 0) = static_cast<float>(2 * random.uniform() - 1);
        numeric(i, 1) = static_cast<float>(random.uniform());
        strings(i, 0) = label("c", random.below(3));
        for (int d = 0; d < n_outputs; ++d)
            gradients(i, d) = static_cast<float>((numeric(i, 0) > 0.2f ? 2.0 : -1.0) * (d + 1) +
                                                 (strings(i, 0) == "c1" ? 3.0 : 0.0) + 0.5 * random.uniform());
    }
    const index_t tree = model.step(numeric, strings, gradients);
    REQUIRE(tree == model.n_trees() - 1);
    const gbrl::code_matrix codes = model.categories().lookup(strings);

    const auto& forest = model.forest();
    const index_t first_value = forest.leaf_begin()[static_cast<std::size_t>(tree)];
    const index_t n_leaves = (forest.leaf_begin()[static_cast<std::size_t>(tree) + 1] - first_value) / n_outputs;
    REQUIRE(n_leaves >= 2);
    std::vector<std::vector<double>> sums(static_cast<std::size_t>(n_leaves),
                                          std::vector<double>(static_cast<std::size_t>(n_outputs), 0.0));
    std::vector<index_t> counts(static_cast<std::size_t>(n_leaves), 0);
    for (index_t i = 0; i < rows; ++i) {
        const index_t leaf = leaf_of(forest, tree, numeric.data() + i * 2, codes.data() + i);
        REQUIRE(leaf >= 0);
        REQUIRE(leaf < n_leaves);
        counts[static_cast<std::size_t>(leaf)] += 1;
        for (int d = 0; d < n_outputs; ++d)
            sums[static_cast<std::size_t>(leaf)][static_cast<std::size_t>(d)] += gradients(i, d);
    }
    index_t non_empty = 0;
    for (index_t leaf = 0; leaf < n_leaves; ++leaf) {
        const auto count = counts[static_cast<std::size_t>(leaf)];
        non_empty += count > 0 ? 1 : 0;
        for (int d = 0; d < n_outputs; ++d) {
            const double mean =
                count == 0 ? 0.0 : sums[static_cast<std::size_t>(leaf)][static_cast<std::size_t>(d)] / count;
            const double expected = -rates(tree, d) * mean;
            const float stored = forest.leaf_values()[static_cast<std::size_t>(first_value + leaf * n_outputs + d)];
            INFO("tree " << tree << ", leaf " << leaf << " (" << count << " samples), output " << d);
            CHECK(stored == Approx(expected).epsilon(1e-6).margin(1e-7));
        }
    }
    return non_empty;
}

} // namespace

TEST_CASE("a linear schedule moves from init to stop over n_trees and then stays", "[boosting][learning_rate]") {
    const gbrl::lr_schedule down = linear(0.5, 0.1, 4);
    CHECK(down.at(0) == Approx(0.5).epsilon(1e-12));
    CHECK(down.at(1) == Approx(0.4).epsilon(1e-12));
    CHECK(down.at(2) == Approx(0.3).epsilon(1e-12));
    CHECK(down.at(3) == Approx(0.2).epsilon(1e-12));
    CHECK(down.at(4) == Approx(0.1).epsilon(1e-12));
    CHECK(down.at(5) == Approx(0.1).epsilon(1e-12));
    CHECK(down.at(1000000) == Approx(0.1).epsilon(1e-12));

    const gbrl::lr_schedule up = linear(0.1, 0.3, 8);
    CHECK(up.at(0) == Approx(0.1).epsilon(1e-12));
    CHECK(up.at(2) == Approx(0.15).epsilon(1e-12));
    CHECK(up.at(6) == Approx(0.25).epsilon(1e-12));
    CHECK(up.at(8) == Approx(0.3).epsilon(1e-12));
    CHECK(up.at(9) == Approx(0.3).epsilon(1e-12));

    const gbrl::lr_schedule one_tree = linear(0.7, 0.0, 1);
    CHECK(one_tree.at(0) == Approx(0.7).epsilon(1e-12));
    CHECK(one_tree.at(1) == 0.0);
    CHECK(one_tree.at(2) == 0.0);

    const gbrl::lr_schedule flat = constant(0.03);
    CHECK(flat.at(0) == 0.03);
    CHECK(flat.at(17) == 0.03);
    // A constant schedule uses init, whatever stop and n_trees say.
    const gbrl::lr_schedule constant_with_stop{gbrl::schedule_kind::constant, 0.2, 0.9, 5};
    CHECK(constant_with_stop.at(3) == 0.2);
    CHECK(constant_with_stop.at(10) == 0.2);
}

TEST_CASE("the ensemble reports each output's rate from its own slice", "[boosting][learning_rate]") {
    gbrl::ensemble_settings s;
    s.n_outputs = 5;
    s.n_numeric = 1;
    s.learning_rates = {{3, 5, linear(1.0, 0.0, 10)}, {0, 3, constant(0.25)}}; // slices in any order
    const greedy_l2 model(s);
    for (index_t t : {0, 1, 5, 10, 20}) {
        for (int d = 0; d < 3; ++d) CHECK(model.learning_rate(t, d) == 0.25);
        const double expected = t >= 10 ? 0.0 : 1.0 - 0.1 * static_cast<double>(t);
        for (int d = 3; d < 5; ++d) CHECK(model.learning_rate(t, d) == Approx(expected).margin(1e-12));
    }
    gbrl::ensemble_settings defaults;
    defaults.n_outputs = 2;
    defaults.n_numeric = 1;
    const greedy_l2 plain(defaults);
    CHECK(plain.learning_rate(0, 0) == 0.1);
    CHECK(plain.learning_rate(123, 1) == 0.1);
}

TEMPLATE_TEST_CASE("each new tree's leaves are -lr_d(t) times the mean gradient of their samples",
                   "[boosting][learning_rate]", greedy_l2, oblivious_cosine) {
    // D = 3: outputs 0 and 1 decay linearly 0.5 -> 0.1 over 4 trees, output 2 is constant 0.2.
    gbrl::ensemble_settings s;
    s.n_outputs = 3;
    s.n_numeric = 2;
    s.n_categorical = 1;
    s.tree.max_depth = 3;
    s.tree.n_bins = 16;
    s.n_threads = 1;
    s.learning_rates = {{0, 2, linear(0.5, 0.1, 4)}, {2, 3, constant(0.2)}};
    TestType model(s);
    const std::vector<double> policy_rates{0.5, 0.4, 0.3, 0.2, 0.1, 0.1, 0.1};
    const auto rates = [&](index_t tree, int output) {
        return output < 2 ? policy_rates[static_cast<std::size_t>(tree)] : 0.2;
    };
    gbrl::rng random(5);
    const std::vector<index_t> batch_rows{200, 150, 333, 64, 200, 97, 500};
    for (std::size_t t = 0; t < batch_rows.size(); ++t) {
        const index_t non_empty = step_and_check_leaves(model, random, batch_rows[t], rates);
        CHECK(non_empty >= 2);
        for (int d = 0; d < 3; ++d) CHECK(model.learning_rate(static_cast<index_t>(t), d) == Approx(rates(t, d)));
    }
    CHECK(model.n_trees() == 7);
}

TEST_CASE("a zero learning rate leaves its outputs untouched", "[boosting][learning_rate]") {
    gbrl::ensemble_settings s;
    s.n_outputs = 2;
    s.n_numeric = 2;
    s.n_categorical = 1;
    s.n_threads = 1;
    s.learning_rates = {{0, 1, constant(0.0)}, {1, 2, linear(0.3, 0.0, 2)}};
    greedy_l2 model(s);
    gbrl::rng random(9);
    const auto rates = [&](index_t tree, int output) {
        return output == 0 ? 0.0 : 0.3 - 0.15 * std::min<index_t>(tree, 2);
    };
    for (int t = 0; t < 4; ++t) step_and_check_leaves(model, random, 120, rates);
    gbrl::row_matrix x = gbrl::row_matrix::Zero(3, 2);
    gbrl::string_matrix c{{"c0"}, {"c1"}, {"c2"}};
    const gbrl::row_matrix p = model.predict(x, c);
    for (index_t i = 0; i < 3; ++i) CHECK(p(i, 0) == 0.0f);
    // Trees 2 and 3 have rate 0 on output 1 too.
    for (std::size_t k = model.forest().leaf_begin()[2]; k < model.forest().leaf_values().size(); ++k)
        CHECK(model.forest().leaf_values()[k] == 0.0f);
}
