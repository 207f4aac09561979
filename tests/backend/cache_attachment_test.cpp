// The backend data a prediction cache carries (backend_attachment): a device backend's copy of the
// cache's observations must never be shared by two caches, so copies start without one, and
// assigning a cache drops the copy it had.

#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>

#include <memory>
#include <utility>

#include "support/test_support.hpp"

TEST_CASE("a copied backend attachment starts empty; a moved one keeps its data", "[backend][cache]") {
    gbrl::backend_attachment original;
    original.data = std::make_shared<int>(7);
    const std::weak_ptr<void> watch = original.data;

    gbrl::backend_attachment copy = original;
    CHECK(copy.data == nullptr);
    CHECK(original.data != nullptr);

    gbrl::backend_attachment assigned;
    assigned.data = std::make_shared<int>(8);
    assigned = original;
    CHECK(assigned.data == nullptr); // its own copy is dropped, the other's is not shared
    CHECK(original.data != nullptr);

    gbrl::backend_attachment moved = std::move(original);
    CHECK(moved.data != nullptr);
    CHECK(*static_cast<int*>(moved.data.get()) == 7);
    moved = gbrl::backend_attachment();
    CHECK(watch.expired()); // the data goes with the last attachment holding it
}

TEST_CASE("a copied cache carries on as its own cache", "[backend][cache]") {
    gbrl::rng random(3);
    gbrl::ensemble_settings settings;
    settings.n_outputs = 2;
    settings.n_numeric = 3;
    settings.learning_rates = {{0, 2, gbrl_test::constant(0.1)}};
    gbrl::ensemble<gbrl::oblivious<gbrl::cosine>> model(settings);
    const gbrl::row_matrix rollout = gbrl_test::uniform_matrix(random, 300, 3);
    gbrl::prediction_cache cache = model.make_cache(rollout);
    for (int t = 0; t < 3; ++t) model.step(rollout, gbrl_test::uniform_matrix(random, 300, 2));
    gbrl::prediction_cache copy = cache;
    model.update(cache);
    CHECK(copy.n_trees() == 0); // the copy is not brought up to date with the original
    model.update(copy);
    CHECK(gbrl_test::n_different(copy.predictions(), cache.predictions()) == 0);
}
