// The fast numeric binning (docs/binning.md) against the slow one it replaced
// (binning_reference.hpp): the same threshold floats to the bit and the same bins, for any thread
// count, over random batches of many sizes and shapes.

#include "data/binning_reference.hpp"

#include <catch2/catch.hpp>
#include <gbrl/core/rng.hpp>
#include <gbrl/data/binned_matrix.hpp>
#include <gbrl/data/quantile.hpp>
#include <gbrl/data/uniform.hpp>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <vector>

namespace {

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

/// One column of n values of a given kind.
std::vector<float> make_column(gbrl::rng& random, std::size_t n, int kind) {
    std::vector<float> column(n);
    for (auto& x : column) {
        const double u = random.uniform();
        switch (kind) {
        case 0:
            x = static_cast<float>(6.0 * u - 3.0);
            break; // continuous
        case 1:
            x = static_cast<float>(random.below(5)) - 2.0f;
            break; // heavy duplicates
        case 2:
            x = 1.5f;
            break; // constant
        case 3:
            x = u < 0.3 ? -0.0f : (u < 0.6 ? 0.0f : static_cast<float>(u - 0.8));
            break; // -0 and +0
        case 4:    // every key digit: signs, tiny and huge magnitudes, subnormals
            x = std::bit_cast<float>(static_cast<std::uint32_t>(random.below(0xFF800000u)) & 0xFF7FFFFFu);
            if (std::isnan(x)) x = 1.0f;
            break;
        case 5:
            x = static_cast<float>(1000.0 + 1e-3 * static_cast<double>(random.below(7)));
            break; // narrow
        case 6:
            x = u < 0.9 ? 0.25f : static_cast<float>(u);
            break; // one value dominates
        case 7:
            x = static_cast<float>(std::exp(20.0 * u - 10.0)) * (u < 0.5 ? -1.0f : 1.0f);
            break; // wide
        case 8:
            x = u < 0.5 ? -0.0f : 0.0f;
            break; // only zeros
        default:
            x = u < 0.01 ? std::numeric_limits<float>::infinity() : static_cast<float>(u);
            break; // +inf
        }
    }
    return column;
}

template <class Generator, class Reference> void check_batch(const gbrl::row_matrix& numeric, int n_bins) {
    const gbrl::feature_view features = gbrl::feature_view::of(numeric);
    const gbrl_test::reference_binning expected = gbrl_test::reference_bin_numeric<Reference>(features, n_bins);
    for (const int threads : {1, 2}) {
        const gbrl::binned_matrix binned = gbrl::bin_numeric<Generator>(features, n_bins, threads);
        REQUIRE(binned.thresholds.size() == expected.thresholds.size());
        for (std::size_t f = 0; f < expected.thresholds.size(); ++f) {
            INFO("feature " << f << ", threads " << threads << ", n_bins " << n_bins << ", rows " << numeric.rows());
            REQUIRE(same_bits(binned.thresholds[f], expected.thresholds[f]));
        }
        REQUIRE(binned.bins.size() == expected.bins.size());
        REQUIRE(binned.bins == expected.bins);
    }
    // The public per-column functions agree with the reference too.
    for (gbrl::index_t f = 0; f < numeric.cols(); ++f) {
        std::vector<float> column(static_cast<std::size_t>(numeric.rows()));
        for (gbrl::index_t i = 0; i < numeric.rows(); ++i) column[static_cast<std::size_t>(i)] = numeric(i, f);
        REQUIRE(same_bits(Generator::thresholds(std::span<const float>(column), n_bins),
                          Reference::thresholds(std::span<const float>(column), n_bins)));
    }
}

template <class Generator, class Reference> void check_random_batches(std::uint64_t seed) {
    gbrl::rng random(seed);
    const std::vector<gbrl::index_t> sizes{0, 1, 2, 3, 7, 16, 17, 63, 100, 257, 1000, 2048, 4099, 100000};
    for (const gbrl::index_t rows : sizes) {
        const int trials = rows >= 10000 ? 1 : 4;
        for (int trial = 0; trial < trials; ++trial) {
            const gbrl::index_t n_numeric = rows >= 10000 ? 10 : 1 + static_cast<gbrl::index_t>(random.below(12));
            const int n_bins = trial == 0 ? 256 : 1 + static_cast<int>(random.below(trial == 1 ? 8 : 600));
            gbrl::row_matrix numeric(rows, n_numeric);
            for (gbrl::index_t f = 0; f < n_numeric; ++f) {
                const int kind = static_cast<int>((f + static_cast<gbrl::index_t>(trial)) % 10);
                const std::vector<float> column = make_column(random, static_cast<std::size_t>(rows), kind);
                for (gbrl::index_t i = 0; i < rows; ++i) numeric(i, f) = column[static_cast<std::size_t>(i)];
            }
            check_batch<Generator, Reference>(numeric, n_bins);
        }
    }
}

} // namespace

TEST_CASE("fast quantile binning equals sorting and binary search", "[data][binning][quantile]") {
    check_random_batches<gbrl::quantile, gbrl_test::reference_quantile>(41);
}

TEST_CASE("fast uniform binning equals minmax and binary search", "[data][binning][uniform]") {
    check_random_batches<gbrl::uniform, gbrl_test::reference_uniform>(42);
}

TEST_CASE("fast binning equals the reference on hand-made edge columns", "[data][binning]") {
    // -0 and +0 in one column, with a zero threshold: the sign is std::sort's, kept exactly.
    gbrl::row_matrix zeros(6, 2);
    zeros << -0.0f, 0.0f, 0.0f, -0.0f, -0.0f, 0.0f, 1.0f, 1.0f, 0.0f, -0.0f, -1.0f, 2.0f;
    check_batch<gbrl::quantile, gbrl_test::reference_quantile>(zeros, 3);
    check_batch<gbrl::uniform, gbrl_test::reference_uniform>(zeros, 3);
    // The extremes of float, infinities and subnormals.
    gbrl::row_matrix extremes(7, 1);
    extremes << -std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
        -std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
        std::numeric_limits<float>::denorm_min(), -std::numeric_limits<float>::denorm_min(), 0.0f;
    check_batch<gbrl::quantile, gbrl_test::reference_quantile>(extremes, 4);
    check_batch<gbrl::uniform, gbrl_test::reference_uniform>(extremes, 4);
    // Two values one float step apart, many copies of each.
    gbrl::row_matrix close(300, 1);
    for (gbrl::index_t i = 0; i < 300; ++i) close(i, 0) = i % 3 == 0 ? 1.0f : std::nextafter(1.0f, 2.0f);
    check_batch<gbrl::quantile, gbrl_test::reference_quantile>(close, 255);
    check_batch<gbrl::uniform, gbrl_test::reference_uniform>(close, 255);
    // A NaN (outside the public contract) takes the old path exactly.
    gbrl::row_matrix nan(5, 1);
    nan << 1.0f, std::numeric_limits<float>::quiet_NaN(), 3.0f, 2.0f, 0.5f;
    check_batch<gbrl::quantile, gbrl_test::reference_quantile>(nan, 2);
    check_batch<gbrl::uniform, gbrl_test::reference_uniform>(nan, 2);
}

TEST_CASE("float keys order like the floats", "[data][binning]") {
    gbrl::rng random(43);
    for (int trial = 0; trial < 20000; ++trial) {
        const auto a = std::bit_cast<float>(static_cast<std::uint32_t>(random.below(std::uint64_t{1} << 32)));
        const auto b = std::bit_cast<float>(static_cast<std::uint32_t>(random.below(std::uint64_t{1} << 32)));
        if (std::isnan(a) || std::isnan(b)) continue;
        REQUIRE((gbrl::detail::float_key(a) < gbrl::detail::float_key(b)) == (a < b));
        REQUIRE((gbrl::detail::float_key(a) == gbrl::detail::float_key(b)) == (a == b));
        REQUIRE(gbrl::detail::key_float(gbrl::detail::float_key(a)) == a);
    }
    CHECK(gbrl::detail::float_key(-0.0f) == gbrl::detail::float_key(0.0f));
    CHECK(std::signbit(gbrl::detail::key_float(gbrl::detail::float_key(-0.0f))) == false);
}
