// Supervised fitting with MultiRMSE: the bias, learning quality on known functions (bounds measured
// once and set with a margin), minibatches, and the training history.

#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "support/test_support.hpp"

namespace {

using gbrl::index_t;
using gbrl_test::uniform_matrix;

/// y = sin(3 x0) + 0.5 x1 of inputs uniform_matrix(random, rows, 3): column 2 is noise the targets ignore.
gbrl::row_matrix sine_targets(const gbrl::row_matrix& x) {
    gbrl::row_matrix y(x.rows(), 1);
    for (index_t i = 0; i < x.rows(); ++i) y(i, 0) = static_cast<float>(std::sin(3.0 * x(i, 0)) + 0.5 * x(i, 1));
    return y;
}

/// Three outputs of two numeric inputs and one categorical column ("red", "green", "blue", "black").
struct three_output_data {
    gbrl::row_matrix numeric;
    gbrl::string_matrix colours;
    gbrl::row_matrix targets;
};

three_output_data three_output_case(gbrl::rng& random, index_t rows) {
    const std::vector<std::string> names{"red", "green", "blue", "black"};
    const std::vector<double> offset{1.0, -0.5, 0.0, 2.0};
    three_output_data data{gbrl::row_matrix(rows, 2), gbrl::string_matrix(rows, 1), gbrl::row_matrix(rows, 3)};
    for (index_t i = 0; i < rows; ++i) {
        const double x0 = 2 * random.uniform() - 1;
        const double x1 = 2 * random.uniform() - 1;
        const auto c = static_cast<std::size_t>(random.below(4));
        data.numeric(i, 0) = static_cast<float>(x0);
        data.numeric(i, 1) = static_cast<float>(x1);
        data.colours(i, 0) = names[c];
        data.targets(i, 0) = static_cast<float>(x0 + offset[c]);
        data.targets(i, 1) = static_cast<float>(std::sin(2.0 * x1) * (c == 0 ? 2.0 : 1.0));
        data.targets(i, 2) = static_cast<float>(offset[3 - c] - x0 * x1);
    }
    return data;
}

gbrl::ensemble_settings settings_of(int n_outputs, int n_numeric, int n_categorical) {
    gbrl::ensemble_settings s;
    s.n_outputs = n_outputs;
    s.n_numeric = n_numeric;
    s.n_categorical = n_categorical;
    s.tree.max_depth = 4;
    s.tree.n_bins = 64;
    s.learning_rates = {{0, n_outputs, {gbrl::schedule_kind::constant, 0.2, 0.2, 0}}};
    s.n_threads = 1;
    s.seed = 3;
    return s;
}

/// RMSE of a bias-only model: the targets' population standard deviation over all entries.
double rmse_of_column_means(const gbrl::row_matrix& y) {
    double squares = 0;
    for (index_t d = 0; d < y.cols(); ++d) {
        double mean = 0;
        for (index_t i = 0; i < y.rows(); ++i) mean += y(i, d);
        mean /= static_cast<double>(y.rows());
        for (index_t i = 0; i < y.rows(); ++i) squares += (y(i, d) - mean) * (y(i, d) - mean);
    }
    return std::sqrt(squares / static_cast<double>(y.size()));
}

} // namespace

TEST_CASE("fitting a fresh ensemble sets the bias to the target mean", "[boosting][fit]") {
    gbrl::rng random(1);
    const gbrl::row_matrix x = uniform_matrix(random, 500, 3);
    gbrl::row_matrix y(500, 2);
    for (index_t i = 0; i < 500; ++i) {
        y(i, 0) = static_cast<float>(3.0 + x(i, 0));
        y(i, 1) = static_cast<float>(-7.5 + 2 * random.uniform());
    }
    std::vector<double> mean(2, 0.0);
    for (index_t i = 0; i < 500; ++i)
        for (int d = 0; d < 2; ++d) mean[static_cast<std::size_t>(d)] += y(i, d) / 500.0;

    gbrl::ensemble<gbrl::greedy<gbrl::l2>> model(settings_of(2, 3, 0));
    gbrl::fit_settings none;
    none.iterations = 0;
    CHECK(gbrl::fit(model, x, y, none).empty());
    CHECK(model.n_trees() == 0);
    CHECK(model.bias()[0] == Approx(mean[0]).epsilon(1e-6));
    CHECK(model.bias()[1] == Approx(mean[1]).epsilon(1e-6));
    CHECK(gbrl::multi_rmse::loss(model.predict(x), y) == Approx(rmse_of_column_means(y)).epsilon(1e-5));

    gbrl::fit_settings some;
    some.iterations = 5;
    const std::vector<double> history = gbrl::fit(model, x, y, some);
    CHECK(history.size() == 5);
    CHECK(model.n_trees() == 5);
    CHECK(model.bias()[0] == Approx(mean[0]).epsilon(1e-6)); // trees do not move the bias
    // A model with trees keeps its bias when fit again, even on other targets.
    const gbrl::output_vector before = model.bias();
    const gbrl::row_matrix shifted = (y.array() + 10.0f).matrix();
    gbrl::fit(model, x, shifted, some);
    CHECK(model.bias() == before);
    CHECK(model.n_trees() == 10);
}

TEST_CASE("a one-output sine is learnt to a stated train and test RMSE", "[boosting][fit][quality]") {
    gbrl::rng random(2);
    const gbrl::row_matrix x_train = uniform_matrix(random, 3000, 3);
    const gbrl::row_matrix x_test = uniform_matrix(random, 1000, 3);
    const gbrl::row_matrix y_train = sine_targets(x_train);
    const gbrl::row_matrix y_test = sine_targets(x_test);

    gbrl::ensemble<gbrl::greedy<gbrl::l2>> model(settings_of(1, 3, 0));
    std::vector<double> reported;
    gbrl::fit_settings fit;
    fit.iterations = 150;
    fit.on_tree = [&](const gbrl::fit_progress& p) {
        CHECK(p.iteration == static_cast<index_t>(reported.size()));
        reported.push_back(p.train_rmse);
    };
    const std::vector<double> history = gbrl::fit(model, x_train, y_train, fit);
    REQUIRE(history.size() == 150);
    CHECK(reported == history);
    const double train = gbrl::multi_rmse::loss(model.predict(x_train), y_train);
    const double test = gbrl::multi_rmse::loss(model.predict(x_test), y_test);
    CHECK(history.back() == train); // the history comes from the cache, equal to a full predict
    // Measured: bias-only 0.788, train 0.0203, test 0.0297 (150 trees, depth 4, rate 0.2).
    CHECK(rmse_of_column_means(y_train) > 0.75);
    CHECK(train < 0.03);
    CHECK(test < 0.04);
}

TEST_CASE("three outputs with a categorical column are learnt to a stated RMSE", "[boosting][fit][quality]") {
    gbrl::rng random(3);
    const three_output_data train_data = three_output_case(random, 3000);
    const three_output_data test_data = three_output_case(random, 1000);
    gbrl::ensemble<gbrl::oblivious<gbrl::l2>> model(settings_of(3, 2, 1));
    gbrl::fit_settings fit;
    fit.iterations = 150;
    const std::vector<double> history =
        gbrl::fit(model, train_data.numeric, train_data.colours, train_data.targets, fit);
    REQUIRE(history.size() == 150);
    CHECK(model.categories().size(0) == 4);
    const double train =
        gbrl::multi_rmse::loss(model.predict(train_data.numeric, train_data.colours), train_data.targets);
    const double test = gbrl::multi_rmse::loss(model.predict(test_data.numeric, test_data.colours), test_data.targets);
    CHECK(history.back() == train);
    // Measured: bias-only 1.056, train 0.0249, test 0.0265 (150 oblivious trees, depth 4, rate 0.2).
    CHECK(rmse_of_column_means(train_data.targets) > 1.0);
    CHECK(train < 0.035);
    CHECK(test < 0.04);
}

TEST_CASE("minibatch fitting lowers the loss to a stated RMSE", "[boosting][fit][quality]") {
    gbrl::rng random(4);
    const gbrl::row_matrix x_train = uniform_matrix(random, 3000, 3);
    const gbrl::row_matrix x_test = uniform_matrix(random, 1000, 3);
    const gbrl::row_matrix y_train = sine_targets(x_train);
    const gbrl::row_matrix y_test = sine_targets(x_test);
    gbrl::ensemble<gbrl::greedy<gbrl::l2>> model(settings_of(1, 3, 0));
    gbrl::fit_settings fit;
    fit.iterations = 150;
    fit.batch_size = 256;
    const std::vector<double> history = gbrl::fit(model, x_train, y_train, fit);
    REQUIRE(history.size() == 150);
    const double start = rmse_of_column_means(y_train);
    const double test = gbrl::multi_rmse::loss(model.predict(x_test), y_test);
    // Measured: bias-only 0.779, after 10 trees 0.125, train 0.0278, test 0.0347 (batches of 256).
    CHECK(history[9] < 0.5 * start);
    CHECK(history.back() < history[9]);
    CHECK(history.back() < 0.04);
    CHECK(test < 0.05);
}

TEST_CASE("the training RMSE of a full-batch L2 greedy fit never increases", "[boosting][fit]") {
    gbrl::rng random(5);
    const gbrl::row_matrix x = uniform_matrix(random, 2000, 3);
    const gbrl::row_matrix y = sine_targets(x);
    gbrl::ensemble<gbrl::greedy<gbrl::l2>> model(settings_of(1, 3, 0));
    gbrl::fit_settings fit;
    fit.iterations = 200;
    const std::vector<double> history = gbrl::fit(model, x, y, fit);
    REQUIRE(history.size() == 200);
    index_t increases = 0;
    for (std::size_t k = 1; k < history.size(); ++k) increases += history[k] > history[k - 1] ? 1 : 0;
    CHECK(increases == 0);
    CHECK(history.front() < rmse_of_column_means(y));
}
