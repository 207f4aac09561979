#pragma once
// What the tree-growth translation units share: launch shapes and budgets, the level's device
// arguments, and the enqueueing of the steps that oblivious and greedy growth have in common
// (binning the observations, level histograms with the sibling by subtraction, leaf sums). Every
// function here only enqueues work on the context's stream; nothing waits for the device.

#include "common.cuh"

#include <cstddef>
#include <cstdint>

namespace gbrl::cuda_detail {

inline constexpr launch_shape k_elementwise{256, 0};
inline constexpr launch_shape k_histogram{256, 0};
inline constexpr launch_shape k_scan{256, 0};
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
    int n_features;
    int n_outputs;
    int stride;     ///< 1 + D
    int bin_stride; ///< n_bins + 1: histogram rows per feature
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

/// A batch ready for growth on the device: its sizes and the split gradients the histograms read.
struct staged_batch {
    int rows;
    int n_features;
    int n_outputs;
    const float* split_gradients;
};

/// Checks the request's sizes, then enqueues: event 0; the raw gradients (and for l2 the split
/// gradients) and the feature weights; the observations (uploaded from the host batch, or gathered
/// from the rows of the cache kept on the device); event 1; their binning into c.growth's
/// thresholds, n_thresholds and bins; event 2.
staged_batch stage_batch(context_impl& c, const growth_request& q);

/// a.hist = the level's histograms: the smaller child of every node pair from its samples (the
/// root at level 0), the larger one as its parent minus its sibling.
void enqueue_level_histograms(const level_args& a, cudaStream_t stream);

/// Mean raw gradient per leaf: sums[leaf][d] and counts[leaf] over the samples (leaf = level_base
/// + node for samples still in a node, the slot stored in node_of for closed ones), then
/// values[leaf][d] as floats (0 for an empty leaf).
void enqueue_leaf_values(const float* raw, int rows, int n_outputs, const int* node_of, int level_base, int n_leaves,
                         double* sums, int* counts, float* values, cudaStream_t stream);

/// Milliseconds between two recorded events.
float elapsed(cudaEvent_t from, cudaEvent_t to);

} // namespace gbrl::cuda_detail
