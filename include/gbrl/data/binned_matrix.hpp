#pragma once
// A batch turned into small bin indices, the input of every histogram.
//
// Numeric feature with thresholds t_0 < ... < t_{k-1}: bin(x) = #{j : t_j < x}, in [0, k]; the
// candidate split j sends bins <= j left and bins > j right, which is exactly "x > t_j goes right".
// Categorical feature with candidate categories c_1 < ... < c_m (codes): bin(x) = b when x == c_b,
// 0 for every other category; the candidate split b sends bin b right (one-vs-rest).

#include "gbrl/core/error.hpp"
#include "gbrl/core/threading.hpp"
#include "gbrl/data/candidate_generator.hpp"
#include "gbrl/data/detail/numeric_binning.hpp"
#include "gbrl/data/feature_view.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <map>
#include <span>
#include <tuple>
#include <vector>

namespace gbrl {

/// Bin indices of one batch, feature-major, with the thresholds and categories the bins stand for.
struct binned_matrix {
    index_t rows = 0;
    index_t n_numeric = 0;
    index_t n_categorical = 0;
    /// bins[f * rows + i]: bin of sample i in feature f (numeric features first, then categorical).
    std::vector<std::uint16_t> bins;
    /// Numeric feature f: its thresholds (split at bin j means x > thresholds[f][j]).
    std::vector<std::vector<float>> thresholds;
    /// Categorical feature c: categories[c][b - 1] is the code of bin b (b >= 1).
    std::vector<std::vector<std::int32_t>> categories;
    /// First histogram row of each feature; feature f has bin_offset[f + 1] - bin_offset[f] bins.
    std::vector<index_t> bin_offset;

    [[nodiscard]] index_t n_features() const { return n_numeric + n_categorical; }
    [[nodiscard]] index_t total_bins() const { return bin_offset.back(); }
    [[nodiscard]] index_t n_bins(index_t feature) const { return bin_offset[feature + 1] - bin_offset[feature]; }
    [[nodiscard]] bool is_categorical(index_t feature) const { return feature >= n_numeric; }
    [[nodiscard]] const std::uint16_t* column(index_t feature) const { return bins.data() + feature * rows; }
};

namespace detail {

/// What a batch holds of one category of one feature: the sum of its samples' squared split-gradient
/// norms and their count.
struct category_stats {
    std::int32_t code = 0;
    double squared_norm_sum = 0;
    index_t count = 0;
};

/// Each sample's squared split-gradient norm.
inline std::vector<double> squared_norms(const float* split_gradients, index_t rows, index_t n_outputs) {
    std::vector<double> norms(static_cast<std::size_t>(rows));
    for (index_t i = 0; i < rows; ++i) {
        double squared_norm = 0;
        for (index_t d = 0; d < n_outputs; ++d) {
            const double g = split_gradients[i * n_outputs + d];
            squared_norm += g * g;
        }
        norms[static_cast<std::size_t>(i)] = squared_norm;
    }
    return norms;
}

/// True when codes in [smallest, largest] may index a table instead of a map or a search: they are
/// not negative and the table is not much larger than the batch (codes are dense in practice, but a
/// caller may pass any).
inline bool fits_code_table(std::int32_t smallest, std::int32_t largest, index_t rows) {
    return smallest >= 0 && static_cast<index_t>(largest) <= 4 * rows + 1024;
}

/// The categories of categorical feature c present in the batch, in code order, with their stats,
/// through an ordered map: for codes spread too far apart for a table indexed by code.
inline std::vector<category_stats> categories_present_sparse(const feature_view& features, index_t c,
                                                             const std::vector<double>& norms) {
    std::map<std::int32_t, category_stats> seen;
    for (index_t i = 0; i < features.rows(); ++i) {
        category_stats& entry = seen[features.code(i, c)];
        entry.squared_norm_sum += norms[static_cast<std::size_t>(i)];
        entry.count += 1;
    }
    std::vector<category_stats> present;
    present.reserve(seen.size());
    for (auto& [code, stats] : seen) {
        stats.code = code;
        present.push_back(stats);
    }
    return present;
}

/// The categories of every categorical feature present in the batch, in code order, with their
/// stats. Codes are dense (a dictionary numbers them 0, 1, 2, ...), so where a feature's largest code
/// is small against the batch one table indexed by (feature, code) replaces an ordered map: the same
/// sums in the same order (rows ascending) from one pass over the rows, without a node allocation
/// per category and a tree walk per sample.
inline std::vector<std::vector<category_stats>> categories_present(const feature_view& features,
                                                                   const std::vector<double>& norms) {
    const index_t n_categorical = features.n_categorical();
    std::vector<std::int32_t> largest(static_cast<std::size_t>(n_categorical), -1);
    std::vector<std::int32_t> smallest(static_cast<std::size_t>(n_categorical), 0);
    for (index_t i = 0; i < features.rows(); ++i) {
        const std::int32_t* row = features.code_row(i);
        for (index_t c = 0; c < n_categorical; ++c) {
            largest[static_cast<std::size_t>(c)] = std::max(largest[static_cast<std::size_t>(c)], row[c]);
            smallest[static_cast<std::size_t>(c)] = std::min(smallest[static_cast<std::size_t>(c)], row[c]);
        }
    }
    // offset[c]: where feature c's codes start in the table; -1 for a feature left to the map.
    std::vector<index_t> offset(static_cast<std::size_t>(n_categorical), -1);
    index_t table_size = 0;
    for (index_t c = 0; c < n_categorical; ++c)
        if (fits_code_table(smallest[static_cast<std::size_t>(c)], largest[static_cast<std::size_t>(c)],
                            features.rows())) {
            offset[static_cast<std::size_t>(c)] = table_size;
            table_size += static_cast<index_t>(largest[static_cast<std::size_t>(c)]) + 1;
        }
    std::vector<category_stats> table(static_cast<std::size_t>(table_size));
    for (index_t i = 0; i < features.rows(); ++i) {
        const std::int32_t* row = features.code_row(i);
        const double norm = norms[static_cast<std::size_t>(i)];
        for (index_t c = 0; c < n_categorical; ++c) {
            const index_t start = offset[static_cast<std::size_t>(c)];
            if (start < 0) continue;
            category_stats& entry = table[static_cast<std::size_t>(start + row[c])];
            entry.squared_norm_sum += norm;
            entry.count += 1;
        }
    }
    std::vector<std::vector<category_stats>> present(static_cast<std::size_t>(n_categorical));
    for (index_t c = 0; c < n_categorical; ++c) {
        const index_t start = offset[static_cast<std::size_t>(c)];
        if (start < 0) {
            present[static_cast<std::size_t>(c)] = categories_present_sparse(features, c, norms);
            continue;
        }
        for (std::int32_t code = 0; code <= largest[static_cast<std::size_t>(c)]; ++code) {
            category_stats entry = table[static_cast<std::size_t>(start + code)];
            if (entry.count == 0) continue;
            entry.code = code;
            present[static_cast<std::size_t>(c)].push_back(entry);
        }
    }
    return present;
}

/// Categorical candidates of a batch: every (feature, category) pair present, or, when there are more
/// than max_candidates, the max_candidates pairs with the largest mean squared split-gradient norm
/// (ties to the lower feature, then the lower code, so the choice is deterministic).
inline std::vector<std::vector<std::int32_t>> categorical_candidates(const feature_view& features,
                                                                     const float* split_gradients, index_t n_outputs,
                                                                     index_t max_candidates) {
    const std::vector<double> norms = squared_norms(split_gradients, features.rows(), n_outputs);
    const std::vector<std::vector<category_stats>> seen = categories_present(features, norms);
    index_t n_pairs = 0;
    for (const auto& present : seen) n_pairs += static_cast<index_t>(present.size());
    std::vector<std::vector<std::int32_t>> kept(seen.size());
    bool fits_bins = true;
    for (const auto& codes : seen) fits_bins = fits_bins && codes.size() <= static_cast<std::size_t>(k_max_bins);
    if (n_pairs <= max_candidates && fits_bins) {
        for (std::size_t c = 0; c < seen.size(); ++c)
            for (const category_stats& stats : seen[c]) kept[c].push_back(stats.code);
        return kept;
    }
    max_candidates = std::min(max_candidates, n_pairs);
    std::vector<std::tuple<double, std::size_t, std::int32_t>> ranked; // (-mean, feature, code)
    ranked.reserve(static_cast<std::size_t>(n_pairs));
    for (std::size_t c = 0; c < seen.size(); ++c)
        for (const category_stats& stats : seen[c])
            ranked.emplace_back(-stats.squared_norm_sum / static_cast<double>(stats.count), c, stats.code);
    std::sort(ranked.begin(), ranked.end());
    ranked.resize(static_cast<std::size_t>(max_candidates));
    // Bins are 16-bit: a feature keeps at most k_max_bins categories, the best-ranked ones.
    for (const auto& [score, c, code] : ranked)
        if (kept[c].size() < static_cast<std::size_t>(k_max_bins)) kept[c].push_back(code);
    for (auto& codes : kept) std::sort(codes.begin(), codes.end());
    return kept;
}

} // namespace detail

namespace detail {

/// A generator that can take a column as float_key keys (quantile, uniform); others get the floats.
template <class G>
concept key_threshold_generator = requires(std::span<const std::uint32_t> keys, const key_range& range, int n_bins,
                                           binning_scratch& scratch) {
    {
        G::thresholds_of_keys(keys, range, n_bins, scratch, [] { return std::span<const float>(); })
        } -> std::same_as<std::vector<float>>;
};

/// Keys of the numeric columns [first, last) of features, column after column (rows apart), and
/// their ranges. Rows are read once for the whole group: a row's columns share a cache line.
inline void gather_keys(const feature_view& features, index_t first, index_t last, std::uint32_t* keys,
                        key_range* ranges) {
    const index_t rows = features.rows();
    const index_t width = last - first;
    for (index_t g = 0; g < width; ++g) ranges[g] = key_range{};
    constexpr index_t k_tile = 16;
    for (index_t i0 = 0; i0 < rows; i0 += k_tile) {
        const index_t i1 = std::min(rows, i0 + k_tile);
        for (index_t g = 0; g < width; ++g) {
            std::uint32_t* out = keys + g * rows;
            std::uint32_t low = ranges[g].low;
            std::uint32_t high = ranges[g].high;
            bool negative_zero = false;
            for (index_t i = i0; i < i1; ++i) {
                const float x = features.numeric_row(i)[first + g];
                const std::uint32_t k = float_key(x);
                out[i] = k;
                low = std::min(low, k);
                high = std::max(high, k);
                negative_zero |= std::bit_cast<std::uint32_t>(x) == 0x80000000u;
            }
            ranges[g].low = low;
            ranges[g].high = high;
            ranges[g].negative_zero = ranges[g].negative_zero || negative_zero;
        }
    }
}

/// Thresholds and bins of numeric column f, whose keys and range gather_keys made.
template <candidate_generator Generator>
void bin_numeric_column(const feature_view& features, index_t f, std::span<const std::uint32_t> keys,
                        const key_range& range, int n_bins, binning_scratch& scratch, std::vector<float>& thresholds,
                        std::uint16_t* out) {
    const index_t rows = features.rows();
    auto column = [&] {
        float* values = sized(scratch.column, static_cast<std::size_t>(rows));
        for (index_t i = 0; i < rows; ++i) values[i] = features.numeric(i, f);
        return std::span<const float>(values, static_cast<std::size_t>(rows));
    };
    if constexpr (key_threshold_generator<Generator>) {
        thresholds = Generator::thresholds_of_keys(keys, range, n_bins, scratch, column);
    } else {
        thresholds = Generator::thresholds(column(), n_bins);
    }
    // Keys compare as the floats do unless a NaN is involved; thresholds must strictly increase.
    bool by_keys = rows == 0 || !range.has_nan();
    std::uint32_t* threshold_keys = sized(scratch.threshold_keys, thresholds.size() + 1);
    for (std::size_t j = 0; j < thresholds.size(); ++j) {
        threshold_keys[j] = float_key(thresholds[j]);
        by_keys = by_keys && !std::isnan(thresholds[j]) && (j == 0 || threshold_keys[j - 1] < threshold_keys[j]);
    }
    threshold_keys[thresholds.size()] = k_key_sentinel;
    if (by_keys) {
        bin_keys(keys, range, std::span<const std::uint32_t>(threshold_keys, thresholds.size() + 1), out, scratch);
        return;
    }
    const std::span<const float> values = column();
    for (index_t i = 0; i < rows; ++i)
        out[i] = static_cast<std::uint16_t>(
            std::lower_bound(thresholds.begin(), thresholds.end(), values[static_cast<std::size_t>(i)]) -
            thresholds.begin());
}

/// Every feature's first histogram row: a numeric feature has its thresholds + 1 bins, a
/// categorical one its candidates + 1 (bin 0: not a candidate).
inline void set_bin_offsets(binned_matrix& binned) {
    const index_t n_features = binned.n_features();
    binned.bin_offset.assign(static_cast<std::size_t>(n_features + 1), 0);
    for (index_t f = 0; f < n_features; ++f) {
        const index_t bins =
            f < binned.n_numeric
                ? static_cast<index_t>(binned.thresholds[static_cast<std::size_t>(f)].size()) + 1
                : static_cast<index_t>(binned.categories[static_cast<std::size_t>(f - binned.n_numeric)].size()) + 1;
        binned.bin_offset[static_cast<std::size_t>(f + 1)] = binned.bin_offset[static_cast<std::size_t>(f)] + bins;
    }
}

} // namespace detail

/// The numeric half of binning: thresholds from Generator over each numeric column of this batch
/// (at most n_bins) and the numeric bins. It depends on the observations only, so steps on the same
/// batch may share it (see bin_categorical). The categorical columns are left for bin_categorical;
/// until then they have no candidates.
///
/// Columns go in groups (one pass over the rows turns a group into integer keys), the groups spread
/// over threads; each column's result depends on that column only, so it is the same for any thread
/// count. docs/binning.md describes the algorithm; the result equals sorting each column and
/// binary-searching each value.
template <candidate_generator Generator>
binned_matrix bin_numeric(const feature_view& features, int n_bins, int n_threads) {
    binned_matrix binned;
    binned.rows = features.rows();
    binned.n_numeric = features.n_numeric();
    binned.n_categorical = features.n_categorical();
    const index_t rows = binned.rows;
    const index_t n_numeric = binned.n_numeric;
    binned.bins.resize(static_cast<std::size_t>(rows * binned.n_features()));
    binned.thresholds.resize(static_cast<std::size_t>(n_numeric));
    // Until bin_categorical, categorical features have no candidates (every bin 0), so the matrix
    // is complete, with offsets, already.
    binned.categories.resize(static_cast<std::size_t>(binned.n_categorical));
    if (n_numeric == 0) {
        detail::set_bin_offsets(binned);
        return binned;
    }
    constexpr index_t k_max_group = 16;
    const index_t threads = std::max(1, resolve_threads(n_threads));
    // At most 16 columns: a cache line of a row, read once for the group.
    const index_t group = std::clamp<index_t>((n_numeric + threads - 1) / threads, 1, k_max_group);
    const index_t n_groups = (n_numeric + group - 1) / group;
    parallel_for(0, n_groups, n_threads, rows * n_numeric * 16, [&](index_t g) {
        detail::binning_scratch& scratch = detail::thread_binning_scratch();
        const index_t first = g * group;
        const index_t last = std::min(n_numeric, first + group);
        std::uint32_t* keys = detail::sized(scratch.keys, static_cast<std::size_t>((last - first) * rows));
        std::array<detail::key_range, k_max_group> ranges;
        detail::gather_keys(features, first, last, keys, ranges.data());
        for (index_t f = first; f < last; ++f) {
            const std::span<const std::uint32_t> column(keys + (f - first) * rows, static_cast<std::size_t>(rows));
            detail::bin_numeric_column<Generator>(features, f, column, ranges[static_cast<std::size_t>(f - first)],
                                                  n_bins, scratch, binned.thresholds[static_cast<std::size_t>(f)],
                                                  binned.bins.data() + f * rows);
        }
    });
    detail::set_bin_offsets(binned);
    return binned;
}

/// The categorical half: candidates as in detail::categorical_candidates (split_gradients, rows x
/// n_outputs row-major, rank them), the categorical bins, and every feature's bin offsets.
inline void bin_categorical(binned_matrix& binned, const feature_view& features, const float* split_gradients,
                            index_t n_outputs, index_t max_categorical_candidates) {
    const index_t rows = binned.rows;
    binned.categories =
        detail::categorical_candidates(features, split_gradients, n_outputs, max_categorical_candidates);
    std::vector<std::uint16_t> bin_of_code;
    for (index_t c = 0; c < binned.n_categorical; ++c) {
        const auto& codes = binned.categories[static_cast<std::size_t>(c)];
        std::uint16_t* out = binned.bins.data() + (binned.n_numeric + c) * rows;
        if (codes.empty()) {
            std::fill(out, out + rows, std::uint16_t{0});
        } else if (detail::fits_code_table(codes.front(), codes.back(), rows)) {
            // Dense codes: a table from code to bin instead of a binary search per sample (whose
            // branches a predictor cannot learn).
            bin_of_code.assign(static_cast<std::size_t>(codes.back()) + 1, 0);
            for (std::size_t b = 0; b < codes.size(); ++b)
                bin_of_code[static_cast<std::size_t>(codes[b])] = static_cast<std::uint16_t>(b + 1);
            const auto size = static_cast<std::int32_t>(bin_of_code.size());
            for (index_t i = 0; i < rows; ++i) {
                const std::int32_t code = features.code(i, c);
                out[i] = code >= 0 && code < size ? bin_of_code[static_cast<std::size_t>(code)] : std::uint16_t{0};
            }
        } else {
            for (index_t i = 0; i < rows; ++i) {
                const auto found = std::lower_bound(codes.begin(), codes.end(), features.code(i, c));
                const bool is_candidate = found != codes.end() && *found == features.code(i, c);
                out[i] = is_candidate ? static_cast<std::uint16_t>(found - codes.begin() + 1) : 0;
            }
        }
    }
    detail::set_bin_offsets(binned);
}

/// Bins a batch: bin_numeric then bin_categorical.
template <candidate_generator Generator>
binned_matrix bin_batch(const feature_view& features, const float* split_gradients, index_t n_outputs, int n_bins,
                        index_t max_categorical_candidates, int n_threads) {
    binned_matrix binned = bin_numeric<Generator>(features, n_bins, n_threads);
    bin_categorical(binned, features, split_gradients, n_outputs, max_categorical_candidates);
    return binned;
}

} // namespace gbrl
