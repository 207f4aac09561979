// The split criteria: histogram-based scores of every candidate against the formulas of
// the reference implementation (split/l2.hpp, split/cosine.hpp) evaluated straight from the samples, and
// the preparation of split gradients.

#include <catch2/catch.hpp>
#include <gbrl/backend/cpu.hpp>
#include <gbrl/core/rng.hpp>
#include <gbrl/data/binned_matrix.hpp>
#include <gbrl/data/quantile.hpp>
#include <gbrl/data/uniform.hpp>
#include <gbrl/split/cosine.hpp>
#include <gbrl/split/histogram.hpp>
#include <gbrl/split/l2.hpp>
#include <gbrl/split/split_finder.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <tuple>
#include <type_traits>
#include <vector>

#include "support/test_support.hpp"

namespace {

using gbrl::index_t;
using gbrl_test::reference_parent;
using gbrl_test::reference_score;

/// Observations, codes and raw gradients of one random batch.
struct batch {
    gbrl::row_matrix numeric;
    gbrl::code_matrix codes;
    gbrl::row_matrix raw;
};

batch random_batch(gbrl::rng& random, index_t rows, index_t n_numeric, index_t n_categorical, index_t n_outputs) {
    batch b{gbrl::row_matrix(rows, n_numeric), gbrl::code_matrix(rows, n_categorical),
            gbrl::row_matrix(rows, n_outputs)};
    for (index_t i = 0; i < rows; ++i) {
        for (index_t f = 0; f < n_numeric; ++f) {
            // Some columns with repeated values, some continuous.
            const double u = random.uniform();
            b.numeric(i, f) = f % 2 == 0 ? static_cast<float>(std::floor(8 * u)) : static_cast<float>(2 * u - 1);
        }
        for (index_t c = 0; c < n_categorical; ++c) b.codes(i, c) = static_cast<std::int32_t>(random.below(3 + 2 * c));
    }
    std::vector<double> offset(static_cast<std::size_t>(n_outputs));
    for (auto& o : offset) o = (random.uniform() < 0.5 ? -1 : 1) * (0.2 + random.uniform());
    for (index_t i = 0; i < rows; ++i)
        for (index_t d = 0; d < n_outputs; ++d)
            b.raw(i, d) = static_cast<float>(offset[static_cast<std::size_t>(d)] + 2 * random.uniform() - 1);
    return b;
}

bool close(double got, double expected, double relative = 1e-9) {
    return std::abs(got - expected) <= relative * std::max(std::abs(got), std::abs(expected));
}

/// A random subset of [0, rows), increasing; kind picks its size (empty, one sample, sparse ... all).
std::vector<std::int32_t> random_subset(gbrl::rng& random, index_t rows, int kind) {
    std::vector<std::int32_t> subset;
    if (kind == 0) return subset;
    if (kind == 1) {
        subset.push_back(static_cast<std::int32_t>(random.below(static_cast<std::uint64_t>(rows))));
        return subset;
    }
    const double p = kind == 2 ? 0.05 : kind == 3 ? 0.3 : kind == 4 ? 0.8 : 1.0;
    for (index_t i = 0; i < rows; ++i)
        if (random.uniform() < p) subset.push_back(static_cast<std::int32_t>(i));
    return subset;
}

using criteria = std::tuple<gbrl::l2, gbrl::cosine>;

} // namespace

TEMPLATE_LIST_TEST_CASE("every candidate's histogram score equals the brute-force score from the samples",
                        "[split][criterion]", criteria) {
    using Criterion = TestType;
    gbrl::rng random(101);
    int n_candidates_checked = 0;
    int n_categorical_checked = 0;
    int n_repeats_checked = 0;
    int n_mirrors_checked = 0;
    for (int trial = 0; trial < 30; ++trial) {
        const index_t n_outputs = trial % 2 == 0 ? 1 : 3;
        const index_t rows = 40 + static_cast<index_t>(random.below(160));
        const index_t n_numeric = 1 + static_cast<index_t>(random.below(3));
        const index_t n_categorical = static_cast<index_t>(random.below(3));
        const batch b = random_batch(random, rows, n_numeric, n_categorical, n_outputs);
        gbrl::row_matrix g;
        Criterion::prepare(b.raw, g);
        REQUIRE(g.rows() == rows);
        REQUIRE(g.cols() == n_outputs);

        const int n_bins = 1 + static_cast<int>(random.below(trial % 4 < 2 ? 12 : 300));
        const index_t max_categorical = trial % 3 == 0 ? 3 : n_categorical * n_bins;
        const gbrl::feature_view features = gbrl::feature_view::of(b.numeric, b.codes);
        const gbrl::binned_matrix binned =
            trial % 4 == 3 ? gbrl::bin_batch<gbrl::uniform>(features, g.data(), n_outputs, n_bins, max_categorical, 1)
                           : gbrl::bin_batch<gbrl::quantile>(features, g.data(), n_outputs, n_bins, max_categorical, 1);

        for (int kind = 0; kind <= 5; ++kind) {
            const std::vector<std::int32_t> node = random_subset(random, rows, kind);
            gbrl::histogram hist(binned.total_bins(), n_outputs);
            gbrl::cpu::build_histogram(binned, g, node, hist, 1);

            // The parent's term from the node's totals.
            const std::vector<double> total = gbrl::node_total(hist, binned);
            CHECK(total[0] == static_cast<double>(node.size()));
            const double parent = Criterion::parent_term(total.data(), n_outputs);
            CHECK(close(parent, reference_parent<Criterion>(g, node)));

            for (index_t f = 0; f < binned.n_features(); ++f) {
                const bool categorical = binned.is_categorical(f);
                std::vector<double> scratch(static_cast<std::size_t>(3 * (n_outputs + 1)));
                std::vector<index_t> visited;
                // The two sides of a candidate straight from the samples and the raw values.
                const auto sides = [&](index_t candidate, std::vector<std::int32_t>& l, std::vector<std::int32_t>& r) {
                    for (const auto i : node) {
                        bool goes_right = false;
                        if (categorical)
                            goes_right =
                                b.codes(i, f - n_numeric) == binned.categories[static_cast<std::size_t>(f - n_numeric)]
                                                                              [static_cast<std::size_t>(candidate - 1)];
                        else
                            goes_right =
                                b.numeric(i, f) >
                                binned.thresholds[static_cast<std::size_t>(f)][static_cast<std::size_t>(candidate)];
                        (goes_right ? r : l).push_back(i);
                    }
                };
                std::size_t previous_left = 0;
                // A mirrored upper candidate has the lower one's sides: its own, swapped.
                const gbrl::mirrored_pair mirror =
                    categorical ? gbrl::mirrored_candidates(hist, binned.bin_offset[f], binned.n_bins(f))
                                : gbrl::mirrored_pair{};
                double mirror_score = 0;
                gbrl::scan_feature(
                    hist, binned, f, total.data(), scratch.data(),
                    [&](index_t candidate, const double* left, const double* right) {
                        visited.push_back(candidate);
                        std::vector<std::int32_t> l;
                        std::vector<std::int32_t> r;
                        sides(candidate, l, r);
                        if (candidate == mirror.upper) {
                            std::swap(l, r);
                            ++n_mirrors_checked;
                        }
                        previous_left = l.size();
                        REQUIRE(left[0] == static_cast<double>(l.size()));
                        REQUIRE(right[0] == static_cast<double>(r.size()));
                        const double score = Criterion::score(left, right, n_outputs);
                        if (candidate == mirror.lower) mirror_score = score;
                        if (candidate == mirror.upper) CHECK(score == mirror_score); // an exact tie
                        const double expected = reference_score<Criterion>(g, l, r);
                        INFO("feature " << f << " candidate " << candidate << " n_L " << l.size() << " n_R " << r.size()
                                        << ": histogram score " << score << ", brute-force score " << expected);
                        CHECK(close(score, expected));
                        // A split never scores below its parent (Cauchy-Schwarz).
                        CHECK(score >= parent - 1e-9 * std::max(1.0, parent));
                        ++n_candidates_checked;
                        n_categorical_checked += categorical ? 1 : 0;
                    },
                    [&](index_t candidate) {
                        // Skipped as a repeat: numeric, and its sides are those of the candidate before.
                        visited.push_back(candidate);
                        REQUIRE(!categorical);
                        std::vector<std::int32_t> l;
                        std::vector<std::int32_t> r;
                        sides(candidate, l, r);
                        REQUIRE(l.size() == previous_left);
                        ++n_repeats_checked;
                    });
                // Every candidate, in order: thresholds 0 .. k-1, categories 1 .. m.
                const index_t n_candidates =
                    categorical
                        ? static_cast<index_t>(binned.categories[static_cast<std::size_t>(f - n_numeric)].size())
                        : static_cast<index_t>(binned.thresholds[static_cast<std::size_t>(f)].size());
                REQUIRE(static_cast<index_t>(visited.size()) == n_candidates);
                for (index_t k = 0; k < n_candidates; ++k)
                    CHECK(visited[static_cast<std::size_t>(k)] == k + (categorical ? 1 : 0));
            }
        }
    }
    CHECK(n_candidates_checked > 3000);
    CHECK(n_repeats_checked > 1000);
    CHECK(n_mirrors_checked >= 5);
    CHECK(n_categorical_checked > 200);
}

TEMPLATE_LIST_TEST_CASE("a criterion scores an empty side as zero and is symmetric in its sides", "[split][criterion]",
                        criteria) {
    using Criterion = TestType;
    const double empty[4] = {0, 0, 0, 0};
    const double side[4] = {4, 2, -6, 1}; // 4 samples, sums 2, -6, 1: n |mu|^2 = 41 / 4
    const double other[4] = {2, 1, 1, -3};
    CHECK(Criterion::score(empty, empty, 3) == 0);
    CHECK(Criterion::parent_term(empty, 3) == 0);
    const double expected_mass = 41.0 / 4.0;
    const double expected = std::is_same_v<Criterion, gbrl::l2> ? expected_mass : std::sqrt(expected_mass);
    CHECK(Criterion::score(side, empty, 3) == Approx(expected).epsilon(1e-12));
    CHECK(Criterion::score(empty, side, 3) == Approx(expected).epsilon(1e-12));
    CHECK(Criterion::parent_term(side, 3) == Approx(expected).epsilon(1e-12));
    CHECK(Criterion::score(side, other, 3) == Criterion::score(other, side, 3));
}

TEST_CASE("l2 prepares split gradients by standardising each column with the n-1 deviation plus 1e-8", "[split][l2]") {
    gbrl::rng random(7);
    for (const index_t rows : {index_t{1}, index_t{2}, index_t{5}, index_t{300}}) {
        gbrl::row_matrix raw(rows, 3);
        for (index_t i = 0; i < rows; ++i) {
            raw(i, 0) = static_cast<float>(3 + 5 * random.uniform());
            raw(i, 1) = 0.75f; // constant column: everything becomes 0
            // A small deviation (about 3e-4), so that leaving out the 1e-8 would show.
            raw(i, 2) = static_cast<float>(1e-3 * (random.uniform() - 0.5));
        }
        gbrl::row_matrix prepared(7, 2); // wrong shape on purpose: prepare resizes
        gbrl::l2::prepare(raw, prepared);
        REQUIRE(prepared.rows() == rows);
        REQUIRE(prepared.cols() == 3);
        for (index_t d = 0; d < 3; ++d) {
            double mean = 0;
            for (index_t i = 0; i < rows; ++i) mean += raw(i, d);
            mean /= static_cast<double>(rows);
            double var = 0;
            for (index_t i = 0; i < rows; ++i) var += (raw(i, d) - mean) * (raw(i, d) - mean);
            const double std_dev = rows > 1 ? std::sqrt(var / static_cast<double>(rows - 1)) : 0.0;
            for (index_t i = 0; i < rows; ++i) {
                const auto expected = static_cast<float>((raw(i, d) - mean) / (std_dev + 1e-8));
                INFO("rows " << rows << " column " << d << " row " << i);
                CHECK(prepared(i, d) == Approx(expected).epsilon(3e-7).margin(1e-30));
            }
        }
        for (index_t i = 0; i < rows; ++i) CHECK(prepared(i, 1) == 0.0f);
        if (rows == 1)
            for (index_t d = 0; d < 3; ++d) CHECK(prepared(0, d) == 0.0f);
        if (rows == 300) {
            // The standardised column has mean 0 and sample variance 1.
            double m = 0;
            double ss = 0;
            for (index_t i = 0; i < rows; ++i) m += prepared(i, 0);
            for (index_t i = 0; i < rows; ++i) ss += prepared(i, 0) * prepared(i, 0);
            CHECK(std::abs(m / rows) < 1e-6);
            CHECK(ss / (rows - 1) == Approx(1.0).epsilon(1e-5));
        }
    }
}

TEST_CASE("cosine uses the raw gradients as split gradients", "[split][cosine]") {
    gbrl::rng random(8);
    gbrl::row_matrix raw(50, 3);
    for (index_t i = 0; i < raw.rows(); ++i)
        for (index_t d = 0; d < raw.cols(); ++d) raw(i, d) = static_cast<float>(random.uniform() - 0.3);
    gbrl::row_matrix prepared(2, 9);
    gbrl::cosine::prepare(raw, prepared);
    REQUIRE(prepared.rows() == raw.rows());
    REQUIRE(prepared.cols() == raw.cols());
    CHECK(prepared == raw);
}
