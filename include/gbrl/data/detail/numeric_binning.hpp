#pragma once
// The machinery of fast numeric binning (docs/binning.md): order-preserving integer keys of floats,
// exact selection of the values at given ranks by radix histograms (no sort), and binning through a
// bucket table over a column's key range. Every result equals the one of sorting the column and
// binary-searching each value (tests/data/binning_reference.hpp keeps that slow version).

#include "gbrl/core/config.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace gbrl::detail {

/// An unsigned key with key(a) < key(b) exactly when a < b, for floats that are not NaN; -0 and +0
/// (equal floats) get the same key, the one of +0 (x + 0 turns -0 into +0 and keeps every other value).
inline std::uint32_t float_key(float x) {
    const auto bits = std::bit_cast<std::uint32_t>(x + 0.0f);
    // Negative: flip every bit (larger magnitude, smaller key); positive: set the sign bit.
    const std::uint32_t mask = (std::uint32_t{0} - (bits >> 31)) | 0x80000000u;
    return bits ^ mask;
}

/// The float of a key (the inverse of float_key, +0 for the key of zero).
inline float key_float(std::uint32_t key) {
    const std::uint32_t mask = ((key >> 31) - 1u) | 0x80000000u;
    return std::bit_cast<float>(key ^ mask);
}

inline constexpr std::uint32_t k_key_of_negative_infinity = 0x007FFFFFu;
inline constexpr std::uint32_t k_key_of_positive_infinity = 0xFF800000u;
/// Above every key of a float that is not NaN: the sentinel after a column's threshold keys.
inline constexpr std::uint32_t k_key_sentinel = 0xFFFFFFFFu;

/// Smallest and largest key of a column (of at least one value).
struct key_range {
    std::uint32_t low = std::numeric_limits<std::uint32_t>::max();
    std::uint32_t high = 0;
    /// Whether the column holds a -0 (its key is the one of +0; only a threshold or an extreme of zero
    /// can tell the two apart, and exact results then take the slow path).
    bool negative_zero = false;
    /// Whether some value was NaN (its key lies outside the keys of -inf .. +inf).
    [[nodiscard]] bool has_nan() const { return low < k_key_of_negative_infinity || high > k_key_of_positive_infinity; }
};

/// A monotone map of a range's keys to at most n_buckets buckets: key a < key b gives bucket(a) <=
/// bucket(b), which is all that exactness needs (a key in a lower bucket is smaller). Buckets are
/// even in value, floor((x - min) * scale), where data and quantiles are dense; ranges too narrow or
/// too wide for a finite scale fall back to even buckets in key space.
struct bucketing {
    float min = 0;
    float scale = 0;
    std::uint32_t low = 0;
    int shift = -1; // >= 0: key buckets (key - low) >> shift
    std::size_t n_buckets = 1;

    bucketing(const key_range& range, int bits) : min(key_float(range.low)), low(range.low) {
        const std::size_t wanted = std::size_t{1} << bits;
        const double width = static_cast<double>(key_float(range.high)) - static_cast<double>(min);
        const auto s = static_cast<float>(static_cast<double>(wanted) / width);
        if (width > 0 && std::isfinite(s) && s > 0 && std::isfinite(static_cast<float>(width))) {
            scale = s;
            n_buckets = wanted;
        } else {
            const std::uint32_t span = range.high - range.low;
            shift = std::max(0, static_cast<int>(std::bit_width(span)) - bits);
            n_buckets = static_cast<std::size_t>(span >> shift) + 1;
        }
    }
    [[nodiscard]] std::size_t operator()(std::uint32_t key) const {
        if (shift >= 0) return key < low ? 0 : (key - low) >> shift; // callers clamp above
        const float v = (key_float(key) - min) * scale;
        const float top = static_cast<float>(n_buckets - 1);
        return static_cast<std::size_t>(static_cast<std::int32_t>(std::clamp(v, 0.0f, top)));
    }
};

/// Bits of the top-level histogram for a column of n values: about n / 2 buckets, 64 .. 65536.
inline int histogram_bits(std::size_t n) { return std::clamp(static_cast<int>(std::bit_width(n)) - 1, 6, 16); }

/// Per-thread buffers, reused from column to column and call to call (no allocation once warm).
struct binning_scratch {
    static constexpr int k_levels = 8;
    struct level {
        std::vector<std::uint32_t> counts;
        std::vector<std::uint32_t> cursor;
        std::vector<std::uint32_t> ids;
        std::vector<std::uint32_t> candidates;
        std::vector<std::size_t> ranks;
    };
    std::array<level, k_levels> levels;
    std::vector<std::uint32_t> keys;           // a group of columns, column after column
    std::vector<std::size_t> ranks;            // the ranks a generator asks for
    std::vector<std::uint32_t> rank_keys;      // the keys at those ranks
    std::vector<std::uint32_t> threshold_keys; // keys of a column's thresholds, then k_key_sentinel
    std::vector<std::uint16_t> table;          // bin of the first key of each bucket
    std::vector<float> column;                 // a column as floats, for the rare exact fallbacks
};

inline binning_scratch& thread_binning_scratch() {
    thread_local binning_scratch scratch;
    return scratch;
}

template <class T> T* sized(std::vector<T>& buffer, std::size_t n) {
    if (buffer.size() < n) buffer.resize(n);
    return buffer.data();
}

/// range of a column of keys.
inline key_range range_of(std::span<const std::uint32_t> keys) {
    std::uint32_t low = std::numeric_limits<std::uint32_t>::max();
    std::uint32_t high = 0;
    for (const std::uint32_t k : keys) {
        low = std::min(low, k);
        high = std::max(high, k);
    }
    return {low, high, false};
}

/// Keys of a column of floats, and their range.
inline key_range keys_of(std::span<const float> column, std::uint32_t* keys) {
    key_range range;
    for (std::size_t i = 0; i < column.size(); ++i) {
        const std::uint32_t k = float_key(column[i]);
        keys[i] = k;
        range.low = std::min(range.low, k);
        range.high = std::max(range.high, k);
        range.negative_zero = range.negative_zero || std::bit_cast<std::uint32_t>(column[i]) == 0x80000000u;
    }
    return range;
}

/// Sorts a few keys in place.
inline void insertion_sort(std::uint32_t* keys, std::size_t n) {
    for (std::size_t i = 1; i < n; ++i) {
        const std::uint32_t k = keys[i];
        std::size_t j = i;
        for (; j > 0 && keys[j - 1] > k; --j) keys[j] = keys[j - 1];
        keys[j] = k;
    }
}

/// How many of ranks[j], ranks[j + 1], ... are below end.
inline std::size_t ranks_in(std::span<const std::size_t> ranks, std::size_t j, std::size_t end) {
    std::size_t count = 0;
    while (j + count < ranks.size() && ranks[j + count] < end) ++count;
    return count;
}

/// Selection among at most Width keys: the key of local rank r is the one with r in [#{less},
/// #{less or equal}); fixed-width loops (the keys padded with k_key_sentinel) have no branches.
template <std::size_t Width>
void select_few(const std::uint32_t* keys, std::size_t size, const std::size_t* ranks, std::size_t m,
                std::size_t first_rank, std::uint32_t* out) {
    std::array<std::uint32_t, Width> k;
    k.fill(k_key_sentinel);
    std::copy(keys, keys + size, k.begin());
    std::array<std::uint32_t, Width> less{};
    std::array<std::uint32_t, Width> not_greater{};
    for (std::size_t a = 0; a < Width; ++a) {
        std::uint32_t lt = 0;
        std::uint32_t le = 0;
        for (std::size_t c = 0; c < Width; ++c) {
            lt += k[c] < k[a] ? 1u : 0u;
            le += k[c] <= k[a] ? 1u : 0u;
        }
        less[a] = lt;
        not_greater[a] = le;
    }
    for (std::size_t j = 0; j < m; ++j) {
        const auto r = static_cast<std::uint32_t>(ranks[j] - first_rank);
        std::uint32_t key = 0;
        for (std::size_t a = 0; a < Width; ++a) key = less[a] <= r && r < not_greater[a] ? k[a] : key;
        out[j] = key;
    }
}

/// out[j] = the key of rank ranks[j] (0-based) in the sorted keys, for ascending ranks < keys.size();
/// range is the keys' range. Recursive most-significant-digit radix selection: a histogram over
/// monotone buckets (bucketing) places every rank in one bucket; the buckets holding a rank are
/// gathered and selected again on their own range (a few keys: sorted in place). The keys are only
/// read at depth 0; deeper, they are scratch of the level above and may be reordered.
inline void select_ranks(std::span<std::uint32_t> keys, key_range range, std::span<const std::size_t> ranks,
                         std::uint32_t* out, binning_scratch& scratch, int depth) {
    const std::size_t n = keys.size();
    const std::size_t m = ranks.size();
    if (m == 0) return;
    if (range.low == range.high) {
        std::fill(out, out + m, range.low);
        return;
    }
    auto& lvl = scratch.levels[static_cast<std::size_t>(depth)];
    if (n <= 64 || depth + 1 >= binning_scratch::k_levels) {
        std::uint32_t* copy = keys.data();
        if (depth == 0) {
            copy = sized(lvl.candidates, n);
            std::copy(keys.begin(), keys.end(), copy);
        }
        if (n <= 16) {
            insertion_sort(copy, n);
        } else if (m == 1) {
            std::nth_element(copy, copy + ranks[0], copy + n);
        } else {
            std::sort(copy, copy + n);
        }
        for (std::size_t j = 0; j < m; ++j) out[j] = copy[ranks[j]];
        return;
    }
    // About 8 keys a bucket, at most 2^16 buckets.
    const bucketing bucket(range, std::clamp(static_cast<int>(std::bit_width(n)) - 1, 4, 16));
    const std::size_t nb = bucket.n_buckets;
    std::uint32_t* counts = sized(lvl.counts, nb + 1);
    std::fill(counts, counts + nb + 1, 0u);
    std::uint32_t* ids = sized(lvl.ids, n);
    for (std::size_t i = 0; i < n; ++i) {
        const auto b = static_cast<std::uint32_t>(bucket(keys[i]));
        ids[i] = b;
        ++counts[b];
    }
    // counts[b] becomes the first rank of bucket b; the ranks are walked alongside. cursor[b] is
    // where bucket b's keys go, or the dump slot (past every gathered key) for a bucket without a rank.
    std::uint32_t* cursor = sized(lvl.cursor, nb);
    std::uint32_t first = 0;
    std::size_t j = 0;
    std::size_t gathered = 0;
    for (std::size_t b = 0; b < nb; ++b) {
        const std::uint32_t count = counts[b];
        counts[b] = first;
        cursor[b] = std::numeric_limits<std::uint32_t>::max();
        const std::size_t end = static_cast<std::size_t>(first) + count;
        if (j < m && ranks[j] < end) {
            if (bucket.shift == 0) {
                // One key value per bucket: the rank's key is the bucket's.
                const std::uint32_t key = bucket.low + static_cast<std::uint32_t>(b);
                for (; j < m && ranks[j] < end; ++j) out[j] = key;
            } else {
                cursor[b] = static_cast<std::uint32_t>(gathered);
                gathered += count;
                while (j < m && ranks[j] < end) ++j;
            }
        }
        first = static_cast<std::uint32_t>(end);
    }
    counts[nb] = first;
    if (bucket.shift == 0) return;
    const auto dump = static_cast<std::uint32_t>(gathered);
    for (std::size_t b = 0; b < nb; ++b)
        if (cursor[b] == std::numeric_limits<std::uint32_t>::max()) cursor[b] = dump;
    // Gather the keys of the buckets holding a rank, bucket after bucket, without branches: the
    // keys of other buckets all land on the dump slot. A gathering bucket's cursor meets the dump
    // slot only after its last key.
    std::uint32_t* candidates = sized(lvl.candidates, gathered + 1);
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t b = ids[i];
        const std::uint32_t c = cursor[b];
        candidates[c] = keys[i];
        cursor[b] = c + (c != dump ? 1u : 0u);
    }
    // Select within each gathered bucket, with ranks relative to the bucket.
    std::size_t offset = 0;
    j = 0;
    for (std::size_t b = 0; b < nb && j < m; ++b) {
        const std::size_t begin_rank = counts[b];
        const std::size_t size = counts[b + 1] - counts[b];
        if (ranks[j] >= counts[b + 1]) continue;
        const std::size_t first_j = j;
        std::uint32_t* sub = candidates + offset;
        offset += size;
        if (size <= 16) {
            const std::size_t end_j = j + ranks_in(ranks, j, counts[b + 1]);
            if (size <= 8) {
                select_few<8>(sub, size, ranks.data() + j, end_j - j, begin_rank, out + j);
            } else {
                select_few<16>(sub, size, ranks.data() + j, end_j - j, begin_rank, out + j);
            }
            j = end_j;
            continue;
        }
        while (j < m && ranks[j] < counts[b + 1]) ++j;
        std::size_t* local = sized(lvl.ranks, j - first_j);
        for (std::size_t r = first_j; r < j; ++r) local[r - first_j] = ranks[r] - begin_rank;
        const std::span<std::uint32_t> part(sub, size);
        select_ranks(part, range_of(part), std::span<const std::size_t>(local, j - first_j), out + first_j, scratch,
                     depth + 1);
    }
}

/// select_ranks of keys that must not be reordered.
inline void select_ranks(std::span<const std::uint32_t> keys, key_range range, std::span<const std::size_t> ranks,
                         std::uint32_t* out, binning_scratch& scratch) {
    // Depth 0 only reads its keys.
    select_ranks(std::span<std::uint32_t>(const_cast<std::uint32_t*>(keys.data()), keys.size()), range, ranks, out,
                 scratch, 0);
}

/// out[i] = bin of keys[i] for c_max thresholds at most in a bucket: steps without branches.
template <int Steps>
void bin_by_table(std::span<const std::uint32_t> keys, const bucketing& bucket, const std::uint16_t* table,
                  const std::uint32_t* t, std::uint16_t* out) {
    for (std::size_t i = 0; i < keys.size(); ++i) {
        const std::uint32_t k = keys[i];
        std::uint32_t bin = table[bucket(k)];
        for (int s = 0; s < Steps; ++s) bin += t[bin] < k ? 1u : 0u;
        out[i] = static_cast<std::uint16_t>(bin);
    }
}

/// Bins a column of keys against strictly increasing threshold keys followed by k_key_sentinel
/// (threshold_keys.size() = thresholds + 1): out[i] = #{j : threshold_keys[j] < keys[i]}. A table
/// over monotone buckets of the column gives, for each bucket, the thresholds of lower buckets (all
/// below its keys); a value then steps past the few thresholds of its own bucket.
inline void bin_keys(std::span<const std::uint32_t> keys, key_range range,
                     std::span<const std::uint32_t> threshold_keys, std::uint16_t* out, binning_scratch& scratch) {
    const std::size_t n = keys.size();
    if (n == 0) return;
    const std::size_t m = threshold_keys.size() - 1;
    if (m == 0) {
        std::fill(out, out + n, std::uint16_t{0});
        return;
    }
    // About 8 buckets a threshold, and not many more buckets than values.
    const int bits =
        std::clamp(std::min(static_cast<int>(std::bit_width(m)) + 3, static_cast<int>(std::bit_width(n))), 4, 16);
    const bucketing bucket(range, bits);
    std::uint16_t* table = sized(scratch.table, bucket.n_buckets);
    const std::uint32_t* t = threshold_keys.data();
    // table[b] = #{j : bucket(t_j) < b}; most = the most thresholds sharing a bucket.
    std::size_t most = 0;
    std::size_t b = 0;
    std::size_t run = 0;
    std::size_t previous = std::numeric_limits<std::size_t>::max();
    for (std::size_t j = 0; j < m; ++j) {
        const std::size_t bt = std::min(bucket(t[j]), bucket.n_buckets - 1);
        for (; b <= bt; ++b) table[b] = static_cast<std::uint16_t>(j);
        run = bt == previous ? run + 1 : 1;
        previous = bt;
        most = std::max(most, run);
    }
    for (; b < bucket.n_buckets; ++b) table[b] = static_cast<std::uint16_t>(m);
    switch (most) {
    case 0:
        bin_by_table<0>(keys, bucket, table, t, out);
        return;
    case 1:
        bin_by_table<1>(keys, bucket, table, t, out);
        return;
    case 2:
        bin_by_table<2>(keys, bucket, table, t, out);
        return;
    case 3:
        bin_by_table<3>(keys, bucket, table, t, out);
        return;
    case 4:
        bin_by_table<4>(keys, bucket, table, t, out);
        return;
    default:
        break;
    }
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t k = keys[i];
        std::size_t bin = table[bucket(k)];
        while (t[bin] < k) ++bin;
        out[i] = static_cast<std::uint16_t>(bin);
    }
}

} // namespace gbrl::detail
