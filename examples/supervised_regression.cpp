// Fits a gradient-boosted ensemble to a synthetic regression problem with numeric and categorical
// columns and three outputs, prints the loss as it goes, saves the model as JSON and CBOR, reloads
// both, and checks that the reloaded models predict exactly what the original does.
//
//   supervised_regression [output-folder]

#include <gbrl/gbrl.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

namespace {

struct data_set {
    gbrl::row_matrix numeric;
    gbrl::string_matrix categories;
    gbrl::row_matrix targets;
};

// y0 = sin(2 x0) + x1 x2, y1 = effect(colour) + 0.5 x3, y2 = |x0| - effect(shape) x1, plus noise.
data_set make_data(gbrl::index_t rows, std::uint64_t seed) {
    static const char* colours[] = {"red", "green", "blue", "yellow", "purple"};
    static const char* shapes[] = {"circle", "square", "triangle"};
    gbrl::rng random(seed);
    data_set data{gbrl::row_matrix(rows, 4), gbrl::string_matrix(rows, 2), gbrl::row_matrix(rows, 3)};
    for (gbrl::index_t i = 0; i < rows; ++i) {
        for (int f = 0; f < 4; ++f) data.numeric(i, f) = static_cast<float>(4 * random.uniform() - 2);
        const auto colour = random.below(5);
        const auto shape = random.below(3);
        data.categories(i, 0) = colours[colour];
        data.categories(i, 1) = shapes[shape];
        const float x0 = data.numeric(i, 0), x1 = data.numeric(i, 1), x2 = data.numeric(i, 2), x3 = data.numeric(i, 3);
        const double noise = 0.1 * (random.uniform() - 0.5);
        data.targets(i, 0) = static_cast<float>(std::sin(2 * x0) + x1 * x2 + noise);
        data.targets(i, 1) = static_cast<float>(static_cast<double>(colour) - 2.0 + 0.5 * x3 + noise);
        data.targets(i, 2) = static_cast<float>(std::abs(x0) - (static_cast<double>(shape) - 1.0) * x1 + noise);
    }
    return data;
}

} // namespace

int main(int argc, char** argv) {
    using model_type = gbrl::ensemble<gbrl::greedy<gbrl::l2>>;
    const std::filesystem::path folder = argc > 1 ? argv[1] : "supervised_regression_out";
    std::filesystem::create_directories(folder);

    const data_set train = make_data(20000, 1);
    const data_set test = make_data(5000, 2);

    gbrl::ensemble_settings settings;
    settings.n_outputs = 3;
    settings.n_numeric = 4;
    settings.n_categorical = 2;
    settings.tree.max_depth = 6;
    settings.learning_rates = {{0, 3, {gbrl::schedule_kind::constant, 0.1, 0.1, 0}}};
    model_type model(settings);

    std::printf("fitting %lld trees on %lld samples (4 numeric, 2 categorical columns, 3 outputs)\n", 300LL,
                static_cast<long long>(train.numeric.rows()));
    gbrl::fit_settings fit;
    fit.iterations = 300;
    fit.on_tree = [](const gbrl::fit_progress& progress) {
        if ((progress.iteration + 1) % 25 == 0)
            std::printf("  tree %4lld  train RMSE %.4f\n", static_cast<long long>(progress.iteration + 1),
                        progress.train_rmse);
    };
    gbrl::fit(model, train.numeric, train.categories, train.targets, fit);

    const gbrl::row_matrix predicted = model.predict(test.numeric, test.categories);
    std::printf("test RMSE %.4f (noise floor about %.4f)\n", gbrl::multi_rmse::loss(predicted, test.targets),
                0.1 / std::sqrt(12.0));

    const auto json_path = folder / "model.json";
    const auto cbor_path = folder / "model.cbor";
    gbrl::save(model, json_path, gbrl::file_format::json);
    gbrl::save(model, cbor_path, gbrl::file_format::cbor);
    bool identical = true;
    for (const auto& path : {json_path, cbor_path}) {
        const auto reloaded = gbrl::load<model_type>(path);
        const bool same = reloaded.predict(test.numeric, test.categories) == predicted;
        std::printf("reloaded %s (%ju bytes): predictions %s\n", path.string().c_str(),
                    static_cast<std::uintmax_t>(std::filesystem::file_size(path)), same ? "identical" : "DIFFER");
        identical = identical && same;
    }
    return identical ? 0 : 1;
}
