// Actor-critic layouts: the output layout of predict_raw, trees added per step, per-slice gradient
// clipping before the fit, and the adopted prediction cache against predict_raw.

#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>
#include <gbrl/rl/actor_critic.hpp>
#include <gbrl/rl/gradient_clipping.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "support/test_support.hpp"

namespace {

using gbrl::index_t;
using gbrl_test::row_norm;
using gbrl_test::uniform_matrix;
using oblivious_cosine = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;
using shared = gbrl::rl::shared_actor_critic<oblivious_cosine>;
using separate = gbrl::rl::separate_actor_critic<oblivious_cosine>;

constexpr int k_policy_outputs = 3;
constexpr double k_policy_lr = 0.1;
constexpr double k_value_lr = 0.01;

gbrl::rl::actor_critic_settings settings_of(double max_policy_norm = 0, double max_value_norm = 0) {
    gbrl::rl::actor_critic_settings s;
    s.n_numeric = 2;
    s.n_policy_outputs = k_policy_outputs;
    s.tree.max_depth = 3;
    s.tree.n_bins = 16;
    s.policy_lr = {gbrl::schedule_kind::constant, k_policy_lr, k_policy_lr, 0};
    s.value_lr = {gbrl::schedule_kind::constant, k_value_lr, k_value_lr, 0};
    s.max_policy_grad_norm = max_policy_norm;
    s.max_value_grad_norm = max_value_norm;
    s.n_threads = 1;
    return s;
}

/// Gradients that depend on the observations, so trees split; every tenth sample's are huge.
struct gradients {
    gbrl::row_matrix policy;
    std::vector<float> value;
};
gradients gradients_for(gbrl::rng& random, const gbrl::row_matrix& x, bool with_outliers) {
    gradients g{gbrl::row_matrix(x.rows(), k_policy_outputs), std::vector<float>(static_cast<std::size_t>(x.rows()))};
    for (index_t i = 0; i < x.rows(); ++i) {
        const double big = with_outliers && i % 10 == 3 ? 1e4 : 1.0;
        for (int k = 0; k < k_policy_outputs; ++k)
            g.policy(i, k) = static_cast<float>(big * (std::sin(2.0 * x(i, 0) + k) + 0.3 * (random.uniform() - 0.5)));
        g.value[static_cast<std::size_t>(i)] =
            static_cast<float>(big * (x(i, 1) > 0.2f ? 1.5 : -0.5) + 0.2 * (random.uniform() - 0.5));
    }
    return g;
}

/// Every tree in a model, per ensemble: (shared) or (policy, value).
template <class Model> std::vector<index_t> trees_per_ensemble(const Model& model) {
    if constexpr (std::is_same_v<Model, shared>)
        return {model.ensemble().n_trees()};
    else
        return {model.policy_ensemble().n_trees(), model.value_ensemble().n_trees()};
}

} // namespace

TEMPLATE_TEST_CASE("predict_raw has the policy outputs then the value as its last column", "[rl][actor_critic]", shared,
                   separate) {
    gbrl::rng random(51);
    const gbrl::row_matrix x = uniform_matrix(random, 64, 2);
    TestType model(settings_of());
    const gbrl::row_matrix before = model.predict_raw(x);
    REQUIRE(before.rows() == 64);
    REQUIRE(before.cols() == k_policy_outputs + 1);
    CHECK(before == gbrl::row_matrix::Zero(64, k_policy_outputs + 1));

    // Constant gradients 2 (policy) and 1 (value): every leaf holds them, so the policy columns become
    // -0.1 * 2 and the last column -0.01 * 1, each slice with its own learning rate.
    model.step(x, gbrl::row_matrix::Constant(64, k_policy_outputs, 2.0f), std::vector<float>(64, 1.0f));
    const gbrl::row_matrix after = model.predict_raw(x);
    REQUIRE(after.cols() == k_policy_outputs + 1);
    for (index_t i = 0; i < after.rows(); ++i) {
        for (int k = 0; k < k_policy_outputs; ++k) CHECK(after(i, k) == static_cast<float>(-k_policy_lr * 2.0));
        CHECK(after(i, k_policy_outputs) == static_cast<float>(-k_value_lr * 1.0));
    }

    // predict splits predict_raw the same way, on a model with varied outputs.
    const gradients g = gradients_for(random, x, false);
    model.step(x, g.policy, g.value);
    const gbrl::row_matrix raw = model.predict_raw(x);
    const gbrl::rl::actor_critic_outputs outputs = model.predict(x);
    CHECK(outputs.policy == raw.leftCols(k_policy_outputs));
    REQUIRE(outputs.value.size() == 64);
    for (index_t i = 0; i < raw.rows(); ++i)
        CHECK(outputs.value[static_cast<std::size_t>(i)] == raw(i, k_policy_outputs));
    if constexpr (std::is_same_v<TestType, shared>) {
        CHECK(raw == model.ensemble().predict(x));
    } else {
        CHECK(raw.leftCols(k_policy_outputs) == model.policy_ensemble().predict(x));
        CHECK(raw.rightCols(1) == model.value_ensemble().predict(x));
    }
}

TEMPLATE_TEST_CASE("step adds one tree to the shared ensemble and one to each separate ensemble", "[rl][actor_critic]",
                   shared, separate) {
    gbrl::rng random(52);
    const gbrl::row_matrix x = uniform_matrix(random, 100, 2);
    TestType model(settings_of());
    const std::vector<index_t> none = trees_per_ensemble(model);
    CHECK(none == std::vector<index_t>(none.size(), 0));
    for (index_t step = 1; step <= 3; ++step) {
        const gradients g = gradients_for(random, x, false);
        model.step(x, g.policy, g.value);
        const std::vector<index_t> trees = trees_per_ensemble(model);
        CHECK(trees == std::vector<index_t>(std::is_same_v<TestType, shared> ? 1 : 2, step));
        CHECK(model.n_trees() == step * static_cast<index_t>(trees.size()));
    }
}

TEMPLATE_TEST_CASE("step clips each slice's per-sample gradients before the fit", "[rl][actor_critic]", shared,
                   separate) {
    gbrl::rng random(53);
    constexpr double k_max_policy = 1.0;
    constexpr double k_max_value = 0.5;
    const gbrl::row_matrix x = uniform_matrix(random, 200, 2);
    const gradients g = gradients_for(random, x, true);

    TestType clipped(settings_of(k_max_policy, k_max_value));
    clipped.step(x, g.policy, g.value);

    // The same fit on gradients clipped beforehand, by a model that does not clip, is bit-identical.
    gbrl::row_matrix policy = g.policy;
    std::vector<float> value = g.value;
    gbrl::rl::clip_rows(policy, k_max_policy);
    gbrl::rl::clip_values(value, k_max_value);
    TestType pre_clipped(settings_of());
    pre_clipped.step(x, policy, value);
    const gbrl::row_matrix out = clipped.predict_raw(x);
    CHECK(out == pre_clipped.predict_raw(x));

    // A leaf is the mean of its samples' clipped gradients, so no policy row of the one-tree model is
    // longer than lr * bound and no value is beyond lr * bound, huge samples or not (float slack 1e-5).
    for (index_t i = 0; i < out.rows(); ++i) {
        INFO("sample " << i);
        CHECK(row_norm(out, i, k_policy_outputs) <= k_policy_lr * k_max_policy * (1 + 1e-5));
        CHECK(std::abs(out(i, k_policy_outputs)) <= k_value_lr * k_max_value * (1 + 1e-5));
    }

    // Without clipping the outliers show, so the checks above could fail.
    TestType unclipped(settings_of());
    unclipped.step(x, g.policy, g.value);
    const gbrl::row_matrix wild = unclipped.predict_raw(x);
    double largest_policy = 0;
    double largest_value = 0;
    for (index_t i = 0; i < wild.rows(); ++i) {
        largest_policy = std::max(largest_policy, row_norm(wild, i, k_policy_outputs));
        largest_value = std::max(largest_value, static_cast<double>(std::abs(wild(i, k_policy_outputs))));
    }
    CHECK(largest_policy > 10 * k_policy_lr * k_max_policy);
    CHECK(largest_value > 10 * k_value_lr * k_max_value);
}

TEMPLATE_TEST_CASE("an adopted cache brought up to date equals predict_raw", "[rl][actor_critic]", shared, separate) {
    gbrl::rng random(54);
    const gbrl::row_matrix x = uniform_matrix(random, 128, 2);
    TestType model(settings_of(1.0, 1.0));
    std::vector<std::int32_t> all(128);
    for (std::size_t k = 0; k < all.size(); ++k) all[k] = static_cast<std::int32_t>(k);
    const std::vector<std::int32_t> some{5, 0, 127, 5, 64};

    const auto check_cache = [&](const typename TestType::cache_type& cache) {
        const gbrl::row_matrix raw = model.predict_raw(x);
        const gbrl::rl::actor_critic_outputs every = model.gather(cache, all);
        CHECK(every.policy == raw.leftCols(k_policy_outputs));
        for (std::size_t k = 0; k < all.size(); ++k)
            CHECK(every.value[k] == raw(static_cast<index_t>(k), k_policy_outputs));
        const gbrl::rl::actor_critic_outputs picked = model.gather(cache, some);
        REQUIRE(picked.policy.rows() == static_cast<index_t>(some.size()));
        for (std::size_t k = 0; k < some.size(); ++k) {
            CHECK(picked.policy.row(static_cast<index_t>(k)) == raw.row(some[k]).leftCols(k_policy_outputs));
            CHECK(picked.value[k] == raw(some[k], k_policy_outputs));
        }
    };

    // Adopted from the empty model, then three steps.
    typename TestType::cache_type from_start = model.adopt_cache(x, model.predict_raw(x));
    for (int step = 0; step < 3; ++step) {
        const gradients g = gradients_for(random, x, step == 1);
        model.step(x, g.policy, g.value);
    }
    model.update(from_start);
    check_cache(from_start);

    // Adopted mid-way, then two more steps; both caches follow.
    typename TestType::cache_type mid_way = model.adopt_cache(x, model.predict_raw(x));
    for (int step = 0; step < 2; ++step) {
        const gradients g = gradients_for(random, x, false);
        model.step(x, g.policy, g.value);
    }
    model.update(mid_way);
    model.update(from_start);
    check_cache(mid_way);
    check_cache(from_start);
    // The outputs did change, so the comparison is not of two stale predictions.
    CHECK(model.gather(mid_way, all).policy != gbrl::row_matrix::Zero(128, k_policy_outputs));
}

TEMPLATE_TEST_CASE("a step on rows of the cache equals a step on those rows gathered", "[rl][actor_critic]", shared,
                   separate) {
    gbrl::rng random(55);
    const gbrl::row_matrix x = uniform_matrix(random, 200, 2);
    TestType on_rows(settings_of(1.0, 1.0));
    TestType on_gathered(settings_of(1.0, 1.0));
    auto cache = on_rows.adopt_cache(x, on_rows.predict_raw(x));
    for (int step = 0; step < 4; ++step) {
        std::vector<std::int32_t> rows;
        for (std::int32_t i = 0; i < 200; ++i)
            if (random.uniform() < 0.4) rows.push_back(i);
        gbrl::row_matrix gathered(static_cast<index_t>(rows.size()), 2);
        for (std::size_t k = 0; k < rows.size(); ++k) gathered.row(static_cast<index_t>(k)) = x.row(rows[k]);
        const gradients g = gradients_for(random, gathered, step == 2);
        on_rows.step(cache, rows, g.policy, g.value);
        on_gathered.step(gathered, g.policy, g.value);
        on_rows.update(cache);
        INFO("step " << step);
        CHECK(on_rows.predict_raw(x) == on_gathered.predict_raw(x));
    }
    CHECK(trees_per_ensemble(on_rows) == trees_per_ensemble(on_gathered));
    const std::vector<std::int32_t> two{3, 4};
    const gradients wrong = gradients_for(random, uniform_matrix(random, 3, 2), false);
    CHECK_THROWS_AS(on_rows.step(cache, two, wrong.policy, wrong.value), gbrl::shape_error);
}

TEST_CASE("actor-critic constructors reject ensembles of the wrong width", "[rl][actor_critic]") {
    gbrl::ensemble_settings e;
    e.n_numeric = 2;
    e.n_outputs = k_policy_outputs; // one short of policy + value
    CHECK_THROWS_AS(shared(settings_of(), oblivious_cosine(e)), gbrl::shape_error);
    e.n_outputs = k_policy_outputs + 1;
    CHECK_NOTHROW(shared(settings_of(), oblivious_cosine(e)));
    gbrl::ensemble_settings value = e;
    value.n_outputs = 1;
    CHECK_THROWS_AS(separate(settings_of(), oblivious_cosine(e), oblivious_cosine(value)), gbrl::shape_error);
    e.n_outputs = k_policy_outputs;
    CHECK_NOTHROW(separate(settings_of(), oblivious_cosine(e), oblivious_cosine(value)));
}
