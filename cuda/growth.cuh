#pragma once
// What the tree-growth translation units share: launch shapes and budgets, the level's device
// arguments, and the enqueueing of the steps that oblivious and greedy growth have in common
// (binning the observations, level histograms with the sibling by subtraction, leaf sums). Every
// function here only enqueues work on the context's stream; nothing waits for the device.

#include "common.cuh"

#include <cub/block/block_reduce.cuh>
#include <cub/block/block_scan.cuh>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace gbrl::cuda_detail {

inline constexpr launch_shape k_elementwise{256, 0};
inline constexpr launch_shape k_histogram{256, 0};
inline constexpr std::size_t k_shared_budget = 48 * 1024;
inline constexpr index_t k_rows_per_histogram_block = 4096;
/// Histogram memory above which growth stays on the host learner's path.
inline constexpr std::size_t k_max_histogram_bytes = std::size_t{2} << 30;
inline constexpr int k_max_stride = 17; ///< device growth handles D <= 16

/// One level of growth as the kernels see it. Nodes of a level are numbered 0 .. 2^level - 1 (the
/// children of node p are 2p and 2p + 1); node_of[i] is sample i's node, or -1 - (its leaf's heap
/// slot) once a greedy node has closed as a leaf (such samples are in no histogram).
struct level_args {
    const std::uint16_t* bins; ///< F x rows
    const float* gradients;    ///< rows x D (split gradients)
    const int* node_of;        ///< rows
    const int* counts;         ///< samples per node of this level
    int rows;
    int n_features; ///< numeric, then categorical
    int n_numeric;
    int n_outputs;
    int stride;     ///< 1 + D
    int bin_stride; ///< histogram rows per feature: the most bins of any feature
    int level;
    double* hist; ///< this level: 2^level nodes x F x bin_stride x stride
    const double* parent_hist;
    const int* stopped; ///< where set and non-zero, the level's kernels do nothing (oblivious: no split left)
};

__device__ inline bool level_stopped(const level_args& a) { return a.stopped != nullptr && *a.stopped != 0; }

/// n |mean|^2 of one side's [count, sums...].
__device__ inline double squared_mean_mass(const double* side, int n_outputs) {
    const double count = side[0];
    if (count <= 0) return 0;
    double squared = 0;
    for (int d = 0; d < n_outputs; ++d) squared += side[1 + d] * side[1 + d];
    return squared / count;
}

// --- the split scans' block steps (every thread of a 256-thread block calls them: they synchronise) ---

inline constexpr int k_scan_threads = 256;
inline constexpr launch_shape k_scan{k_scan_threads, 0};
using block_scan = cub::BlockScan<double, k_scan_threads>;
using block_reduce = cub::BlockReduce<double, k_scan_threads>;
using block_index_scan = cub::BlockScan<int, k_scan_threads>;

/// total[s] = the sum over bins [0, n_bins) of histogram rows h (stride values a row), and carry[s]
/// = 0, for every s: a node's [count, sums...] from one feature's rows, and the scan's start.
__device__ inline void block_totals(const double* h, int n_bins, int stride, block_reduce::TempStorage& storage,
                                    double* total, double* carry) {
    for (int s = 0; s < stride; ++s) {
        double part = 0;
        for (int b = static_cast<int>(threadIdx.x); b < n_bins; b += k_scan_threads) part += h[b * stride + s];
        const double sum = block_reduce(storage).Sum(part);
        if (threadIdx.x == 0) {
            total[s] = sum;
            carry[s] = 0;
        }
        __syncthreads();
    }
}

/// Whether the CPU's scan (scan_feature) scores candidate j of histogram rows h: all but those whose
/// bin is empty, which it skips as repeats of the candidate before; candidate 0 always.
__device__ inline bool scored_candidate(const double* h, int j, int n_candidates, int stride) {
    return j < n_candidates && (j == 0 || h[j * stride] != 0.0);
}

/// left = the [count, sums...] of bins [0, j] of rows h (j = this thread's candidate of the chunk),
/// from carry, the sums of the chunks before, which it then advances by this chunk. A bin that is
/// not scored adds nothing, not even the residue a histogram made by subtraction can leave in it,
/// as in the CPU's scan. Its own left side is then the one before it up to the scan's rounding, so
/// the callers score only the scored candidates (its counts are exact and may be used).
__device__ inline void block_left_sides(const double* h, int j, int n_candidates, int stride,
                                        block_scan::TempStorage& storage, double* carry, double* left) {
    const bool scored = scored_candidate(h, j, n_candidates, stride);
    for (int s = 0; s < stride; ++s) {
        const double v = scored ? h[j * stride + s] : 0.0;
        double prefix = 0;
        double chunk_total = 0;
        block_scan(storage).InclusiveSum(v, prefix, chunk_total);
        __syncthreads();
        left[s] = carry[s] + prefix;
        __syncthreads();
        if (threadIdx.x == 0) carry[s] += chunk_total;
    }
}

/// The sides of categorical candidate b of histogram rows h, one-vs-rest as the CPU's scan forms
/// them: right = bin b's row, left = total - right.
__device__ inline void one_vs_rest_sides(const double* h, int b, const double* total, int stride, double* left,
                                         double* right) {
    for (int s = 0; s < stride; ++s) {
        right[s] = h[b * stride + s];
        left[s] = total[s] - right[s];
    }
}

/// The categorical candidates of histogram rows h (bins 0 .. n_candidates) that split the node the
/// same way, as the CPU's mirrored_candidates finds them: (lower, upper) where bin 0 is empty and
/// exactly two candidate bins hold samples, else (-1, -1). The upper one is scored with the lower
/// one's sides, so that the two tie exactly. Every thread of the block calls it and gets the pair.
__device__ inline int2 block_mirrored_pair(const double* h, int n_candidates, int stride,
                                           block_reduce::TempStorage& storage) {
    __shared__ int2 pair;
    double held = 0;
    double lowest = INFINITY;
    double highest = -INFINITY;
    for (int b = 1 + static_cast<int>(threadIdx.x); b <= n_candidates; b += k_scan_threads)
        if (h[b * stride] != 0.0) {
            held += 1;
            lowest = fmin(lowest, static_cast<double>(b));
            highest = fmax(highest, static_cast<double>(b));
        }
    const double n_held = block_reduce(storage).Sum(held);
    __syncthreads();
    const double low = block_reduce(storage).Reduce(lowest, ::cuda::minimum<>{});
    __syncthreads();
    const double high = block_reduce(storage).Reduce(highest, ::cuda::maximum<>{});
    if (threadIdx.x == 0)
        pair = n_candidates >= 2 && h[0] == 0.0 && n_held == 2.0
                   ? make_int2(static_cast<int>(low), static_cast<int>(high))
                   : make_int2(-1, -1);
    __syncthreads();
    return pair;
}

/// The criterion's score of a split from its sides: n_L |mu_L|^2 + n_R |mu_R|^2 (l2), its square root
/// (cosine).
__device__ inline double criterion_score(const double* left, const double* right, int n_outputs, bool cosine) {
    const double score = squared_mean_mass(left, n_outputs) + squared_mean_mass(right, n_outputs);
    return cosine ? sqrt(score) : score;
}

/// The block's best (value, candidate) from each thread's best (candidate -1: none), the lower
/// candidate winning ties, in thread 0's out_value and out_candidate; shared_values and
/// shared_candidates hold k_scan_threads entries.
__device__ inline void block_best(double value, int candidate, double* shared_values, int* shared_candidates,
                                  double* out_value, int* out_candidate) {
    shared_values[threadIdx.x] = value;
    shared_candidates[threadIdx.x] = candidate;
    __syncthreads();
    if (threadIdx.x != 0) return;
    double top = -INFINITY;
    int top_j = -1;
    for (int t = 0; t < k_scan_threads; ++t)
        if (shared_candidates[t] >= 0 &&
            (shared_values[t] > top || (shared_values[t] == top && shared_candidates[t] < top_j))) {
            top = shared_values[t];
            top_j = shared_candidates[t];
        }
    *out_value = top;
    *out_candidate = top_j;
}

/// A batch ready for growth on the device: its sizes and the split gradients the histograms read.
/// c.growth.n_thresholds holds each feature's candidates (numeric: thresholds, candidates j = 0 ..
/// n - 1, "bin > j goes right"; categorical: categories, candidates b = 1 .. n, "bin == b goes right").
struct staged_batch {
    int rows;
    int n_features; ///< numeric, then categorical
    int n_numeric;
    int n_outputs;
    int bin_stride; ///< the most bins of any feature: max(n_bins, most categories) + 1
    const float* split_gradients;
};

/// Feature f's candidates [first, last) in its histogram rows (see staged_batch).
struct candidate_range {
    int first;
    int last;
};
__device__ inline candidate_range candidates_of(const level_args& a, const int* n_thresholds, int f) {
    return f < a.n_numeric ? candidate_range{0, n_thresholds[f]} : candidate_range{1, n_thresholds[f] + 1};
}

/// Whether sample bin `bin` goes right at candidate `candidate` of feature f.
__device__ inline bool goes_right(const level_args& a, int f, int bin, int candidate) {
    return f < a.n_numeric ? bin > candidate : bin == candidate;
}

/// The threshold bits of a chosen split (a categorical one's category is set by the host).
__device__ inline int threshold_bits_of(const level_args& a, const float* thresholds, int n_bins, int f,
                                        int candidate) {
    return f < a.n_numeric ? __float_as_int(thresholds[static_cast<std::size_t>(f) * n_bins + candidate]) : 0;
}

/// Checks the request's sizes, then enqueues: event 0; the numeric observations (uploaded from the
/// host batch, or gathered from the rows of the cache kept on the device); event 1; their binning
/// into c.growth's thresholds, n_thresholds and bins, and the categorical bins and candidate counts
/// after them; event 2; the raw gradients (and for l2 the split gradients) and the feature weights.
staged_batch stage_batch(context_impl& c, const growth_request& q);

/// a.hist = the level's histograms: the smaller child of every node pair from its samples (the
/// root at level 0), the larger one as its parent minus its sibling.
void enqueue_level_histograms(const level_args& a, cudaStream_t stream);

/// Device memory of one tree's growth, made ready on the stream: the histograms of two levels (as
/// many nodes as the deepest level with histograms has), node_of all 0 (every sample at the root),
/// the node counts of two levels (2^depth each; the root's is rows), and the record (record_words
/// ints of c.growth.state, which also receives the leaves' sample counts) all 0.
struct tree_buffers {
    double* hist[2];
    int* counts[2];
};
tree_buffers prepare_tree_buffers(context_impl& c, const staged_batch& batch, int depth, std::size_t record_words);

/// The level's arguments that do not change from level to level (the rest is set per level).
level_args level_arguments(const growth_scratch& s, const staged_batch& batch);

/// The grown tree's condition for feature f at candidate `candidate` with the device's threshold bits
/// (a categorical feature's: the candidate's category).
split_condition condition_from_device(const growth_request& q, int f, int candidate, int threshold_bits);

/// The arguments of one level: its node counts and histograms (the parent level's in the other buffer).
inline level_args arguments_at(level_args a, const tree_buffers& buffers, int level) {
    a.counts = buffers.counts[level % 2];
    a.level = level;
    a.hist = buffers.hist[level % 2];
    a.parent_hist = buffers.hist[(level + 1) % 2];
    return a;
}

/// Zeroes the next level's node counts; returns them and the partition kernel's shared bytes (its
/// counts in shared memory while there are at most 4,096 children).
struct next_level {
    int* counts;
    std::size_t partition_shared_bytes;
};
inline next_level clear_next_level(const tree_buffers& buffers, int level, cudaStream_t stream) {
    const std::size_t children = std::size_t{2} << level;
    int* counts = buffers.counts[(level + 1) % 2];
    GBRL_CUDA_CHECK(cudaMemsetAsync(counts, 0, children * sizeof(int), stream));
    return {counts, children <= 4096 ? children * sizeof(int) : 0};
}

/// Enqueues event 3, the copy of the tree's record (words ints of c.growth.state) back and event 4,
/// waits for the device, and keeps the stages' times in c.timing.
std::vector<int> download_record(context_impl& c, std::size_t words);

/// Mean raw gradient per leaf: sums[leaf][d] and counts[leaf] over the samples (leaf = level_base
/// + node for samples still in a node, the slot stored in node_of for closed ones), then
/// values[leaf][d] as floats (0 for an empty leaf).
void enqueue_leaf_values(const float* raw, int rows, int n_outputs, const int* node_of, int level_base, int n_leaves,
                         double* sums, int* counts, float* values, cudaStream_t stream);

/// Milliseconds between two recorded events.
float elapsed(cudaEvent_t from, cudaEvent_t to);

} // namespace gbrl::cuda_detail
