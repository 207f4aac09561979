#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>

TEST_CASE("smoke: an oblivious cosine ensemble steps and predicts", "[smoke]") {
    gbrl::ensemble_settings s;
    s.n_outputs = 2;
    s.n_numeric = 3;
    s.n_categorical = 1;
    gbrl::ensemble<gbrl::oblivious<gbrl::cosine>> model(s);
    gbrl::row_matrix x = gbrl::row_matrix::Random(100, 3);
    gbrl::row_matrix g = gbrl::row_matrix::Random(100, 2);
    gbrl::string_matrix c(100, 1);
    for (int i = 0; i < 100; ++i) c(i, 0) = i % 3 == 0 ? "a" : "b";
    model.step(x, c, g);
    CHECK(model.n_trees() == 1);
    auto p = model.predict(x, c);
    CHECK(p.rows() == 100);
}
