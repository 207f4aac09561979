// Candidate thresholds, the binning rule and categorical candidates, against hand-computed values and
// plain recomputations.

#include <catch2/catch.hpp>
#include <gbrl/backend/cpu.hpp>
#include <gbrl/core/rng.hpp>
#include <gbrl/data/binned_matrix.hpp>
#include <gbrl/data/quantile.hpp>
#include <gbrl/data/uniform.hpp>
#include <gbrl/split/histogram.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <set>
#include <span>
#include <tuple>
#include <vector>

namespace {

std::vector<float> quantile_of(const std::vector<float>& column, int n_bins) {
    return gbrl::quantile::thresholds(std::span<const float>(column), n_bins);
}

std::vector<float> uniform_of(const std::vector<float>& column, int n_bins) {
    return gbrl::uniform::thresholds(std::span<const float>(column), n_bins);
}

bool strictly_increasing(const std::vector<float>& values) {
    for (std::size_t k = 1; k < values.size(); ++k)
        if (!(values[k - 1] < values[k])) return false;
    return true;
}

/// A random column with many repeated values (a few levels) mixed with continuous ones.
std::vector<float> random_column(gbrl::rng& random, std::size_t n) {
    std::vector<float> column(n);
    for (auto& x : column) {
        if (random.uniform() < 0.4)
            x = static_cast<float>(random.below(5)) - 2.0f; // -2 .. 2, repeated
        else
            x = static_cast<float>(6.0 * random.uniform() - 3.0);
    }
    return column;
}

} // namespace

TEST_CASE("quantile thresholds are the values at the cut points of the sorted column", "[data][candidates][quantile]") {
    // n = 10, n_bins = 4: cut points floor(k * 10 / 5) = 2, 4, 6, 8 of the sorted column 1..10.
    CHECK(quantile_of({7, 3, 10, 1, 5, 2, 9, 4, 8, 6}, 4) == std::vector<float>{3, 5, 7, 9});
    // n_bins = 1: the single cut point floor(10 / 2) = 5, the value 6.
    CHECK(quantile_of({7, 3, 10, 1, 5, 2, 9, 4, 8, 6}, 1) == std::vector<float>{6});
    // n = 10, n_bins = 2: floor(10 / 3) = 3 and floor(20 / 3) = 6: values 4 and 7.
    CHECK(quantile_of({1, 2, 3, 4, 5, 6, 7, 8, 9, 10}, 2) == std::vector<float>{4, 7});
}

TEST_CASE("quantile thresholds drop duplicates, stay within n_bins and handle constant columns",
          "[data][candidates][quantile]") {
    // sorted 1 1 1 1 2 2 3 3 3 3: cut points 2, 4, 6, 8 hold 1, 2, 3, 3; the second 3 is removed.
    CHECK(quantile_of({3, 1, 2, 3, 1, 3, 1, 2, 3, 1}, 4) == std::vector<float>{1, 2, 3});
    // A constant column gives its one value.
    CHECK(quantile_of({5, 5, 5, 5}, 3) == std::vector<float>{5});
    CHECK(quantile_of({-2.5f}, 8) == std::vector<float>{-2.5f});
    // More bins than distinct values: n = 3, n_bins = 10, cut points floor(3k / 11) for k = 1..10 are
    // 0 0 0 1 1 1 1 2 2 2, so every distinct value once.
    CHECK(quantile_of({3, 1, 2}, 10) == std::vector<float>{1, 2, 3});
    CHECK(quantile_of({}, 4).empty());

    gbrl::rng random(11);
    for (int trial = 0; trial < 50; ++trial) {
        const auto n = static_cast<std::size_t>(1 + random.below(300));
        const int n_bins = 1 + static_cast<int>(random.below(40));
        const std::vector<float> column = random_column(random, n);
        const std::vector<float> thresholds = quantile_of(column, n_bins);
        std::vector<float> sorted = column;
        std::sort(sorted.begin(), sorted.end());
        // The plain rule: the distinct values among sorted[min(n - 1, k n / (n_bins + 1))].
        std::vector<float> expected;
        for (std::size_t k = 1; k <= static_cast<std::size_t>(n_bins); ++k) {
            const float value = sorted[std::min(n - 1, k * n / static_cast<std::size_t>(n_bins + 1))];
            if (std::find(expected.begin(), expected.end(), value) == expected.end()) expected.push_back(value);
        }
        CHECK(thresholds == expected);
        CHECK(thresholds.size() <= static_cast<std::size_t>(n_bins));
        CHECK(strictly_increasing(thresholds));
        for (const float t : thresholds) CHECK(std::find(column.begin(), column.end(), t) != column.end());
    }
}

TEST_CASE("uniform thresholds are evenly spaced from the minimum", "[data][candidates][uniform]") {
    // min 0, max 10, n_bins 4: width 2.5.
    CHECK(uniform_of({10, 0, 5, 2.5f}, 4) == std::vector<float>{0, 2.5f, 5, 7.5f});
    // min -1, max 1, n_bins 3: -1, -1/3, 1/3.
    const std::vector<float> thirds = uniform_of({1, -1, 0.25f}, 3);
    REQUIRE(thirds.size() == 3);
    CHECK(thirds[0] == -1.0f);
    CHECK(thirds[1] == static_cast<float>(-1.0 / 3.0));
    CHECK(thirds[2] == static_cast<float>(1.0 / 3.0));
    // More bins than distinct values: the thresholds are not data values, there are still n_bins.
    CHECK(uniform_of({0, 1, 0, 1}, 4) == std::vector<float>{0, 0.25f, 0.5f, 0.75f});
    // A constant column gives one threshold, its value.
    CHECK(uniform_of({3, 3, 3}, 5) == std::vector<float>{3});
    CHECK(uniform_of({}, 4).empty());
    // Thresholds that round to the same float are removed: with max one float step above min,
    // min + k * step / 4 rounds to min for k = 0, 1, 2 (2 is a tie, to even) and to max for k = 3.
    const float low = 1.0f;
    const float high = std::nextafter(1.0f, 2.0f);
    CHECK(uniform_of({high, low}, 4) == std::vector<float>{low, high});

    gbrl::rng random(12);
    for (int trial = 0; trial < 50; ++trial) {
        const auto n = static_cast<std::size_t>(1 + random.below(200));
        const int n_bins = 1 + static_cast<int>(random.below(40));
        const std::vector<float> column = random_column(random, n);
        const std::vector<float> thresholds = uniform_of(column, n_bins);
        const double min = *std::min_element(column.begin(), column.end());
        const double max = *std::max_element(column.begin(), column.end());
        std::vector<float> expected;
        for (int k = 0; k < n_bins; ++k) {
            const auto value = static_cast<float>(min + k * (max - min) / n_bins);
            if (std::find(expected.begin(), expected.end(), value) == expected.end()) expected.push_back(value);
        }
        CHECK(thresholds == expected);
        CHECK(thresholds.size() <= static_cast<std::size_t>(n_bins));
        CHECK(strictly_increasing(thresholds));
    }
}

TEMPLATE_TEST_CASE("a numeric bin counts the thresholds strictly below the value", "[data][binning]", gbrl::quantile,
                   gbrl::uniform) {
    gbrl::rng random(21);
    for (int trial = 0; trial < 20; ++trial) {
        const gbrl::index_t rows = 1 + static_cast<gbrl::index_t>(random.below(400));
        const gbrl::index_t n_numeric = 1 + static_cast<gbrl::index_t>(random.below(4));
        const int n_bins = 1 + static_cast<int>(random.below(trial % 2 == 0 ? 8 : 300));
        gbrl::row_matrix numeric(rows, n_numeric);
        for (gbrl::index_t f = 0; f < n_numeric; ++f) {
            const std::vector<float> column = random_column(random, static_cast<std::size_t>(rows));
            for (gbrl::index_t i = 0; i < rows; ++i) numeric(i, f) = column[static_cast<std::size_t>(i)];
        }
        const gbrl::row_matrix gradients = gbrl::row_matrix::Zero(rows, 1);
        const gbrl::binned_matrix binned =
            gbrl::bin_batch<TestType>(gbrl::feature_view::of(numeric), gradients.data(), 1, n_bins, 0, 1 + trial % 2);
        REQUIRE(binned.rows == rows);
        REQUIRE(binned.n_numeric == n_numeric);
        REQUIRE(binned.n_categorical == 0);
        REQUIRE(binned.bin_offset.size() == static_cast<std::size_t>(n_numeric + 1));
        CHECK(binned.bin_offset[0] == 0);
        for (gbrl::index_t f = 0; f < n_numeric; ++f) {
            const auto& thresholds = binned.thresholds[static_cast<std::size_t>(f)];
            std::vector<float> column(static_cast<std::size_t>(rows));
            for (gbrl::index_t i = 0; i < rows; ++i) column[static_cast<std::size_t>(i)] = numeric(i, f);
            CHECK(thresholds == TestType::thresholds(std::span<const float>(column), n_bins));
            CHECK(binned.n_bins(f) == static_cast<gbrl::index_t>(thresholds.size()) + 1);
            for (gbrl::index_t i = 0; i < rows; ++i) {
                const float x = numeric(i, f);
                gbrl::index_t below = 0;
                for (const float t : thresholds) below += t < x ? 1 : 0;
                const gbrl::index_t bin = binned.column(f)[i];
                REQUIRE(bin == below);
                for (std::size_t j = 0; j < thresholds.size(); ++j)
                    REQUIRE((x > thresholds[j]) == (bin > static_cast<gbrl::index_t>(j)));
            }
        }
    }
}

TEST_CASE("categorical candidates of a hand-made batch are ranked by mean squared gradient norm",
          "[data][candidates][categorical]") {
    // Feature 0 codes 0 1 0 2, feature 1 codes 5 5 6 6; squared gradient norms 1 9 4 0.25 (D = 1).
    // Means: (0,0) 2.5, (0,1) 9, (0,2) 0.25, (1,5) 5, (1,6) 2.125.
    gbrl::code_matrix codes(4, 2);
    codes << 0, 5, 1, 5, 0, 6, 2, 6;
    const gbrl::row_matrix numeric(4, 0);
    const std::vector<float> gradients{1, 3, 2, 0.5f};
    const gbrl::feature_view features = gbrl::feature_view::of(numeric, codes);
    using codes_t = std::vector<std::vector<std::int32_t>>;

    CHECK(gbrl::detail::categorical_candidates(features, gradients.data(), 1, 5) == codes_t{{0, 1, 2}, {5, 6}});
    CHECK(gbrl::detail::categorical_candidates(features, gradients.data(), 1, 100) == codes_t{{0, 1, 2}, {5, 6}});
    CHECK(gbrl::detail::categorical_candidates(features, gradients.data(), 1, 4) == codes_t{{0, 1}, {5, 6}});
    CHECK(gbrl::detail::categorical_candidates(features, gradients.data(), 1, 3) == codes_t{{0, 1}, {5}});
    CHECK(gbrl::detail::categorical_candidates(features, gradients.data(), 1, 2) == codes_t{{1}, {5}});
    CHECK(gbrl::detail::categorical_candidates(features, gradients.data(), 1, 1) == codes_t{{1}, {}});

    const gbrl::binned_matrix binned = gbrl::bin_batch<gbrl::quantile>(features, gradients.data(), 1, 16, 3, 1);
    CHECK(binned.categories == codes_t{{0, 1}, {5}});
    CHECK(binned.bin_offset == std::vector<gbrl::index_t>{0, 3, 5});
    CHECK(std::vector<std::uint16_t>(binned.column(0), binned.column(0) + 4) == std::vector<std::uint16_t>{1, 2, 1, 0});
    CHECK(std::vector<std::uint16_t>(binned.column(1), binned.column(1) + 4) == std::vector<std::uint16_t>{1, 1, 0, 0});
}

TEST_CASE("categorical candidates keep every pair present, or the largest mean squared split-gradient norms",
          "[data][candidates][categorical]") {
    gbrl::rng random(31);
    for (int trial = 0; trial < 40; ++trial) {
        const gbrl::index_t rows = 1 + static_cast<gbrl::index_t>(random.below(300));
        const gbrl::index_t n_numeric = static_cast<gbrl::index_t>(random.below(3));
        const gbrl::index_t n_categorical = 1 + static_cast<gbrl::index_t>(random.below(3));
        const gbrl::index_t n_outputs = 1 + static_cast<gbrl::index_t>(random.below(3));
        gbrl::row_matrix numeric(rows, n_numeric);
        for (gbrl::index_t i = 0; i < rows; ++i)
            for (gbrl::index_t f = 0; f < n_numeric; ++f) numeric(i, f) = static_cast<float>(random.uniform());
        gbrl::code_matrix codes(rows, n_categorical);
        std::vector<std::uint64_t> n_codes(static_cast<std::size_t>(n_categorical));
        for (auto& k : n_codes) k = 1 + random.below(12);
        // Every fourth trial spreads the codes far apart, past the code-indexed table's reach, so the
        // ordered-map path is checked too.
        // Every fourth trial from the third shifts them below zero (direct bin_batch callers may pass
        // negative codes; the ensemble rejects them).
        const std::int32_t spread = trial % 4 == 1 ? 100003 : 1;
        const std::int32_t shift = trial % 4 == 3 ? -5 : 0;
        for (gbrl::index_t i = 0; i < rows; ++i)
            for (gbrl::index_t c = 0; c < n_categorical; ++c)
                codes(i, c) =
                    shift + spread * static_cast<std::int32_t>(random.below(n_codes[static_cast<std::size_t>(c)]));
        gbrl::row_matrix gradients(rows, n_outputs);
        for (gbrl::index_t i = 0; i < rows; ++i)
            for (gbrl::index_t d = 0; d < n_outputs; ++d)
                gradients(i, d) = static_cast<float>(4.0 * random.uniform() - 2.0);

        // The plain computation: every pair present with the mean of |g|^2 over its samples.
        std::map<std::pair<gbrl::index_t, std::int32_t>, std::pair<double, int>> pairs;
        for (gbrl::index_t i = 0; i < rows; ++i) {
            double norm = 0;
            for (gbrl::index_t d = 0; d < n_outputs; ++d)
                norm += static_cast<double>(gradients(i, d)) * static_cast<double>(gradients(i, d));
            for (gbrl::index_t c = 0; c < n_categorical; ++c) {
                auto& entry = pairs[{c, codes(i, c)}];
                entry.first += norm;
                entry.second += 1;
            }
        }
        const auto n_pairs = static_cast<gbrl::index_t>(pairs.size());
        const gbrl::index_t max_candidates =
            trial % 3 == 0 ? n_pairs + static_cast<gbrl::index_t>(random.below(3))
                           : 1 + static_cast<gbrl::index_t>(random.below(static_cast<std::uint64_t>(n_pairs)));
        std::vector<std::tuple<double, gbrl::index_t, std::int32_t>> ranked;
        for (const auto& [key, sums] : pairs) ranked.emplace_back(sums.first / sums.second, key.first, key.second);
        std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
            if (std::get<0>(a) != std::get<0>(b)) return std::get<0>(a) > std::get<0>(b);
            return std::make_pair(std::get<1>(a), std::get<2>(a)) < std::make_pair(std::get<1>(b), std::get<2>(b));
        });
        std::vector<std::set<std::int32_t>> expected(static_cast<std::size_t>(n_categorical));
        for (gbrl::index_t k = 0; k < std::min(max_candidates, n_pairs); ++k)
            expected[static_cast<std::size_t>(std::get<1>(ranked[static_cast<std::size_t>(k)]))].insert(
                std::get<2>(ranked[static_cast<std::size_t>(k)]));

        const gbrl::feature_view features = gbrl::feature_view::of(numeric, codes);
        const gbrl::binned_matrix binned =
            gbrl::bin_batch<gbrl::quantile>(features, gradients.data(), n_outputs, 8, max_candidates, 2);
        REQUIRE(binned.categories.size() == static_cast<std::size_t>(n_categorical));
        gbrl::index_t kept = 0;
        for (gbrl::index_t c = 0; c < n_categorical; ++c) {
            const auto& got = binned.categories[static_cast<std::size_t>(c)];
            kept += static_cast<gbrl::index_t>(got.size());
            CHECK(std::is_sorted(got.begin(), got.end()));
            CHECK(std::set<std::int32_t>(got.begin(), got.end()) == expected[static_cast<std::size_t>(c)]);
            const gbrl::index_t f = n_numeric + c;
            CHECK(binned.is_categorical(f));
            CHECK(binned.n_bins(f) == static_cast<gbrl::index_t>(got.size()) + 1);
            // Bin b >= 1 is the b-th kept category, every other category is bin 0.
            for (gbrl::index_t i = 0; i < rows; ++i) {
                const auto found = std::find(got.begin(), got.end(), codes(i, c));
                const gbrl::index_t expected_bin = found == got.end() ? 0 : (found - got.begin()) + 1;
                REQUIRE(binned.column(f)[i] == expected_bin);
            }
        }
        CHECK(kept == std::min(max_candidates, n_pairs));
    }
}

TEST_CASE("bin_numeric alone gives a complete matrix whose categorical features have no candidates yet") {
    gbrl::rng random(41);
    const gbrl::index_t rows = 300;
    gbrl::row_matrix numeric(rows, 3);
    gbrl::code_matrix codes(rows, 2);
    gbrl::row_matrix gradients(rows, 2);
    for (gbrl::index_t i = 0; i < rows; ++i) {
        for (int f = 0; f < 3; ++f) numeric(i, f) = static_cast<float>(random.uniform());
        for (int c = 0; c < 2; ++c) codes(i, c) = static_cast<std::int32_t>(random.below(4));
        for (int d = 0; d < 2; ++d) gradients(i, d) = static_cast<float>(random.uniform() - 0.5);
    }
    const gbrl::feature_view features = gbrl::feature_view::of(numeric, codes);
    const gbrl::binned_matrix binned = gbrl::bin_numeric<gbrl::quantile>(features, 16, 1);
    REQUIRE(binned.bin_offset.size() == 6);
    for (gbrl::index_t f = 0; f < 3; ++f)
        CHECK(binned.n_bins(f) ==
              static_cast<gbrl::index_t>(binned.thresholds[static_cast<std::size_t>(f)].size()) + 1);
    CHECK(binned.n_bins(3) == 1);
    CHECK(binned.n_bins(4) == 1);
    // Usable as it is: every feature's bins hold every sample.
    std::vector<std::int32_t> samples(static_cast<std::size_t>(rows));
    for (std::size_t i = 0; i < samples.size(); ++i) samples[i] = static_cast<std::int32_t>(i);
    gbrl::histogram hist(binned.total_bins(), 2);
    gbrl::cpu::build_histogram(binned, gradients, samples, hist, 1);
    for (gbrl::index_t f = 0; f < binned.n_features(); ++f) {
        std::vector<double> total(3);
        gbrl::feature_total(hist, binned, f, total.data());
        CHECK(total[0] == static_cast<double>(rows));
    }
}
