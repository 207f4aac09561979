// Second translation unit of the link test: restores link_a.cpp's model, which must predict the
// same, and uses the oblivious learner too. Exits nonzero on anything wrong.

#include "link_test.hpp"

#include <cstdio>

int main() {
    const link_test::trained trained = link_test::train();
    const auto restored = gbrl::from_json_document<link_test::model_type>(trained.document);
    if (restored.n_trees() != 2 || restored.predict(trained.x) != trained.predictions) {
        std::fprintf(stderr, "the restored model differs from the trained one\n");
        return 1;
    }

    gbrl::ensemble_settings settings;
    settings.n_outputs = 1;
    settings.n_numeric = 3;
    settings.n_threads = 1;
    gbrl::ensemble<gbrl::oblivious<gbrl::cosine>> oblivious(settings);
    oblivious.step(trained.x, gbrl::row_matrix::Random(trained.x.rows(), 1));
    const gbrl::row_matrix p = oblivious.predict(trained.x);
    if (p.rows() != trained.x.rows() || p.cols() != 1) {
        std::fprintf(stderr, "oblivious predictions have the wrong shape\n");
        return 1;
    }
    std::puts("link test: ok");
    return 0;
}
