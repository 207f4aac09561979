// Every bad input is refused with the library's exception, of the right kind, with a message that names
// the problem.

#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "support/test_support.hpp"

namespace {

using Catch::Contains;
using gbrl::index_t;
using gbrl_test::constant;

using greedy_l2 = gbrl::ensemble<gbrl::greedy<gbrl::l2>>;
using oblivious_cosine = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;

constexpr float k_nan = std::numeric_limits<float>::quiet_NaN();
constexpr float k_inf = std::numeric_limits<float>::infinity();

/// The expression throws Error (or a type derived from it) with a message containing text.
#define CHECK_THROWS_NAMING(expression, Error, text)                                                                   \
    do {                                                                                                               \
        CHECK_THROWS_AS(expression, Error);                                                                            \
        CHECK_THROWS_WITH(expression, Contains(text));                                                                 \
    } while (false)

/// 3 outputs, 2 numeric and 1 categorical feature.
gbrl::ensemble_settings good_settings() {
    gbrl::ensemble_settings s;
    s.n_outputs = 3;
    s.n_numeric = 2;
    s.n_categorical = 1;
    s.tree.max_depth = 3;
    s.tree.n_bins = 16;
    s.n_threads = 1;
    return s;
}

gbrl::row_matrix numeric_batch(index_t rows, index_t cols = 2) {
    gbrl::row_matrix x(rows, cols);
    for (index_t i = 0; i < rows; ++i)
        for (index_t f = 0; f < cols; ++f) x(i, f) = static_cast<float>(std::sin(1.7 * static_cast<double>(i + 3 * f)));
    return x;
}

gbrl::row_matrix gradient_batch(index_t rows, index_t cols = 3) {
    gbrl::row_matrix g(rows, cols);
    for (index_t i = 0; i < rows; ++i)
        for (index_t d = 0; d < cols; ++d) g(i, d) = static_cast<float>(std::cos(0.9 * static_cast<double>(i + d)));
    return g;
}

gbrl::string_matrix string_batch(index_t rows, index_t cols = 1) {
    gbrl::string_matrix s(rows, cols);
    for (index_t i = 0; i < rows; ++i)
        for (index_t c = 0; c < cols; ++c) s(i, c) = i % 3 == 0 ? "red" : "blue";
    return s;
}

/// A model that has grown two trees on "red" and "blue".
greedy_l2 trained() {
    greedy_l2 model(good_settings());
    model.step(numeric_batch(40), string_batch(40), gradient_batch(40));
    model.step(numeric_batch(40), string_batch(40), gradient_batch(40));
    return model;
}

void construct(const gbrl::ensemble_settings& s) { greedy_l2 model(s); }

} // namespace

TEST_CASE("observations with the wrong number of columns or rows are refused", "[boosting][bad_input]") {
    greedy_l2 model = trained();
    const gbrl::code_matrix codes = model.categories().lookup(string_batch(10));
    CHECK_THROWS_NAMING(model.step(numeric_batch(10, 3), codes, gradient_batch(10)), gbrl::shape_error,
                        "expected 2 numeric columns, got 3");
    CHECK_THROWS_NAMING(model.predict(numeric_batch(10, 1), codes), gbrl::shape_error,
                        "expected 2 numeric columns, got 1");
    CHECK_THROWS_NAMING(model.step(numeric_batch(10), string_batch(10, 2), gradient_batch(10)), gbrl::shape_error,
                        "categorical input has 2 columns");
    CHECK_THROWS_NAMING(model.predict(numeric_batch(10), string_batch(10, 0)), gbrl::shape_error,
                        "categorical input has 0 columns");
    CHECK_THROWS_NAMING(model.predict(numeric_batch(10)), gbrl::shape_error, "expected 1 categorical columns, got 0");
    CHECK_THROWS_NAMING(model.step(numeric_batch(10), codes.topRows(9), gradient_batch(10)), gbrl::shape_error,
                        "10 rows but categorical input has 9");
    CHECK_THROWS_NAMING(model.make_cache(numeric_batch(10), codes.topRows(7)), gbrl::shape_error,
                        "categorical input has 7");
    CHECK(model.n_trees() == 2); // nothing was added by the failed steps
}

TEST_CASE("gradients with the wrong rows or columns are refused", "[boosting][bad_input]") {
    greedy_l2 model = trained();
    CHECK_THROWS_NAMING(model.step(numeric_batch(10), string_batch(10), gradient_batch(9)), gbrl::shape_error,
                        "gradients has shape 9 x 3, expected 10 x 3");
    CHECK_THROWS_NAMING(model.step(numeric_batch(10), string_batch(10), gradient_batch(10, 2)), gbrl::shape_error,
                        "gradients has shape 10 x 2, expected 10 x 3");
    CHECK_THROWS_NAMING(model.step(numeric_batch(10), string_batch(10), gradient_batch(10, 4)), gbrl::shape_error,
                        "expected 10 x 3");
    CHECK(model.n_trees() == 2);
}

TEST_CASE("NaN and Inf in observations, gradients and targets are refused with their row and column",
          "[boosting][bad_input]") {
    greedy_l2 model = trained();
    gbrl::row_matrix x = numeric_batch(20);
    x(13, 1) = k_nan;
    CHECK_THROWS_NAMING(model.step(x, string_batch(20), gradient_batch(20)), gbrl::value_error,
                        "observation at row 13, column 1 is nan");
    CHECK_THROWS_NAMING(model.predict(x, string_batch(20)), gbrl::value_error, "row 13, column 1");
    x(13, 1) = 0;
    x(4, 0) = -k_inf;
    CHECK_THROWS_NAMING(model.step(x, string_batch(20), gradient_batch(20)), gbrl::value_error,
                        "observation at row 4, column 0 is -inf");
    CHECK_THROWS_NAMING(model.make_cache(x, string_batch(20)), gbrl::value_error, "row 4, column 0");

    gbrl::row_matrix g = gradient_batch(20);
    g(17, 2) = k_nan;
    CHECK_THROWS_NAMING(model.step(numeric_batch(20), string_batch(20), g), gbrl::value_error,
                        "gradients at row 17, column 2 is nan");
    g(17, 2) = 0;
    g(0, 1) = k_inf;
    CHECK_THROWS_NAMING(model.step(numeric_batch(20), string_batch(20), g), gbrl::value_error,
                        "gradients at row 0, column 1 is inf");
    CHECK(model.n_trees() == 2);

    greedy_l2 fresh(good_settings());
    gbrl::row_matrix y = gradient_batch(20);
    y(11, 0) = k_nan;
    gbrl::fit_settings fit;
    fit.iterations = 3;
    CHECK_THROWS_NAMING(gbrl::fit(fresh, numeric_batch(20), string_batch(20), y, fit), gbrl::value_error,
                        "targets at row 11, column 0 is nan");
    y(11, 0) = 0;
    y(19, 2) = -k_inf;
    CHECK_THROWS_NAMING(gbrl::fit(fresh, numeric_batch(20), string_batch(20), y, fit), gbrl::value_error,
                        "targets at row 19, column 2");
    CHECK_THROWS_NAMING(gbrl::fit(fresh, numeric_batch(20), string_batch(20), gradient_batch(20, 2), fit),
                        gbrl::shape_error, "targets has shape 20 x 2, expected 20 x 3");
    CHECK(fresh.n_trees() == 0);
    CHECK(fresh.bias() == gbrl::output_vector::Zero(3));
}

TEST_CASE("tree settings out of range are refused", "[boosting][bad_input]") {
    gbrl::ensemble_settings s = good_settings();
    s.tree.n_bins = 0;
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "n_bins must be in [1, 65535], got 0");
    s.tree.n_bins = gbrl::k_max_bins + 1;
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "n_bins must be in [1, 65535], got 65536");
    s.tree.n_bins = -3;
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "n_bins");
    s.tree.n_bins = gbrl::k_max_bins;
    CHECK_NOTHROW(construct(s));

    s = good_settings();
    s.tree.max_depth = 0;
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "max_depth must be in [1, 16], got 0");
    s.tree.max_depth = 17;
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "max_depth must be in [1, 16], got 17");
    s.tree.max_depth = 16;
    CHECK_NOTHROW(construct(s));
    s.tree.max_depth = 1;
    CHECK_NOTHROW(construct(s));

    s = good_settings();
    s.tree.min_data_in_leaf = -1;
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "min_data_in_leaf");
    s = good_settings();
    s.tree.max_categorical_candidates = -1;
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "max_categorical_candidates");
    s = good_settings();
    s.n_threads = -2;
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "n_threads");
    // Oblivious ensembles check the same settings.
    s = good_settings();
    s.tree.max_depth = 17;
    CHECK_THROWS_NAMING(oblivious_cosine{s}, gbrl::value_error, "max_depth");
}

TEST_CASE("an empty batch is refused", "[boosting][bad_input]") {
    greedy_l2 model = trained();
    const gbrl::row_matrix none(0, 2);
    CHECK_THROWS_NAMING(model.step(none, gbrl::string_matrix(0, 1), gbrl::row_matrix(0, 3)), gbrl::shape_error,
                        "step: the batch is empty");
    CHECK_THROWS_NAMING(model.predict(none, gbrl::string_matrix(0, 1)), gbrl::shape_error,
                        "predict: the batch is empty");
    greedy_l2 fresh(good_settings());
    gbrl::fit_settings fit;
    fit.iterations = 2;
    CHECK_THROWS_NAMING(gbrl::fit(fresh, none, gbrl::string_matrix(0, 1), gbrl::row_matrix(0, 3), fit),
                        gbrl::shape_error, "fit: the training set is empty");
    CHECK(model.n_trees() == 2);
}

TEST_CASE("learning-rate slices that do not partition the outputs are refused", "[boosting][bad_input]") {
    gbrl::ensemble_settings s = good_settings(); // 3 outputs
    s.learning_rates = {{0, 2, constant(0.1)}, {2, 4, constant(0.1)}};
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error,
                        "learning-rate slice 1 [2, 4) is not a non-empty range inside the 3 outputs");
    s.learning_rates = {{-1, 3, constant(0.1)}};
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "slice 0 [-1, 3)");
    s.learning_rates = {{0, 3, constant(0.1)}, {2, 2, constant(0.1)}};
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "slice 1 [2, 2) is not a non-empty range");
    s.learning_rates = {{0, 2, constant(0.1)}, {1, 3, constant(0.1)}};
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "slice 1 [1, 3) overlaps slice 0 at output 1");
    s.learning_rates = {{0, 1, constant(0.1)}, {2, 3, constant(0.1)}};
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "output 1 is in no learning-rate slice");
    s.learning_rates = {{0, 2, constant(0.1)}};
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "output 2 is in no learning-rate slice");
    s.learning_rates = {{0, 2, constant(0.1)}, {2, 3, constant(0.1)}};
    CHECK_NOTHROW(construct(s));
}

TEST_CASE("negative, NaN or infinite learning rates and empty linear schedules are refused", "[boosting][bad_input]") {
    gbrl::ensemble_settings s = good_settings();
    s.learning_rates = {{0, 2, constant(0.1)}, {2, 3, constant(-0.01)}};
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "slice 1 has rates -0.01 -> -0.01");
    s.learning_rates = {{0, 3, {gbrl::schedule_kind::linear, 0.1, -0.2, 5}}};
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "rates must be finite and >= 0");
    s.learning_rates = {{0, 3, {gbrl::schedule_kind::constant, std::nan(""), std::nan(""), 0}}};
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "slice 0 has rates nan");
    s.learning_rates = {{0, 3, {gbrl::schedule_kind::linear, 0.1, std::numeric_limits<double>::infinity(), 5}}};
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "rates must be finite");
    s.learning_rates = {{0, 3, {gbrl::schedule_kind::linear, 0.5, 0.1, 0}}};
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "slice 0 is linear over 0 trees; it needs at least 1");
    s.learning_rates = {{0, 3, {gbrl::schedule_kind::linear, 0.5, 0.1, -4}}};
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "linear over -4 trees");
    s.learning_rates = {{0, 3, {gbrl::schedule_kind::linear, 0.5, 0.1, 1}}};
    CHECK_NOTHROW(construct(s));
}

TEST_CASE("feature weights of the wrong length or sign are refused", "[boosting][bad_input]") {
    gbrl::ensemble_settings s = good_settings(); // 3 features
    s.feature_weights = {1.0, 1.0};
    CHECK_THROWS_NAMING(construct(s), gbrl::shape_error, "feature_weights has 2 values, the model has 3 features");
    s.feature_weights = {1.0, 1.0, 1.0, 1.0};
    CHECK_THROWS_NAMING(construct(s), gbrl::shape_error, "feature_weights has 4 values");
    s.feature_weights = {1.0, -0.5, 1.0};
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "feature weight 1 is -0.5");
    s.feature_weights = {1.0, 1.0, std::nan("")};
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "feature weight 2 is nan");
    s.feature_weights = {0.0, 2.0, 0.5};
    CHECK_NOTHROW(construct(s));
}

TEST_CASE("a categorical code the dictionary does not have is refused at step", "[boosting][bad_input]") {
    greedy_l2 model = trained(); // knows "red" (0) and "blue" (1)
    REQUIRE(model.categories().size(0) == 2);
    gbrl::code_matrix codes = gbrl::code_matrix::Zero(12, 1);
    codes(5, 0) = 2;
    CHECK_THROWS_NAMING(model.step(numeric_batch(12), codes, gradient_batch(12)), gbrl::value_error,
                        "categorical code 2 at row 5, categorical column 0 is not in the category dictionary");
    CHECK_THROWS_NAMING(model.predict(numeric_batch(12), codes), gbrl::value_error, "categorical code 2 at row 5");
    codes(5, 0) = gbrl::k_unseen_category; // fine for prediction, not for growing a tree
    CHECK_THROWS_NAMING(model.step(numeric_batch(12), codes, gradient_batch(12)), gbrl::value_error,
                        "categorical code -1 at row 5");
    CHECK_NOTHROW(model.predict(numeric_batch(12), codes));
    codes(5, 0) = -7;
    CHECK_THROWS_NAMING(model.predict(numeric_batch(12), codes), gbrl::value_error, "categorical code -7 at row 5");
    CHECK(model.n_trees() == 2);
    // The strict encoding refuses unknown strings by name.
    CHECK_THROWS_NAMING(model.categories().encode(0, "green", gbrl::unseen_category::reject), gbrl::value_error,
                        "unknown category \"green\"");
}

TEST_CASE("a bias of the wrong size or with NaN is refused", "[boosting][bad_input]") {
    greedy_l2 model = trained();
    CHECK_THROWS_NAMING(model.set_bias(gbrl::output_vector::Zero(2)), gbrl::shape_error,
                        "bias has 2 values, the model has 3 outputs");
    CHECK_THROWS_NAMING(model.set_bias(gbrl::output_vector::Zero(4)), gbrl::shape_error, "bias has 4 values");
    gbrl::output_vector bad = gbrl::output_vector::Ones(3);
    bad[1] = k_nan;
    CHECK_THROWS_NAMING(model.set_bias(bad), gbrl::value_error, "bias 1 is nan");
    bad[1] = 0;
    bad[2] = k_inf;
    CHECK_THROWS_NAMING(model.set_bias(bad), gbrl::value_error, "bias 2 is inf");
    CHECK(model.bias() == gbrl::output_vector::Zero(3)); // unchanged by the refused calls
}

TEST_CASE("a tree range outside the ensemble is refused", "[boosting][bad_input]") {
    const greedy_l2 model = trained(); // 2 trees
    const gbrl::code_matrix codes = gbrl::code_matrix::Zero(5, 1);
    const gbrl::row_matrix x = numeric_batch(5);
    const auto features = gbrl::feature_view::of(x, codes);
    CHECK_THROWS_NAMING(model.predict(features, {0, 3}), gbrl::value_error,
                        "tree range [0, 3) is not inside the 2 trees");
    CHECK_THROWS_NAMING(model.predict(features, {-1, 1}), gbrl::value_error, "tree range [-1, 1)");
    CHECK_THROWS_NAMING(model.predict(features, {2, 1}), gbrl::value_error, "tree range [2, 1)");
    CHECK_THROWS_NAMING(model.predict(features, {3, 3}), gbrl::value_error, "tree range [3, 3)");
    CHECK_NOTHROW(model.predict(features, {2, 2}));
    CHECK_NOTHROW(model.predict(features, {0, 2}));
}

TEST_CASE("a prediction cache is refused by an ensemble of another shape", "[boosting][bad_input]") {
    const greedy_l2 model = trained();
    gbrl::prediction_cache cache = model.make_cache(numeric_batch(8), string_batch(8));

    gbrl::ensemble_settings more_outputs = good_settings();
    more_outputs.n_outputs = 4;
    const greedy_l2 wide(more_outputs);
    CHECK_THROWS_NAMING(wide.update(cache), gbrl::shape_error, "the prediction cache was not made by this ensemble");

    gbrl::ensemble_settings more_numeric = good_settings();
    more_numeric.n_numeric = 3;
    CHECK_THROWS_NAMING(greedy_l2(more_numeric).update(cache), gbrl::shape_error, "not made by this ensemble");

    gbrl::ensemble_settings no_categorical = good_settings();
    no_categorical.n_categorical = 0;
    CHECK_THROWS_NAMING(greedy_l2(no_categorical).update(cache), gbrl::shape_error, "not made by this ensemble");

    // Same shape, fewer trees than the cache already holds.
    const greedy_l2 fresh(good_settings());
    CHECK_THROWS_NAMING(fresh.update(cache), gbrl::shape_error, "not made by this ensemble");
    gbrl::prediction_cache empty;
    CHECK_THROWS_NAMING(model.update(empty), gbrl::shape_error, "not made by this ensemble");
    CHECK_NOTHROW(model.update(cache));

    // Same shape and at least as many trees, but another ensemble: its trees are not the cache's.
    greedy_l2 other = trained();
    other.step(numeric_batch(40), string_batch(40), gradient_batch(40));
    CHECK_THROWS_NAMING(other.update(cache), gbrl::shape_error, "not made by this ensemble");
    // A copy shares the trees the cache holds, so it may carry the cache on.
    greedy_l2 copy = model;
    CHECK_NOTHROW(copy.update(cache));
}

TEST_CASE("a prediction cache is refused by an ensemble of another type, though both are the first of their type",
          "[boosting][bad_input]") {
    // Ids are unique across every ensemble type: each type's first instance once had id 1.
    using greedy_l2_uniform = gbrl::ensemble<gbrl::greedy<gbrl::l2>, gbrl::uniform>;
    using greedy_cosine = gbrl::ensemble<gbrl::greedy<gbrl::cosine>>;
    const greedy_l2_uniform first_of_one(good_settings());
    const greedy_cosine first_of_other(good_settings());
    gbrl::prediction_cache cache = first_of_one.make_cache(numeric_batch(8), string_batch(8));
    CHECK_THROWS_NAMING(first_of_other.update(cache), gbrl::shape_error, "not made by this ensemble");
    CHECK_NOTHROW(first_of_one.update(cache));
}

TEST_CASE("copies that both train on no longer share a cache, and setting the bias retires old caches",
          "[boosting][bad_input]") {
    greedy_l2 original = trained();
    const auto x = numeric_batch(40);
    const auto strings = string_batch(40);
    gbrl::prediction_cache cache = original.make_cache(numeric_batch(8), string_batch(8));
    greedy_l2 copy = original;
    const gbrl::index_t shared = original.n_trees();

    original.step(x, strings, gradient_batch(40));
    copy.step(x, strings, gbrl::row_matrix(-gradient_batch(40))); // another tree at the same index
    REQUIRE(original.n_trees() == copy.n_trees());
    original.update(cache); // now holds the original's newest tree
    CHECK(cache.n_trees() == shared + 1);
    CHECK(gbrl_test::n_different(cache.predictions(), original.predict(numeric_batch(8), string_batch(8))) == 0);
    // The copy's tree count matches the cache's, but not its trees: it must not take the cache.
    CHECK_THROWS_NAMING(copy.update(cache), gbrl::shape_error, "not made by this ensemble");

    // A cache made by another copy of the original (a sibling) is not the copy's either.
    gbrl::prediction_cache of_sibling = greedy_l2(original).make_cache(numeric_batch(8), string_batch(8));
    CHECK_THROWS_NAMING(copy.update(of_sibling), gbrl::shape_error, "not made by this ensemble");

    // A cache of shared trees only is good for copies of copies, and once one brings it up to date it
    // is that one's and no longer its ancestors'.
    greedy_l2 source = trained();
    gbrl::prediction_cache shared_cache = source.make_cache(numeric_batch(8), string_batch(8));
    greedy_l2 second = source;
    greedy_l2 third = second; // a copy of a copy
    third.step(x, strings, gradient_batch(40));
    third.update(shared_cache);
    CHECK(gbrl_test::n_different(shared_cache.predictions(), third.predict(numeric_batch(8), string_batch(8))) == 0);
    CHECK_THROWS_NAMING(source.update(shared_cache), gbrl::shape_error, "not made by this ensemble");
    CHECK_THROWS_NAMING(second.update(shared_cache), gbrl::shape_error, "not made by this ensemble");

    // Assigning over an ensemble makes it a copy of the source, with its own old caches retired.
    gbrl::prediction_cache of_copy = copy.make_cache(numeric_batch(8), string_batch(8));
    copy = original;
    CHECK_THROWS_NAMING(copy.update(of_copy), gbrl::shape_error, "not made by this ensemble");
    CHECK_NOTHROW(copy.update(cache)); // the original's cache, of trees the two now share

    // A new bias changes every prediction: caches made before are refused.
    gbrl::prediction_cache before_bias = original.make_cache(numeric_batch(8), string_batch(8));
    original.set_bias(gbrl::output_vector::Constant(3, 0.5f));
    CHECK_THROWS_NAMING(original.update(before_bias), gbrl::shape_error, "before the bias was set");
    gbrl::prediction_cache after_bias = original.make_cache(numeric_batch(8), string_batch(8));
    CHECK(gbrl_test::n_different(after_bias.predictions(), original.predict(numeric_batch(8), string_batch(8))) == 0);
}

TEST_CASE("settings without outputs or without features are refused", "[boosting][bad_input]") {
    gbrl::ensemble_settings s = good_settings();
    s.n_outputs = 0;
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "n_outputs must be >= 1, got 0");
    s.n_outputs = -1;
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "n_outputs must be >= 1, got -1");
    s = good_settings();
    s.n_numeric = 0;
    s.n_categorical = 0;
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "the model needs at least one feature");
    s.n_numeric = -1;
    s.n_categorical = 2;
    CHECK_THROWS_NAMING(construct(s), gbrl::value_error, "got -1 numeric and 2 categorical");
}

TEST_CASE("fit settings out of range are refused", "[boosting][bad_input]") {
    greedy_l2 model(good_settings());
    gbrl::fit_settings fit;
    fit.iterations = -1;
    CHECK_THROWS_NAMING(gbrl::fit(model, numeric_batch(20), string_batch(20), gradient_batch(20), fit),
                        gbrl::value_error, "iterations must be >= 0, got -1");
    fit.iterations = 2;
    fit.batch_size = 21;
    CHECK_THROWS_NAMING(gbrl::fit(model, numeric_batch(20), string_batch(20), gradient_batch(20), fit),
                        gbrl::value_error, "batch_size must be in [0, 20], got 21");
    fit.batch_size = -5;
    CHECK_THROWS_NAMING(gbrl::fit(model, numeric_batch(20), string_batch(20), gradient_batch(20), fit),
                        gbrl::value_error, "batch_size");
    CHECK(model.n_trees() == 0);
}

TEST_CASE("every refusal is a gbrl::error, so callers can catch one type", "[boosting][bad_input]") {
    greedy_l2 model = trained();
    gbrl::ensemble_settings s = good_settings();
    s.tree.max_depth = 0;
    CHECK_THROWS_AS(construct(s), gbrl::error);
    CHECK_THROWS_AS(model.set_bias(gbrl::output_vector::Zero(1)), gbrl::error);
    CHECK_THROWS_AS(model.step(numeric_batch(4, 5), string_batch(4), gradient_batch(4)), gbrl::error);
    CHECK_THROWS_AS(gbrl::string_matrix({{"a", "b"}, {"c"}}), gbrl::shape_error);
}

TEST_CASE("predictions that overflow float from finite leaves are refused, naming the row and the trees",
          "[boosting][bad_input]") {
    // Gradients of 3e38 (finite floats) give leaves of -0.1 * 3e38 = -3e37 with cosine (raw gradients);
    // their float sum passes -FLT_MAX (about -3.4e38) at the 12th tree.
    gbrl::ensemble_settings settings;
    settings.n_outputs = 1;
    settings.n_numeric = 1;
    settings.tree.max_depth = 1;
    gbrl::ensemble<gbrl::oblivious<gbrl::cosine>> model(settings);
    gbrl::row_matrix x(8, 1);
    for (index_t i = 0; i < 8; ++i) x(i, 0) = static_cast<float>(i);
    const gbrl::row_matrix huge = gbrl::row_matrix::Constant(8, 1, 3e38f);
    auto cache = model.make_cache(x);
    for (int t = 0; t < 11; ++t) model.step(x, huge);
    const gbrl::row_matrix finite = model.predict(x); // 11 trees: -3.3e38, still finite
    CHECK(std::isfinite(finite(0, 0)));
    CHECK(finite(0, 0) < -3e38f);
    model.step(x, huge);
    CHECK_THROWS_NAMING(model.predict(x), gbrl::value_error, "predict: the prediction of row 0, output 0 is -inf");
    CHECK_THROWS_WITH(model.predict(x), Contains("trees [0, 12) overflows"));
    CHECK_NOTHROW(model.predict(x, gbrl::tree_range{0, 11})); // the first 11 trees alone stay finite
    CHECK_THROWS_NAMING(model.update(cache), gbrl::value_error, "prediction cache update: the prediction of row 0");
}
