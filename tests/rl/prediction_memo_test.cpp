// The rollout's prediction memo: remembered observations give exactly what a full predict gives.

#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>
#include <gbrl/rl/trainers/prediction_memo.hpp>

#include <cmath>
#include <limits>
#include <vector>

namespace {

using ensemble_type = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;

/// An ensemble of 200 trees on 2 numeric and 3 categorical columns of few values, and a generator of
/// batches drawn from a small pool of observations, so rows repeat within and across batches.
struct memo_fixture {
    gbrl::rng random{23};
    ensemble_type model{[] {
        gbrl::ensemble_settings s;
        s.n_outputs = 8;
        s.n_numeric = 2;
        s.n_categorical = 3;
        s.learning_rates = {{0, 8, {gbrl::schedule_kind::constant, 0.3, 0.3, 0}}};
        return s;
    }()};
    gbrl::row_matrix pool_numeric = gbrl::row_matrix(40, 2);
    gbrl::code_matrix pool_codes = gbrl::code_matrix(40, 3);

    memo_fixture() {
        for (int c = 0; c < 3; ++c)
            for (int k = 0; k < 5; ++k) model.categories().encode(c, std::to_string(k), gbrl::unseen_category::add);
        for (gbrl::index_t i = 0; i < pool_numeric.rows(); ++i) {
            pool_numeric(i, 0) = static_cast<float>(random.below(3)) - 1.0F;
            pool_numeric(i, 1) = static_cast<float>(random.uniform());
            for (gbrl::index_t c = 0; c < 3; ++c) pool_codes(i, c) = static_cast<std::int32_t>(random.below(5));
        }
        // -0 and +0 compare equal but are two observations to the memo (it keys on the bits).
        pool_numeric(0, 0) = -0.0F;
        pool_numeric(1, 0) = 0.0F;
        pool_numeric.row(1).tail(1) = pool_numeric.row(0).tail(1);
        pool_codes.row(1) = pool_codes.row(0);
        for (int t = 0; t < 200; ++t) {
            const gbrl::row_matrix gradients = gbrl::row_matrix::Random(pool_numeric.rows(), 8);
            model.step(pool_numeric, pool_codes, gradients);
        }
    }

    std::pair<gbrl::row_matrix, gbrl::code_matrix> batch(gbrl::index_t rows) {
        gbrl::row_matrix numeric(rows, 2);
        gbrl::code_matrix codes(rows, 3);
        for (gbrl::index_t i = 0; i < rows; ++i) {
            const auto k = static_cast<gbrl::index_t>(random.below(static_cast<std::uint64_t>(pool_numeric.rows())));
            numeric.row(i) = pool_numeric.row(k);
            codes.row(i) = pool_codes.row(k);
        }
        return {numeric, codes};
    }
};

} // namespace

TEST_CASE("the prediction memo gives a full predict's outputs bit for bit and predicts each observation once",
          "[rl][memo]") {
    memo_fixture f;
    gbrl::rl::prediction_memo<2, 3> memo;
    long long predicted = 0;
    const auto predict = [&](const gbrl::row_matrix& numeric, const gbrl::code_matrix& codes) {
        predicted += numeric.rows();
        return f.model.predict(numeric, codes);
    };
    long long rows = 0;
    for (int step = 0; step < 60; ++step) {
        const auto [numeric, codes] = f.batch(step % 3 == 0 ? 1 : 16 + step % 5);
        rows += numeric.rows();
        const gbrl::row_matrix remembered = memo.predict(numeric, codes, predict);
        CHECK(remembered == f.model.predict(numeric, codes));
    }
    // Every pool observation predicted at most once, every other row found in the memo.
    CHECK(predicted <= f.pool_numeric.rows());
    CHECK(memo.misses() == predicted);
    CHECK(memo.hits() + memo.misses() == rows);

    // -0 and +0 are kept apart: each gets its own prediction (equal here only if the trees say so).
    gbrl::row_matrix zeros = f.pool_numeric.topRows(2);
    gbrl::code_matrix zero_codes = f.pool_codes.topRows(2);
    memo.clear();
    const auto before = memo.misses();
    const gbrl::row_matrix both = memo.predict(zeros, zero_codes, predict);
    CHECK(memo.misses() - before == 2);
    CHECK(both == f.model.predict(zeros, zero_codes));

    // After clear() the memo predicts again (the trainer clears it whenever the ensemble grew).
    const auto [numeric, codes] = f.batch(16);
    memo.clear();
    const gbrl::row_matrix first = memo.predict(numeric, codes, predict);
    const gbrl::row_matrix grown_gradients = gbrl::row_matrix::Random(f.pool_numeric.rows(), 8);
    f.model.step(f.pool_numeric, f.pool_codes, grown_gradients);
    memo.clear();
    CHECK(memo.predict(numeric, codes, predict) == f.model.predict(numeric, codes));
    CHECK(first != f.model.predict(numeric, codes));
}
