// First translation unit of the link test: trains and serialises.

#include "link_test.hpp"

namespace link_test {

trained train() {
    gbrl::ensemble_settings settings;
    settings.n_outputs = 2;
    settings.n_numeric = 3;
    settings.n_threads = 1;
    model_type model(settings);
    trained out{{}, gbrl::row_matrix::Random(50, 3), {}};
    for (int step = 0; step < 2; ++step) model.step(out.x, gbrl::row_matrix::Random(50, 2));
    out.predictions = model.predict(out.x);
    out.document = gbrl::to_json_document(model);
    return out;
}

} // namespace link_test
