// gbrl used through add_subdirectory: one step on random gradients, then a prediction of the
// right shape. Exits nonzero on anything wrong.

#include <gbrl/gbrl.hpp>

#include <cstdio>

int main() {
    constexpr int k_rows = 64;
    gbrl::ensemble_settings settings;
    settings.n_outputs = 2;
    settings.n_numeric = 3;
    settings.n_threads = 1;
    gbrl::ensemble<gbrl::greedy<gbrl::l2>> model(settings);

    const gbrl::row_matrix x = gbrl::row_matrix::Random(k_rows, 3);
    const gbrl::row_matrix g = gbrl::row_matrix::Random(k_rows, 2);
    model.step(x, g);
    const gbrl::row_matrix p = model.predict(x);

    if (model.n_trees() != 1 || p.rows() != k_rows || p.cols() != 2 || !p.allFinite()) {
        std::fprintf(stderr, "wrong result: %d trees, predictions %dx%d\n", static_cast<int>(model.n_trees()),
                     static_cast<int>(p.rows()), static_cast<int>(p.cols()));
        return 1;
    }
    if (p.cwiseAbs().maxCoeff() == 0.0F) {
        std::fprintf(stderr, "the tree contributes nothing to the prediction\n");
        return 1;
    }
    std::puts("add_subdirectory consumer: ok");
    return 0;
}
