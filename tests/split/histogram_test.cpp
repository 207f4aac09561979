// Histograms: the CPU backend's build against a naive one, and sibling subtraction against a direct
// build of the other child.

#include <catch2/catch.hpp>
#include <gbrl/backend/cpu.hpp>
#include <gbrl/core/rng.hpp>
#include <gbrl/data/binned_matrix.hpp>
#include <gbrl/data/quantile.hpp>
#include <gbrl/split/histogram.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace {

using gbrl::index_t;

struct problem {
    gbrl::row_matrix numeric;
    gbrl::code_matrix codes;
    gbrl::row_matrix gradients;
    gbrl::binned_matrix binned;
};

problem random_problem(gbrl::rng& random, index_t rows, index_t n_numeric, index_t n_categorical, index_t n_outputs,
                       int n_bins) {
    problem p{gbrl::row_matrix(rows, n_numeric),
              gbrl::code_matrix(rows, n_categorical),
              gbrl::row_matrix(rows, n_outputs),
              {}};
    for (index_t i = 0; i < rows; ++i) {
        for (index_t f = 0; f < n_numeric; ++f) p.numeric(i, f) = static_cast<float>(10 * random.uniform() - 5);
        for (index_t c = 0; c < n_categorical; ++c) p.codes(i, c) = static_cast<std::int32_t>(random.below(6));
        for (index_t d = 0; d < n_outputs; ++d) p.gradients(i, d) = static_cast<float>(3 * random.uniform() - 1);
    }
    p.binned = gbrl::bin_batch<gbrl::quantile>(gbrl::feature_view::of(p.numeric, p.codes), p.gradients.data(),
                                               n_outputs, n_bins, n_categorical * 4, 1);
    return p;
}

/// The histogram written out plainly: for every feature and bin, the samples whose bin it is.
std::vector<double> naive_histogram(const problem& p, const std::vector<std::int32_t>& samples) {
    const index_t stride = p.gradients.cols() + 1;
    std::vector<double> values(static_cast<std::size_t>(p.binned.total_bins() * stride), 0.0);
    for (index_t f = 0; f < p.binned.n_features(); ++f)
        for (index_t b = 0; b < p.binned.n_bins(f); ++b) {
            double* row = values.data() + (p.binned.bin_offset[f] + b) * stride;
            for (const auto i : samples) {
                if (p.binned.bins[static_cast<std::size_t>(f * p.binned.rows + i)] != b) continue;
                row[0] += 1;
                for (index_t d = 0; d < p.gradients.cols(); ++d) row[1 + d] += p.gradients(i, d);
            }
        }
    return values;
}

/// Counts (every stride-th value) exactly, sums to 1e-9 relative or absolute.
void check_same(const std::vector<double>& got, const std::vector<double>& expected, index_t stride) {
    REQUIRE(got.size() == expected.size());
    for (std::size_t k = 0; k < got.size(); ++k) {
        INFO("entry " << k);
        if (k % static_cast<std::size_t>(stride) == 0)
            REQUIRE(got[k] == expected[k]);
        else
            REQUIRE(std::abs(got[k] - expected[k]) <= 1e-9 * std::max(1.0, std::abs(expected[k])));
    }
}

std::vector<double> values_of(const gbrl::histogram& hist) { return {hist.values().begin(), hist.values().end()}; }

} // namespace

TEST_CASE("the cpu histogram equals a naive histogram of the node's samples", "[split][histogram][cpu]") {
    gbrl::rng random(201);
    for (int trial = 0; trial < 16; ++trial) {
        const index_t rows = 1 + static_cast<index_t>(random.below(500));
        const index_t n_outputs = 1 + static_cast<index_t>(random.below(3));
        const index_t n_numeric = static_cast<index_t>(random.below(4)) + (trial % 4 == 0 ? 0 : 1);
        const index_t n_categorical = trial % 4 == 0 ? 2 : static_cast<index_t>(random.below(3));
        const problem p =
            random_problem(random, rows, n_numeric, n_categorical, n_outputs, 1 + static_cast<int>(random.below(64)));
        std::vector<std::int32_t> samples;
        const double share = trial % 3 == 0 ? 1.0 : random.uniform();
        for (index_t i = 0; i < rows; ++i)
            if (random.uniform() < share) samples.push_back(static_cast<std::int32_t>(i));

        gbrl::histogram hist(p.binned.total_bins(), n_outputs);
        REQUIRE(hist.stride() == n_outputs + 1);
        REQUIRE(hist.n_outputs() == n_outputs);
        std::fill(hist.values().begin(), hist.values().end(), 123.0); // the build must overwrite, not add
        gbrl::cpu::build_histogram(p.binned, p.gradients, samples, hist, 1 + trial % 2);
        const std::vector<double> expected = naive_histogram(p, samples);
        check_same(values_of(hist), expected, n_outputs + 1);

        // Every feature's bins hold every sample once.
        for (index_t f = 0; f < p.binned.n_features(); ++f) {
            std::vector<double> total(static_cast<std::size_t>(n_outputs + 1));
            gbrl::feature_total(hist, p.binned, f, total.data());
            CHECK(total[0] == static_cast<double>(samples.size()));
        }

        // Any thread count gives the same bits.
        gbrl::histogram two_threads(p.binned.total_bins(), n_outputs);
        gbrl::cpu::build_histogram(p.binned, p.gradients, samples, two_threads, 2);
        CHECK(values_of(two_threads) == values_of(hist));
    }
}

TEST_CASE("sibling subtraction equals a direct build of the other child", "[split][histogram]") {
    gbrl::rng random(202);
    for (int trial = 0; trial < 16; ++trial) {
        const index_t rows = 2 + static_cast<index_t>(random.below(400));
        const index_t n_outputs = 1 + static_cast<index_t>(random.below(3));
        const problem p = random_problem(random, rows, 1 + static_cast<index_t>(random.below(3)),
                                         static_cast<index_t>(random.below(3)), n_outputs, 32);
        // A parent node (a random subset) split into two children, either by a candidate of the
        // binned matrix (as a learner does) or at random.
        std::vector<std::int32_t> parent;
        for (index_t i = 0; i < rows; ++i)
            if (trial % 2 == 0 || random.uniform() < 0.7) parent.push_back(static_cast<std::int32_t>(i));
        const auto feature = static_cast<index_t>(random.below(static_cast<std::uint64_t>(p.binned.n_features())));
        const auto cut = static_cast<std::uint16_t>(random.below(static_cast<std::uint64_t>(p.binned.n_bins(feature))));
        std::vector<std::int32_t> left;
        std::vector<std::int32_t> right;
        for (const auto i : parent) {
            const std::uint16_t bin = p.binned.column(feature)[i];
            const bool goes_right =
                trial % 3 == 0 ? random.uniform() < 0.5 : (p.binned.is_categorical(feature) ? bin == cut : bin > cut);
            (goes_right ? right : left).push_back(i);
        }

        const index_t total_bins = p.binned.total_bins();
        gbrl::histogram parent_hist(total_bins, n_outputs);
        gbrl::histogram left_hist(total_bins, n_outputs);
        gbrl::histogram right_hist(total_bins, n_outputs);
        gbrl::cpu::build_histogram(p.binned, p.gradients, parent, parent_hist, 1);
        gbrl::cpu::build_histogram(p.binned, p.gradients, left, left_hist, 1);
        gbrl::cpu::build_histogram(p.binned, p.gradients, right, right_hist, 1);

        gbrl::histogram derived; // default-constructed: assign_difference gives it the parent's shape
        derived.assign_difference(parent_hist, left_hist);
        CHECK(derived.total_bins() == total_bins);
        CHECK(derived.stride() == n_outputs + 1);
        check_same(values_of(derived), values_of(right_hist), n_outputs + 1);
        check_same(values_of(derived), naive_histogram(p, right), n_outputs + 1);

        // In place, as the learners use it: the parent's storage becomes the larger child.
        gbrl::histogram in_place = parent_hist;
        in_place.assign_difference(in_place, right_hist);
        check_same(values_of(in_place), values_of(left_hist), n_outputs + 1);
    }
}
