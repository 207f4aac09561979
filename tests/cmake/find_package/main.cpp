// An installed gbrl used through find_package: one step on random gradients with a categorical
// column, then a prediction of the right shape. Exits nonzero on anything wrong.

#include <gbrl/gbrl.hpp>

#include <cstdio>

int main() {
    constexpr int k_rows = 64;
    gbrl::ensemble_settings settings;
    settings.n_outputs = 2;
    settings.n_numeric = 3;
    settings.n_categorical = 1;
    settings.n_threads = 1;
    gbrl::ensemble<gbrl::greedy<gbrl::l2>> model(settings);

    const gbrl::row_matrix x = gbrl::row_matrix::Random(k_rows, 3);
    const gbrl::row_matrix g = gbrl::row_matrix::Random(k_rows, 2);
    gbrl::string_matrix c(k_rows, 1);
    for (int i = 0; i < k_rows; ++i) c(i, 0) = i % 3 == 0 ? "a" : "b";
    model.step(x, c, g);
    const gbrl::row_matrix p = model.predict(x, c);

    if (model.n_trees() != 1 || p.rows() != k_rows || p.cols() != 2 || !p.allFinite()) {
        std::fprintf(stderr, "wrong result: %d trees, predictions %dx%d\n", static_cast<int>(model.n_trees()),
                     static_cast<int>(p.rows()), static_cast<int>(p.cols()));
        return 1;
    }
    if (p.cwiseAbs().maxCoeff() == 0.0F) {
        std::fprintf(stderr, "the tree contributes nothing to the prediction\n");
        return 1;
    }
    std::puts("find_package consumer: ok");
    return 0;
}
