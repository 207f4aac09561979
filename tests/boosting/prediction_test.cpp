// Ensemble prediction against a plain walk of the forest arrays written out here; tree ranges; the
// prediction cache; unseen categories; string and pre-encoded categorical input.

#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "support/test_support.hpp"

namespace {

using gbrl::index_t;
using gbrl_test::all_conditions;
using gbrl_test::label;
using gbrl_test::n_different;

using greedy_l2 = gbrl::ensemble<gbrl::greedy<gbrl::l2>>;
using greedy_cosine = gbrl::ensemble<gbrl::greedy<gbrl::cosine>>;
using oblivious_l2 = gbrl::ensemble<gbrl::oblivious<gbrl::l2>>;
using oblivious_cosine_uniform = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>, gbrl::uniform>;

/// One batch: numeric columns in [-1, 1), categorical strings "v0", "v1", ..., and gradients that
/// depend on numeric feature 0 and on categorical features 0 and 1, so that trees split on both kinds.
struct batch {
    gbrl::row_matrix numeric;
    gbrl::string_matrix strings;
    gbrl::row_matrix gradients;
};

batch make_batch(gbrl::rng& random, index_t rows, int n_numeric, int n_categorical, int n_outputs) {
    batch b{gbrl::row_matrix(rows, n_numeric), gbrl::string_matrix(rows, n_categorical),
            gbrl::row_matrix(rows, n_outputs)};
    for (index_t i = 0; i < rows; ++i) {
        for (int f = 0; f < n_numeric; ++f) b.numeric(i, f) = static_cast<float>(2 * random.uniform() - 1);
        for (int c = 0; c < n_categorical; ++c)
            b.strings(i, c) = label("v", random.below(static_cast<std::uint64_t>(4 + c)));
        for (int d = 0; d < n_outputs; ++d) {
            double g = 0.3 * (2 * random.uniform() - 1);
            if (n_numeric > 0) g += std::sin(3.0 * b.numeric(i, 0) + d);
            if (n_categorical > 0 && b.strings(i, 0) == "v1") g += 1.5 * (d + 1);
            if (n_categorical > 1 && b.strings(i, 1) == "v2") g -= 1.0;
            b.gradients(i, d) = static_cast<float>(g);
        }
    }
    return b;
}

gbrl::ensemble_settings settings_of(int n_outputs, int n_numeric, int n_categorical, int max_depth = 4) {
    gbrl::ensemble_settings s;
    s.n_outputs = n_outputs;
    s.n_numeric = n_numeric;
    s.n_categorical = n_categorical;
    s.tree.max_depth = max_depth;
    s.tree.n_bins = 32;
    s.n_threads = 1; // the thread-count test below runs two
    return s;
}

/// Offset into forest.leaf_values() of the leaf a greedy tree sends one sample to, walked from the
/// node arrays: numeric "x > threshold" and categorical "code == category" go to left + 1.
index_t naive_leaf_offset(const gbrl::greedy_forest& forest, index_t tree, const float* numeric,
                          const std::int32_t* codes) {
    const std::vector<gbrl::greedy_node>& nodes = forest.nodes();
    const auto root = static_cast<std::size_t>(forest.node_begin()[static_cast<std::size_t>(tree)]);
    const index_t n_numeric = forest.n_numeric();
    std::size_t node = 0;
    int visited = 0;
    while (nodes[root + node].leaf < 0) {
        if (++visited > gbrl::k_max_tree_depth) FAIL("a path of tree " << tree << " is longer than any tree");
        const gbrl::split_condition& c = nodes[root + node].condition;
        bool right = false;
        if (c.feature < n_numeric)
            right = numeric[c.feature] > c.threshold;
        else
            right = codes[c.feature - n_numeric] == c.category;
        node = static_cast<std::size_t>(nodes[root + node].left) + (right ? 1 : 0);
    }
    return forest.leaf_begin()[static_cast<std::size_t>(tree)] + nodes[root + node].leaf * forest.n_outputs();
}

/// The same for an oblivious tree: level l's decision is bit depth - 1 - l of the leaf index.
index_t naive_leaf_offset(const gbrl::oblivious_forest& forest, index_t tree, const float* numeric,
                          const std::int32_t* codes) {
    const auto t = static_cast<std::size_t>(tree);
    const index_t first = forest.level_begin()[t];
    const index_t depth = forest.level_begin()[t + 1] - first;
    const index_t n_numeric = forest.n_numeric();
    index_t leaf = 0;
    for (index_t l = 0; l < depth; ++l) {
        const gbrl::split_condition& c = forest.conditions()[static_cast<std::size_t>(first + l)];
        bool right = false;
        if (c.feature < n_numeric)
            right = numeric[c.feature] > c.threshold;
        else
            right = codes[c.feature - n_numeric] == c.category;
        if (right) leaf += index_t{1} << (depth - 1 - l);
    }
    return forest.leaf_begin()[t] + leaf * forest.n_outputs();
}

/// bias + trees [first, last), each sample's trees added in tree order in float.
template <class Ensemble>
gbrl::row_matrix naive_predict(const Ensemble& model, const gbrl::row_matrix& numeric, const gbrl::code_matrix& codes,
                               index_t first, index_t last) {
    const index_t rows = numeric.cols() > 0 ? numeric.rows() : codes.rows();
    const index_t n_outputs = model.n_outputs();
    const std::vector<float>& values = model.forest().leaf_values();
    gbrl::row_matrix out(rows, n_outputs);
    for (index_t i = 0; i < rows; ++i) {
        for (index_t d = 0; d < n_outputs; ++d) out(i, d) = model.bias()[d];
        const float* x = numeric.data() + i * numeric.cols();
        const std::int32_t* c = codes.data() + i * codes.cols();
        for (index_t t = first; t < last; ++t) {
            const auto offset = static_cast<std::size_t>(naive_leaf_offset(model.forest(), t, x, c));
            for (index_t d = 0; d < n_outputs; ++d) out(i, d) += values[offset + static_cast<std::size_t>(d)];
        }
    }
    return out;
}

template <class Forest> index_t n_categorical_splits(const Forest& forest) {
    index_t count = 0;
    for (const auto& c : all_conditions(forest)) count += c.feature >= forest.n_numeric() ? 1 : 0;
    return count;
}

template <class Ensemble> void train(Ensemble& model, gbrl::rng& random, int steps, index_t rows) {
    const auto& s = model.settings();
    for (int k = 0; k < steps; ++k) {
        const batch b = make_batch(random, rows, s.n_numeric, s.n_categorical, s.n_outputs);
        if (s.n_categorical > 0)
            model.step(b.numeric, b.strings, b.gradients);
        else
            model.step(b.numeric, b.gradients);
    }
}

} // namespace

TEMPLATE_TEST_CASE("ensemble predictions equal a plain walk of every tree", "[boosting][predict]", greedy_l2,
                   greedy_cosine, oblivious_l2, oblivious_cosine_uniform) {
    gbrl::rng random(11);
    SECTION("numeric features") {
        TestType model(settings_of(3, 4, 0));
        train(model, random, 15, 300);
        REQUIRE(model.n_trees() == 15);
        const batch test = make_batch(random, 500, 4, 0, 3);
        const gbrl::code_matrix no_codes(500, 0);
        const gbrl::row_matrix predicted = model.predict(test.numeric);
        CHECK(n_different(predicted, naive_predict(model, test.numeric, no_codes, 0, 15)) == 0);
        CHECK(n_different(predicted, naive_predict(model, test.numeric, no_codes, 0, 0)) > 0); // trees matter
    }
    SECTION("numeric and categorical features") {
        TestType model(settings_of(3, 4, 2));
        train(model, random, 15, 300);
        REQUIRE(n_categorical_splits(model.forest()) > 0);
        REQUIRE(n_categorical_splits(model.forest()) < static_cast<index_t>(all_conditions(model.forest()).size()));
        const batch test = make_batch(random, 500, 4, 2, 3);
        const gbrl::code_matrix codes = model.categories().lookup(test.strings);
        const gbrl::row_matrix predicted = model.predict(test.numeric, test.strings);
        CHECK(n_different(predicted, naive_predict(model, test.numeric, codes, 0, 15)) == 0);
        CHECK(n_different(model.predict(test.numeric, codes), predicted) == 0);
    }
    SECTION("categorical features only") {
        TestType model(settings_of(2, 0, 2));
        train(model, random, 10, 300);
        REQUIRE(n_categorical_splits(model.forest()) > 0);
        const batch test = make_batch(random, 200, 0, 2, 2);
        const gbrl::code_matrix codes = model.categories().lookup(test.strings);
        const gbrl::row_matrix no_numeric(200, 0);
        const gbrl::row_matrix predicted = model.predict(no_numeric, codes);
        CHECK(n_different(predicted, naive_predict(model, no_numeric, codes, 0, 10)) == 0);
        CHECK(n_different(predicted, naive_predict(model, no_numeric, codes, 0, 0)) > 0);
        gbrl::prediction_cache cache = model.make_cache(no_numeric, test.strings);
        train(model, random, 3, 300);
        model.update(cache);
        CHECK(n_different(cache.predictions(), model.predict(no_numeric, test.strings)) == 0);
    }
    SECTION("deep trees") {
        TestType model(settings_of(2, 3, 1, 9));
        train(model, random, 6, 800);
        const batch test = make_batch(random, 300, 3, 1, 2);
        const gbrl::code_matrix codes = model.categories().lookup(test.strings);
        CHECK(n_different(model.predict(test.numeric, codes), naive_predict(model, test.numeric, codes, 0, 6)) == 0);
    }
}

TEMPLATE_TEST_CASE("prediction over a tree range is the bias plus those trees", "[boosting][predict][range]",
                   greedy_cosine, oblivious_l2) {
    gbrl::rng random(23);
    TestType model(settings_of(3, 3, 1));
    train(model, random, 12, 250);
    const batch test = make_batch(random, 300, 3, 1, 3);
    const gbrl::code_matrix codes = model.categories().lookup(test.strings);
    const auto features = gbrl::feature_view::of(test.numeric, codes);
    const std::vector<gbrl::tree_range> ranges{{0, 0}, {0, 12}, {3, 7}, {11, 12}, {5, 5}, {0, 1}, {6, 12}};
    for (const gbrl::tree_range range : ranges) {
        INFO("trees [" << range.first << ", " << range.last << ")");
        const gbrl::row_matrix predicted = model.predict(features, range);
        CHECK(n_different(predicted, naive_predict(model, test.numeric, codes, range.first, range.last)) == 0);
    }
    // An empty range is the bias alone, on every row.
    const gbrl::row_matrix bias_only = model.predict(features, {4, 4});
    for (index_t i = 0; i < bias_only.rows(); ++i) CHECK(bias_only.row(i) == model.bias().transpose());
}

TEMPLATE_TEST_CASE("the prediction cache equals a full predict bit for bit after every step", "[boosting][cache]",
                   greedy_l2, greedy_cosine, oblivious_l2, oblivious_cosine_uniform) {
    gbrl::rng random(37);
    TestType model(settings_of(3, 4, 2));
    gbrl::output_vector bias(3);
    bias << 0.25f, -1.5f, 3.0f;
    model.set_bias(bias);
    train(model, random, 1, 200); // the dictionary now knows the training categories
    batch fixed = make_batch(random, 400, 4, 2, 3);
    for (index_t i = 0; i < fixed.strings.rows(); i += 17) fixed.strings(i, 1) = "never-trained"; // unseen
    const gbrl::code_matrix codes = model.categories().lookup(fixed.strings);

    gbrl::prediction_cache every_step = model.make_cache(fixed.numeric, codes);
    gbrl::prediction_cache every_fourth = model.make_cache(fixed.numeric, fixed.strings);
    gbrl::prediction_cache from_the_middle;
    gbrl::row_matrix caller_storage = fixed.numeric;
    gbrl::prediction_cache own_copy = model.make_cache(caller_storage, codes);
    caller_storage.setConstant(100.0f); // the cache keeps its own observations
    REQUIRE(every_step.n_trees() == 1);

    for (int step = 1; step <= 30; ++step) {
        train(model, random, 1, 200);
        INFO("after step " << step << ", " << model.n_trees() << " trees");
        const gbrl::row_matrix full = model.predict(fixed.numeric, fixed.strings);
        model.update(every_step);
        CHECK(every_step.n_trees() == model.n_trees());
        CHECK(n_different(every_step.predictions(), full) == 0);
        if (step % 4 == 0 || step == 30) {
            model.update(every_fourth);
            CHECK(every_fourth.n_trees() == model.n_trees());
            CHECK(n_different(every_fourth.predictions(), full) == 0);
            model.update(every_fourth); // nothing new: unchanged
            CHECK(n_different(every_fourth.predictions(), full) == 0);
        } else {
            CHECK(every_fourth.n_trees() < model.n_trees());
        }
        if (step == 13) from_the_middle = model.make_cache(fixed.numeric, codes);
        if (step > 13 && step % 7 == 0) {
            model.update(from_the_middle);
            CHECK(n_different(from_the_middle.predictions(), full) == 0);
        }
    }
    model.update(own_copy);
    CHECK(n_different(own_copy.predictions(), model.predict(fixed.numeric, codes)) == 0);
    CHECK(n_different(every_step.predictions(), naive_predict(model, fixed.numeric, codes, 0, 31)) == 0);
}

TEMPLATE_TEST_CASE("a step on rows of a cache grows the tree of a step on those rows gathered", "[boosting][cache]",
                   greedy_l2, greedy_cosine, oblivious_l2, oblivious_cosine_uniform) {
    gbrl::rng random(43);
    TestType on_rows(settings_of(3, 4, 2));
    train(on_rows, random, 1, 200);
    TestType on_gathered = on_rows;
    const batch rollout = make_batch(random, 500, 4, 2, 3);
    const gbrl::code_matrix codes = on_rows.categories().lookup(rollout.strings);
    gbrl::prediction_cache cache = on_rows.make_cache(rollout.numeric, codes);
    for (int step = 0; step < 6; ++step) {
        std::vector<std::int32_t> rows;
        for (std::int32_t i = 0; i < 500; ++i)
            if (random.uniform() < 0.3) rows.push_back(i);
        rows.push_back(rows.front()); // a row may come twice
        const auto n = static_cast<index_t>(rows.size());
        gbrl::row_matrix gradients(n, 3);
        gbrl::row_matrix numeric(n, 4);
        gbrl::code_matrix gathered_codes(n, 2);
        for (index_t k = 0; k < n; ++k) {
            numeric.row(k) = rollout.numeric.row(rows[static_cast<std::size_t>(k)]);
            gathered_codes.row(k) = codes.row(rows[static_cast<std::size_t>(k)]);
            for (int d = 0; d < 3; ++d)
                gradients(k, d) =
                    static_cast<float>(numeric(k, 0) > 0 ? 1 - d : d) + static_cast<float>(random.uniform());
        }
        on_rows.step(cache, rows, gradients);
        on_gathered.step(numeric, gathered_codes, gradients);
        on_rows.update(cache);
        INFO("step " << step);
        CHECK(all_conditions(on_rows.forest()) == all_conditions(on_gathered.forest()));
        CHECK(on_rows.forest().leaf_values() == on_gathered.forest().leaf_values());
        CHECK(n_different(cache.predictions(), on_rows.predict(rollout.numeric, codes)) == 0);
    }
    const std::vector<std::int32_t> outside{0, 500};
    CHECK_THROWS_AS(on_rows.step(cache, outside, gbrl::row_matrix::Zero(2, 3)), gbrl::shape_error);
    CHECK_THROWS_WITH(on_rows.step(cache, outside, gbrl::row_matrix::Zero(2, 3)),
                      Catch::Contains("row 500 is not one of the cache's 500 rows"));
    const std::vector<std::int32_t> two{1, 2};
    CHECK_THROWS_AS(on_rows.step(cache, two, gbrl::row_matrix::Zero(3, 3)), gbrl::shape_error);
    TestType other(settings_of(3, 4, 2));
    CHECK_THROWS_WITH(other.step(cache, two, gbrl::row_matrix::Zero(2, 3)),
                      Catch::Contains("was not made by this ensemble"));
    gbrl::row_matrix bad = gbrl::row_matrix::Zero(2, 3);
    bad(1, 2) = std::nanf("");
    CHECK_THROWS_AS(on_rows.step(cache, two, bad), gbrl::error);
}

TEST_CASE("a cache made from strings before the dictionary knows them follows the dictionary", "[boosting][cache]") {
    // The cache is made on the rollout before any tree, as a trainer does; the steps then add the
    // rollout's categories to the dictionary.
    gbrl::rng random(41);
    greedy_cosine model(settings_of(2, 2, 2));
    const batch rollout = make_batch(random, 300, 2, 2, 2);
    gbrl::prediction_cache cache = model.make_cache(rollout.numeric, rollout.strings);
    for (int step = 0; step < 8; ++step) {
        const batch b = make_batch(random, 300, 2, 2, 2);
        model.step(rollout.numeric, rollout.strings, b.gradients);
        model.update(cache);
        INFO("after step " << step);
        CHECK(n_different(cache.predictions(), model.predict(rollout.numeric, rollout.strings)) == 0);
    }
    REQUIRE(n_categorical_splits(model.forest()) > 0);
}

TEMPLATE_TEST_CASE("an unseen category takes the not-equal branch of every split", "[boosting][predict][categorical]",
                   greedy_cosine, oblivious_cosine_uniform, greedy_l2, oblivious_l2) {
    // Category "quiet" is in the training data with zero gradients, so it ranks last among the
    // categorical candidates and, with one candidate fewer allowed than there are categories, no
    // split ever tests it: a sample with "quiet" matches no split.
    gbrl::rng random(53);
    gbrl::ensemble_settings s = settings_of(2, 2, 1);
    s.tree.max_categorical_candidates = 4;
    TestType model(s);
    for (int step = 0; step < 12; ++step) {
        batch b = make_batch(random, 300, 2, 1, 2);
        for (index_t i = 0; i < b.strings.rows(); i += 5) {
            b.strings(i, 0) = "quiet";
            b.gradients.row(i).setZero();
        }
        model.step(b.numeric, b.strings, b.gradients);
    }
    const std::int32_t quiet = model.categories().find(0, "quiet");
    REQUIRE(quiet >= 0);
    REQUIRE(model.categories().size(0) == 5);
    REQUIRE(n_categorical_splits(model.forest()) > 0);
    for (const auto& c : all_conditions(model.forest())) REQUIRE_FALSE((c.feature == 2 && c.category == quiet));

    const batch test = make_batch(random, 200, 2, 1, 2);
    gbrl::string_matrix as_quiet = test.strings;
    gbrl::string_matrix as_unknown = test.strings;
    for (index_t i = 0; i < test.strings.rows(); ++i) {
        as_quiet(i, 0) = "quiet";
        as_unknown(i, 0) = label("never seen ", static_cast<std::uint64_t>(i % 3));
    }
    const gbrl::row_matrix unknown = model.predict(test.numeric, as_unknown);
    CHECK(n_different(unknown, model.predict(test.numeric, as_quiet)) == 0);
    CHECK(model.categories().size(0) == 5); // prediction never adds categories
    const gbrl::code_matrix minus_one = gbrl::code_matrix::Constant(200, 1, gbrl::k_unseen_category);
    CHECK(model.categories().lookup(as_unknown) == minus_one);
    CHECK(n_different(unknown, model.predict(test.numeric, minus_one)) == 0);
    CHECK(n_different(unknown, naive_predict(model, test.numeric, minus_one, 0, model.n_trees())) == 0);
    // The categories the trees do test change the prediction.
    CHECK(n_different(unknown, model.predict(test.numeric, test.strings)) > 0);
}

TEMPLATE_TEST_CASE("a batch of strings and the same batch pre-encoded predict and train identically",
                   "[boosting][predict][categorical]", greedy_l2, oblivious_cosine_uniform) {
    gbrl::rng random(67);
    TestType by_strings(settings_of(3, 3, 2));
    TestType by_codes(settings_of(3, 3, 2));
    for (int step = 0; step < 10; ++step) {
        const batch b = make_batch(random, 250, 3, 2, 3);
        by_strings.step(b.numeric, b.strings, b.gradients);
        const gbrl::code_matrix codes = by_codes.categories().encode(b.strings, gbrl::unseen_category::add);
        by_codes.step(b.numeric, codes, b.gradients);
    }
    CHECK(by_strings.forest().leaf_values() == by_codes.forest().leaf_values());
    CHECK(all_conditions(by_strings.forest()) == all_conditions(by_codes.forest()));

    batch test = make_batch(random, 300, 3, 2, 3);
    test.strings(7, 0) = "unknown";
    test.strings(8, 1) = "unknown";
    const gbrl::row_matrix from_strings = by_strings.predict(test.numeric, test.strings);
    const gbrl::code_matrix looked_up = by_strings.categories().lookup(test.strings);
    const gbrl::code_matrix encoded = by_strings.categories().encode(test.strings, gbrl::unseen_category::unseen);
    CHECK(looked_up == encoded);
    CHECK(looked_up(7, 0) == gbrl::k_unseen_category);
    CHECK(n_different(from_strings, by_strings.predict(test.numeric, looked_up)) == 0);
    CHECK(n_different(from_strings, by_codes.predict(test.numeric, test.strings)) == 0);
    CHECK(n_different(from_strings, by_strings.make_cache(test.numeric, test.strings).predictions()) == 0);
    CHECK(n_different(from_strings, by_strings.make_cache(test.numeric, looked_up).predictions()) == 0);
}

TEST_CASE("predictions do not depend on the thread count", "[boosting][predict]") {
    gbrl::rng random(71);
    gbrl::ensemble_settings one = settings_of(2, 3, 1);
    one.n_threads = 1;
    gbrl::ensemble_settings two = one;
    two.n_threads = 2;
    gbrl::ensemble<gbrl::oblivious<gbrl::l2>> serial(one);
    gbrl::ensemble<gbrl::oblivious<gbrl::l2>> parallel(two);
    for (int step = 0; step < 4; ++step) {
        const batch b = make_batch(random, 400, 3, 1, 2);
        serial.step(b.numeric, b.strings, b.gradients);
        parallel.step(b.numeric, b.strings, b.gradients);
    }
    CHECK(serial.forest().leaf_values() == parallel.forest().leaf_values());
    const batch test = make_batch(random, 300, 3, 1, 2);
    CHECK(n_different(serial.predict(test.numeric, test.strings), parallel.predict(test.numeric, test.strings)) == 0);
}
