// gbrl::cuda: tree growth on the device.
//
// Oblivious trees on numeric features are grown wholly on the device: the batch is transposed to
// feature-major columns, thresholds are computed as the CPU computes them (quantile: each column
// sorted, then v[floor(k n / (n_bins + 1))]; uniform: min + k (max - min) / n_bins in double,
// rounded to float; duplicates removed), the bins are lower bounds in the thresholds, and every
// level runs five kernels with no host round trip: the histograms of the smaller child of each
// node pair (shared-memory float sums per block, flushed once per block to double sums), the
// larger child by subtraction from its parent, the split scan (prefix sums over bins in double,
// scores of every candidate summed over the level's non-empty nodes in node order), the
// best-split reduction (ties to the lower feature, then the lower candidate), and the partition.
// A level that finds no candidate sets a flag that turns the later launches into no-ops. The
// leaves are the mean raw gradients; the tree comes back in one transfer.
//
// The host-learner path (greedy trees, categorical features) builds each histogram here from the
// bins bound for the tree.

#include "common.cuh"

#include <cub/block/block_reduce.cuh>
#include <cub/block/block_scan.cuh>
#include <cub/device/device_segmented_radix_sort.cuh>

#include <cstring>

namespace gbrl::cuda_detail {

namespace {

constexpr launch_shape k_elementwise{256, 0};
constexpr launch_shape k_histogram{256, 0};
constexpr launch_shape k_scan{256, 0};
constexpr launch_shape k_select{256, 0};
constexpr launch_shape k_transpose{32 * 8, 0};
constexpr std::size_t k_shared_budget = 48 * 1024;
constexpr index_t k_rows_per_histogram_block = 4096;
/// Histogram memory above which oblivious growth stays on the host learner's path.
constexpr std::size_t k_max_histogram_bytes = std::size_t{2} << 30;

// --- binning -------------------------------------------------------------------------------------

/// columns[f][i] = numeric[i][f], through 32 x 32 shared tiles.
__global__ void transpose_kernel(const float* numeric, int rows, int n_features, float* columns) {
    __shared__ float tile[32][33];
    const int i0 = static_cast<int>(blockIdx.x) * 32;
    const int f0 = static_cast<int>(blockIdx.y) * 32;
    const int tx = static_cast<int>(threadIdx.x % 32);
    const int ty = static_cast<int>(threadIdx.x / 32);
    for (int r = ty; r < 32; r += 8) {
        const int i = i0 + r;
        const int f = f0 + tx;
        if (i < rows && f < n_features) tile[r][tx] = numeric[static_cast<std::size_t>(i) * n_features + f];
    }
    __syncthreads();
    for (int r = ty; r < 32; r += 8) {
        const int f = f0 + r;
        const int i = i0 + tx;
        if (i < rows && f < n_features) columns[static_cast<std::size_t>(f) * rows + i] = tile[tx][r];
    }
}

__global__ void segment_offsets_kernel(int n_segments, int length, int* offsets) {
    const int k = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    if (k <= n_segments) offsets[k] = k * length;
}

/// Candidate c (0 .. n_bins - 1) of feature f, as the CPU generators compute it.
struct candidate_value {
    bool uniform;
    const float* sorted; // quantile: the sorted column
    unsigned long long n;
    unsigned long long parts;
    double low;
    double width;
    __device__ float operator()(int c) const {
        if (uniform) return __double2float_rn(__dadd_rn(low, __dmul_rn(static_cast<double>(c), width)));
        const unsigned long long k = static_cast<unsigned long long>(c) + 1;
        const unsigned long long index = min(n - 1, k * n / parts);
        return sorted[index];
    }
};

/// One block per feature: the feature's thresholds, duplicates removed, and their count.
__global__ void select_thresholds_kernel(const float* columns, const float* sorted, int rows, int n_bins, bool uniform,
                                         float* thresholds, int* n_thresholds) {
    using reduce = cub::BlockReduce<float, 256>;
    using scan = cub::BlockScan<int, 256>;
    __shared__ typename reduce::TempStorage reduce_storage;
    __shared__ typename scan::TempStorage scan_storage;
    __shared__ double low_high[2];
    const int f = static_cast<int>(blockIdx.x);
    const float* column = columns + static_cast<std::size_t>(f) * rows;
    if (uniform) {
        float low = INFINITY;
        float high = -INFINITY;
        for (int i = static_cast<int>(threadIdx.x); i < rows; i += 256) {
            low = fminf(low, column[i]);
            high = fmaxf(high, column[i]);
        }
        const float block_low = reduce(reduce_storage).Reduce(low, [](float a, float b) { return fminf(a, b); });
        __syncthreads();
        const float block_high = reduce(reduce_storage).Reduce(high, [](float a, float b) { return fmaxf(a, b); });
        if (threadIdx.x == 0) {
            low_high[0] = block_low;
            low_high[1] = block_high;
        }
        __syncthreads();
    }
    candidate_value value{uniform,
                          sorted + static_cast<std::size_t>(f) * rows,
                          static_cast<unsigned long long>(rows),
                          static_cast<unsigned long long>(n_bins) + 1,
                          uniform ? low_high[0] : 0.0,
                          uniform ? __ddiv_rn(__dsub_rn(low_high[1], low_high[0]), static_cast<double>(n_bins)) : 0.0};
    float* out = thresholds + static_cast<std::size_t>(f) * n_bins;
    int written = 0;
    for (int chunk = 0; chunk < n_bins; chunk += 256) {
        const int c = chunk + static_cast<int>(threadIdx.x);
        float v = 0;
        int keep = 0;
        if (c < n_bins) {
            v = value(c);
            keep = c == 0 || v > value(c - 1) ? 1 : 0; // candidates never decrease in c
        }
        int position = 0;
        int total = 0;
        scan(scan_storage).ExclusiveSum(keep, position, total);
        __syncthreads();
        if (keep) out[written + position] = v;
        written += total;
    }
    if (threadIdx.x == 0) n_thresholds[f] = written;
}

/// bins[f][i] = number of thresholds of f below x (std::lower_bound's index).
__global__ void bin_kernel(const float* columns, int rows, int n_bins, const float* thresholds, const int* n_thresholds,
                           std::uint16_t* bins) {
    const int i = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    const int f = static_cast<int>(blockIdx.y);
    if (i >= rows) return;
    const float x = columns[static_cast<std::size_t>(f) * rows + i];
    const float* t = thresholds + static_cast<std::size_t>(f) * n_bins;
    int low = 0;
    int high = n_thresholds[f];
    while (low < high) {
        const int middle = (low + high) / 2;
        if (t[middle] < x)
            low = middle + 1;
        else
            high = middle;
    }
    bins[static_cast<std::size_t>(f) * rows + i] = static_cast<std::uint16_t>(low);
}

// --- oblivious levels ------------------------------------------------------------------------------

/// The device's record of the tree being grown (one int32 array, floats stored as bits).
struct tree_record {
    int* words;
    int max_depth;
    int n_outputs;
    __device__ int& stopped() const { return words[0]; }
    __device__ int& n_levels() const { return words[1]; }
    __device__ int& feature(int level) const { return words[2 + 2 * level]; }
    __device__ int& bin(int level) const { return words[3 + 2 * level]; }
    __device__ int& threshold_bits(int level) const { return words[2 + 2 * max_depth + level]; }
    __device__ int& leaf_bits(int k) const { return words[2 + 3 * max_depth + k]; }
};
std::size_t record_words(int max_depth, index_t n_outputs) {
    return 2 + 3 * static_cast<std::size_t>(max_depth) + (std::size_t{1} << max_depth) * n_outputs;
}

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
    tree_record record;
};

__device__ inline int smaller_bit(const int* counts, int parent) {
    return counts[2 * parent] <= counts[2 * parent + 1] ? 0 : 1;
}

/// Histograms of the smaller child of every node pair (the root at level 0). Block (feature group,
/// sample chunk, slot group); Shared: float sums in shared memory, flushed once as double atomics.
template <bool Shared>
__global__ void level_histogram_kernel(level_args a, int features_per_block, int slots_per_block, int rows_per_block) {
    if (a.record.stopped()) return;
    extern __shared__ float sums[];
    const int f0 = static_cast<int>(blockIdx.x) * features_per_block;
    const int n_f = min(features_per_block, a.n_features - f0);
    const int slot0 = static_cast<int>(blockIdx.z) * slots_per_block;
    const int per_feature = a.bin_stride * a.stride;
    const int per_slot = n_f * per_feature;
    if constexpr (Shared) {
        for (int k = static_cast<int>(threadIdx.x); k < slots_per_block * per_slot; k += blockDim.x) sums[k] = 0;
        __syncthreads();
    }
    const int per_node = a.n_features * per_feature;
    const int begin = static_cast<int>(blockIdx.y) * rows_per_block;
    const int end = min(a.rows, begin + rows_per_block);
    for (int i = begin + static_cast<int>(threadIdx.x); i < end; i += blockDim.x) {
        int slot = 0;
        int node = 0;
        if (a.level > 0) {
            node = a.node_of[i];
            slot = node >> 1;
            if ((node & 1) != smaller_bit(a.counts, slot)) continue;
        }
        if (slot < slot0 || slot >= slot0 + slots_per_block) continue;
        const float* g = a.gradients + static_cast<std::size_t>(i) * a.n_outputs;
        for (int f = 0; f < n_f; ++f) {
            const int b = a.bins[static_cast<std::size_t>(f0 + f) * a.rows + i];
            if constexpr (Shared) {
                float* row = sums + (slot - slot0) * per_slot + f * per_feature + b * a.stride;
                atomicAdd(row, 1.0f);
                for (int d = 0; d < a.n_outputs; ++d) atomicAdd(row + 1 + d, g[d]);
            } else {
                double* row =
                    a.hist + static_cast<std::size_t>(node) * per_node + (f0 + f) * per_feature + b * a.stride;
                atomicAdd(row, 1.0);
                for (int d = 0; d < a.n_outputs; ++d) atomicAdd(row + 1 + d, static_cast<double>(g[d]));
            }
        }
    }
    if constexpr (Shared) {
        __syncthreads();
        for (int k = static_cast<int>(threadIdx.x); k < slots_per_block * per_slot; k += blockDim.x) {
            const float v = sums[k];
            if (v == 0.0f) continue;
            const int slot = slot0 + k / per_slot;
            const int r = k % per_slot;
            const int node = a.level == 0 ? 0 : 2 * slot + smaller_bit(a.counts, slot);
            atomicAdd(a.hist + static_cast<std::size_t>(node) * per_node + static_cast<std::size_t>(f0) * per_feature +
                          r,
                      static_cast<double>(v));
        }
    }
}

/// The larger child of every pair: its parent's histogram minus its sibling's.
__global__ void sibling_kernel(level_args a, int n_parents) {
    if (a.record.stopped()) return;
    const std::size_t per_node = static_cast<std::size_t>(a.n_features) * a.bin_stride * a.stride;
    const std::size_t e = static_cast<std::size_t>(blockIdx.x) * blockDim.x + threadIdx.x;
    if (e >= per_node * n_parents) return;
    const int parent = static_cast<int>(e / per_node);
    const std::size_t r = e % per_node;
    const int small = 2 * parent + smaller_bit(a.counts, parent);
    const int large = 4 * parent + 1 - small;
    a.hist[large * per_node + r] = a.parent_hist[parent * per_node + r] - a.hist[small * per_node + r];
}

__device__ inline double squared_mean_mass(const double* side, int n_outputs) {
    const double count = side[0];
    if (count <= 0) return 0;
    double squared = 0;
    for (int d = 0; d < n_outputs; ++d) squared += side[1 + d] * side[1 + d];
    return squared / count;
}

constexpr int k_max_stride = 17; ///< device growth handles D <= 16

/// One block per feature: every candidate's level score (summed over non-empty nodes in node
/// order), validity and usefulness, then the feature's best candidate.
__global__ void level_scan_kernel(level_args a, const int* n_thresholds, const double* weights, int criterion,
                                  double min_side, double* score_acc, unsigned char* flags, double* best_score,
                                  int* best_bin) {
    if (a.record.stopped()) return;
    using scan = cub::BlockScan<double, 256>;
    using reduce = cub::BlockReduce<double, 256>;
    __shared__ typename scan::TempStorage scan_storage;
    __shared__ typename reduce::TempStorage reduce_storage;
    __shared__ double total[k_max_stride];
    __shared__ double carry[k_max_stride];
    __shared__ double best_scores[256];
    __shared__ int best_bins[256];
    const int f = static_cast<int>(blockIdx.x);
    const int n_candidates = n_thresholds[f]; // bins - 1
    const int n_bins = n_candidates + 1;
    const int per_feature = a.bin_stride * a.stride;
    const std::size_t per_node = static_cast<std::size_t>(a.n_features) * per_feature;
    double* acc = score_acc + static_cast<std::size_t>(f) * a.bin_stride;
    unsigned char* flag = flags + static_cast<std::size_t>(f) * a.bin_stride; // bit 0 invalid, bit 1 useful
    for (int j = static_cast<int>(threadIdx.x); j < n_candidates; j += 256) {
        acc[j] = 0;
        flag[j] = 0;
    }
    const double weight = weights[f];
    const int n_nodes = 1 << a.level;
    for (int node = 0; node < n_nodes; ++node) {
        if (a.counts[node] == 0) continue;
        const double* h = a.hist + node * per_node + static_cast<std::size_t>(f) * per_feature;
        for (int s = 0; s < a.stride; ++s) {
            double part = 0;
            for (int b = static_cast<int>(threadIdx.x); b < n_bins; b += 256) part += h[b * a.stride + s];
            const double sum = reduce(reduce_storage).Sum(part);
            if (threadIdx.x == 0) {
                total[s] = sum;
                carry[s] = 0;
            }
            __syncthreads();
        }
        for (int chunk = 0; chunk < n_candidates; chunk += 256) {
            const int j = chunk + static_cast<int>(threadIdx.x);
            double left[k_max_stride];
            for (int s = 0; s < a.stride; ++s) {
                const double v = j < n_candidates ? h[j * a.stride + s] : 0.0;
                double prefix = 0;
                double chunk_total = 0;
                scan(scan_storage).InclusiveSum(v, prefix, chunk_total);
                __syncthreads();
                left[s] = carry[s] + prefix;
                __syncthreads();
                if (threadIdx.x == 0) carry[s] += chunk_total;
            }
            if (j < n_candidates) {
                double right[k_max_stride];
                for (int s = 0; s < a.stride; ++s) right[s] = total[s] - left[s];
                double score = squared_mean_mass(left, a.n_outputs) + squared_mean_mass(right, a.n_outputs);
                if (criterion == static_cast<int>(criterion_kind::cosine)) score = sqrt(score);
                acc[j] += weight * score;
                unsigned char bits = flag[j];
                if (left[0] < min_side || right[0] < min_side) bits |= 1;
                if (left[0] > 0 && right[0] > 0) bits |= 2;
                flag[j] = bits;
            }
            __syncthreads();
        }
    }
    double best = -INFINITY;
    int best_j = -1;
    for (int j = static_cast<int>(threadIdx.x); j < n_candidates; j += 256)
        if (flag[j] == 2 && acc[j] > best) {
            best = acc[j];
            best_j = j;
        }
    best_scores[threadIdx.x] = best;
    best_bins[threadIdx.x] = best_j;
    __syncthreads();
    if (threadIdx.x == 0) {
        // Serial in candidate order over the threads' bests: the lowest candidate wins ties.
        double top = -INFINITY;
        int top_j = -1;
        for (int t = 0; t < 256; ++t)
            if (best_bins[t] >= 0 && (best_scores[t] > top || (best_scores[t] == top && best_bins[t] < top_j))) {
                top = best_scores[t];
                top_j = best_bins[t];
            }
        best_score[f] = top;
        best_bin[f] = top_j;
    }
}

/// The level's split: the best feature (ties to the lower one); stops growth when none is left.
__global__ void choose_split_kernel(tree_record record, int level, int n_features, const double* best_score,
                                    const int* best_bin, const float* thresholds, int n_bins) {
    if (record.stopped() || threadIdx.x != 0) return;
    double top = -INFINITY;
    int top_f = -1;
    for (int f = 0; f < n_features; ++f)
        if (best_bin[f] >= 0 && best_score[f] > top) {
            top = best_score[f];
            top_f = f;
        }
    if (top_f < 0) {
        record.stopped() = 1;
        return;
    }
    record.feature(level) = top_f;
    record.bin(level) = best_bin[top_f];
    record.threshold_bits(level) =
        __float_as_int(thresholds[static_cast<std::size_t>(top_f) * n_bins + best_bin[top_f]]);
    record.n_levels() = level + 1;
}

/// node_of[i] = 2 node_of[i] + (bin > chosen bin); counts of the next level's nodes.
__global__ void partition_kernel(level_args a, int* next_counts) {
    if (a.record.stopped()) return;
    extern __shared__ int local_counts[];
    const int n_children = 2 << a.level;
    const bool shared = n_children <= 4096;
    if (shared) {
        for (int k = static_cast<int>(threadIdx.x); k < n_children; k += blockDim.x) local_counts[k] = 0;
        __syncthreads();
    }
    const int f = a.record.feature(a.level);
    const int j = a.record.bin(a.level);
    const int i = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    int* node_of = const_cast<int*>(a.node_of);
    if (i < a.rows) {
        const int child = 2 * node_of[i] + (a.bins[static_cast<std::size_t>(f) * a.rows + i] > j ? 1 : 0);
        node_of[i] = child;
        atomicAdd(shared ? local_counts + child : next_counts + child, 1);
    }
    if (shared) {
        __syncthreads();
        for (int k = static_cast<int>(threadIdx.x); k < n_children; k += blockDim.x)
            if (local_counts[k] > 0) atomicAdd(next_counts + k, local_counts[k]);
    }
}

/// Sums of raw gradients and counts per leaf.
__global__ void leaf_sums_kernel(const float* raw, int raw_stride, const int* node_of, int rows, int n_outputs,
                                 int n_leaves, double* sums, int* counts, tree_record record) {
    extern __shared__ float local[]; // n_leaves x (1 + D)
    const bool shared = static_cast<std::size_t>(n_leaves) * (1 + n_outputs) * sizeof(float) <= k_shared_budget;
    const int per = 1 + n_outputs;
    if (shared) {
        for (int k = static_cast<int>(threadIdx.x); k < n_leaves * per; k += blockDim.x) local[k] = 0;
        __syncthreads();
    }
    const int i = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    if (i < rows) {
        // node_of holds the decisions of the levels actually grown.
        const int leaf = node_of[i];
        const float* g = raw + static_cast<std::size_t>(i) * raw_stride;
        if (shared) {
            atomicAdd(local + leaf * per, 1.0f);
            for (int d = 0; d < n_outputs; ++d) atomicAdd(local + leaf * per + 1 + d, g[d]);
        } else {
            atomicAdd(counts + leaf, 1);
            for (int d = 0; d < n_outputs; ++d) atomicAdd(sums + leaf * n_outputs + d, static_cast<double>(g[d]));
        }
    }
    if (shared) {
        __syncthreads();
        for (int k = static_cast<int>(threadIdx.x); k < n_leaves * per; k += blockDim.x) {
            const float v = local[k];
            if (v == 0.0f) continue;
            const int leaf = k / per;
            const int s = k % per;
            if (s == 0)
                atomicAdd(counts + leaf, static_cast<int>(v));
            else
                atomicAdd(sums + leaf * n_outputs + s - 1, static_cast<double>(v));
        }
    }
    (void)record;
}

__global__ void leaf_values_kernel(const double* sums, const int* counts, int n_outputs, tree_record record) {
    const int n_leaves = 1 << record.n_levels();
    const int k = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    if (k >= n_leaves * n_outputs) return;
    const int leaf = k / n_outputs;
    const double scale = counts[leaf] == 0 ? 0.0 : 1.0 / static_cast<double>(counts[leaf]);
    record.leaf_bits(k) = __float_as_int(__double2float_rn(sums[k] * scale));
}

// --- histograms for the host learner ---------------------------------------------------------------

/// out (total_bins x stride doubles) += histogram of the samples; block (feature, sample chunk).
template <bool Shared>
__global__ void sample_histogram_kernel(const std::uint16_t* bins, int rows, const int* bin_offset, const float* g,
                                        int n_outputs, const int* samples, int n_samples, int per_block, double* out) {
    extern __shared__ float sums[];
    const int f = static_cast<int>(blockIdx.x);
    const int stride = 1 + n_outputs;
    const int first_bin = bin_offset[f];
    const int n_bins = bin_offset[f + 1] - first_bin;
    if constexpr (Shared) {
        for (int k = static_cast<int>(threadIdx.x); k < n_bins * stride; k += blockDim.x) sums[k] = 0;
        __syncthreads();
    }
    const int begin = static_cast<int>(blockIdx.y) * per_block;
    const int end = min(n_samples, begin + per_block);
    for (int k = begin + static_cast<int>(threadIdx.x); k < end; k += blockDim.x) {
        const int i = samples[k];
        const int b = bins[static_cast<std::size_t>(f) * rows + i];
        const float* gi = g + static_cast<std::size_t>(i) * n_outputs;
        if constexpr (Shared) {
            atomicAdd(sums + b * stride, 1.0f);
            for (int d = 0; d < n_outputs; ++d) atomicAdd(sums + b * stride + 1 + d, gi[d]);
        } else {
            double* row = out + static_cast<std::size_t>(first_bin + b) * stride;
            atomicAdd(row, 1.0);
            for (int d = 0; d < n_outputs; ++d) atomicAdd(row + 1 + d, static_cast<double>(gi[d]));
        }
    }
    if constexpr (Shared) {
        __syncthreads();
        for (int k = static_cast<int>(threadIdx.x); k < n_bins * stride; k += blockDim.x)
            if (sums[k] != 0.0f)
                atomicAdd(out + static_cast<std::size_t>(first_bin) * stride + k, static_cast<double>(sums[k]));
    }
}

float elapsed(cudaEvent_t from, cudaEvent_t to) {
    float ms = 0;
    GBRL_CUDA_CHECK(cudaEventElapsedTime(&ms, from, to));
    return ms;
}

void upload_and_bin(context_impl& c, const float* numeric, index_t numeric_stride, int rows, int F,
                    generator_kind generator, int n_bins) {
    growth_scratch& s = c.growth;
    cudaStream_t stream = c.stream;
    s.numeric.reserve(static_cast<std::size_t>(rows) * F);
    upload_rows(s.numeric.data(), numeric, rows, F, numeric_stride == 0 ? F : numeric_stride, stream);
    GBRL_CUDA_CHECK(cudaEventRecord(c.events[1], stream));
    const std::size_t cells = static_cast<std::size_t>(rows) * F;
    s.columns.reserve(cells);
    GBRL_CUDA_LAUNCH(transpose_kernel, dim3(blocks_for(rows, 32), blocks_for(F, 32)), k_transpose, 0, stream,
                     s.numeric.data(), rows, F, s.columns.data());
    const float* sorted = s.columns.data();
    if (generator == generator_kind::quantile) {
        s.sorted.reserve(cells);
        s.samples.reserve(static_cast<std::size_t>(F) + 1);
        GBRL_CUDA_LAUNCH(segment_offsets_kernel, dim3(blocks_for(F + 1, 256)), k_elementwise, 0, stream, F, rows,
                         s.samples.data());
        std::size_t temp_bytes = 0;
        GBRL_CUDA_CHECK(cub::DeviceSegmentedRadixSort::SortKeys(nullptr, temp_bytes, s.columns.data(), s.sorted.data(),
                                                                static_cast<int>(cells), F, s.samples.data(),
                                                                s.samples.data() + 1, 0, 32, stream));
        s.sort_temp.reserve(temp_bytes);
        GBRL_CUDA_CHECK(cub::DeviceSegmentedRadixSort::SortKeys(s.sort_temp.data(), temp_bytes, s.columns.data(),
                                                                s.sorted.data(), static_cast<int>(cells), F,
                                                                s.samples.data(), s.samples.data() + 1, 0, 32, stream));
        sorted = s.sorted.data();
    }
    s.thresholds.reserve(static_cast<std::size_t>(F) * n_bins);
    s.n_thresholds.reserve(static_cast<std::size_t>(F));
    GBRL_CUDA_LAUNCH(select_thresholds_kernel, dim3(F), k_select, 0, stream, s.columns.data(), sorted, rows, n_bins,
                     generator == generator_kind::uniform, s.thresholds.data(), s.n_thresholds.data());
    s.bins.reserve(cells);
    GBRL_CUDA_LAUNCH(bin_kernel, dim3(blocks_for(rows, 256), F), k_elementwise, 0, stream, s.columns.data(), rows,
                     n_bins, s.thresholds.data(), s.n_thresholds.data(), s.bins.data());
}

} // namespace

bool oblivious_fits_device(index_t n_numeric, index_t n_outputs, const tree_settings& settings) {
    const std::size_t nodes = std::size_t{1} << (settings.max_depth - 1);
    const std::size_t bytes = 2 * nodes * static_cast<std::size_t>(n_numeric) * (settings.n_bins + 1) *
                              static_cast<std::size_t>(n_outputs + 1) * sizeof(double);
    return n_outputs + 1 <= k_max_stride && bytes <= k_max_histogram_bytes;
}

oblivious_tree context::grow_oblivious(const oblivious_request& q) {
    context_impl& c = ensure_impl(impl_);
    growth_scratch& s = c.growth;
    const int rows = to_int32(q.rows, "rows");
    const int F = to_int32(q.n_numeric, "numeric features");
    const int D = to_int32(q.n_outputs, "outputs");
    const int n_bins = q.n_bins;
    const int depth = q.max_depth;
    to_int32(q.rows * std::max(F, D), "the batch size");
    detail::require<value_error>(D + 1 <= k_max_stride, "gbrl::cuda: device growth takes at most ", k_max_stride - 1,
                                 " outputs, got ", D);
    const bool cosine = q.criterion == criterion_kind::cosine;
    cudaStream_t stream = c.stream;
    GBRL_CUDA_CHECK(cudaEventRecord(c.events[0], stream));

    // Upload the gradients (cosine: the split gradients are the raw ones) and weights, then the
    // observations, which are binned.
    s.raw_gradients.reserve(static_cast<std::size_t>(rows) * D);
    upload_rows(s.raw_gradients.data(), q.raw_gradients, rows, D, q.raw_stride == 0 ? D : q.raw_stride, stream);
    const float* split = s.raw_gradients.data();
    if (!cosine) {
        s.split_gradients.reserve(static_cast<std::size_t>(rows) * D);
        upload_rows(s.split_gradients.data(), q.split_gradients, rows, D, D, stream);
        split = s.split_gradients.data();
    }
    s.weights.reserve(static_cast<std::size_t>(F));
    GBRL_CUDA_CHECK(
        cudaMemcpyAsync(s.weights.data(), q.feature_weights, F * sizeof(double), cudaMemcpyHostToDevice, stream));
    upload_and_bin(c, q.numeric, q.numeric_stride, rows, F, q.generator, n_bins);
    GBRL_CUDA_CHECK(cudaEventRecord(c.events[2], stream));

    // Levels.
    const int bin_stride = n_bins + 1;
    const int stride = D + 1;
    const std::size_t per_node = static_cast<std::size_t>(F) * bin_stride * stride;
    const std::size_t max_nodes = std::size_t{1} << (depth - 1);
    s.hist.reserve(2 * max_nodes * per_node);
    double* hist_buffers[2] = {s.hist.data(), s.hist.data() + max_nodes * per_node};
    const std::size_t words = record_words(depth, D);
    s.state.reserve(words);
    GBRL_CUDA_CHECK(cudaMemsetAsync(s.state.data(), 0, words * sizeof(int), stream));
    s.node_of.reserve(static_cast<std::size_t>(rows));
    GBRL_CUDA_CHECK(cudaMemsetAsync(s.node_of.data(), 0, static_cast<std::size_t>(rows) * sizeof(int), stream));
    const std::size_t n_leaves = std::size_t{1} << depth;
    // counts: two levels of node counts (2^depth each), then the leaf counts.
    s.counts.reserve(3 * n_leaves);
    int* counts[2] = {s.counts.data(), s.counts.data() + n_leaves};
    int* leaf_counts = s.counts.data() + 2 * n_leaves;
    GBRL_CUDA_CHECK(cudaMemcpyAsync(counts[0], &rows, sizeof(int), cudaMemcpyHostToDevice, stream));
    s.level_score.reserve(static_cast<std::size_t>(F) * bin_stride + F);
    double* score_acc = s.level_score.data();
    double* best_score = s.level_score.data() + static_cast<std::size_t>(F) * bin_stride;
    s.samples.reserve(static_cast<std::size_t>(F) + 1 + F); // (quantile offsets first)
    int* best_bin = s.samples.data() + F + 1;
    s.sort_temp.reserve(static_cast<std::size_t>(F) * bin_stride, false);
    device_buffer<unsigned char>& flags = s.sort_temp; // free after the sort
    tree_record record{s.state.data(), depth, D};

    const std::size_t feature_bytes = static_cast<std::size_t>(bin_stride) * stride * sizeof(float);
    for (int level = 0; level < depth; ++level) {
        level_args a{};
        a.bins = s.bins.data();
        a.gradients = split;
        a.node_of = s.node_of.data();
        a.counts = counts[level % 2];
        a.rows = rows;
        a.n_features = F;
        a.n_outputs = D;
        a.stride = stride;
        a.bin_stride = bin_stride;
        a.level = level;
        a.hist = hist_buffers[level % 2];
        a.parent_hist = hist_buffers[(level + 1) % 2];
        a.record = record;
        const int n_nodes = 1 << level;
        const int slots = level == 0 ? 1 : n_nodes / 2;
        GBRL_CUDA_CHECK(cudaMemsetAsync(a.hist, 0, n_nodes * per_node * sizeof(double), stream));
        // Shared memory: as many features as fit with every slot; else slot groups; else global.
        int features_per_block = 1;
        int slots_per_block = slots;
        bool shared = true;
        if (feature_bytes * slots <= k_shared_budget) {
            features_per_block = static_cast<int>(std::min<std::size_t>(F, k_shared_budget / (feature_bytes * slots)));
            // Keep enough blocks: at least 8 feature groups where there are features for them.
            features_per_block = std::max(1, std::min(features_per_block, (F + 7) / 8));
        } else if (feature_bytes <= k_shared_budget) {
            slots_per_block = static_cast<int>(k_shared_budget / feature_bytes);
        } else {
            shared = false;
        }
        const int feature_groups = (F + features_per_block - 1) / features_per_block;
        const int slot_groups = (slots + slots_per_block - 1) / slots_per_block;
        const index_t wanted = index_t{multiprocessor_count()} * 4;
        index_t chunks = std::max<index_t>(1, wanted / (feature_groups * slot_groups));
        chunks = std::min<index_t>(chunks, (rows + k_rows_per_histogram_block - 1) / k_rows_per_histogram_block);
        chunks = std::max<index_t>(chunks, 1);
        const int rows_per_block = static_cast<int>((rows + chunks - 1) / chunks);
        const dim3 grid(feature_groups, static_cast<unsigned>(chunks), slot_groups);
        if (shared)
            GBRL_CUDA_LAUNCH(level_histogram_kernel<true>, grid, k_histogram,
                             feature_bytes * features_per_block * slots_per_block, stream, a, features_per_block,
                             slots_per_block, rows_per_block);
        else
            GBRL_CUDA_LAUNCH(level_histogram_kernel<false>, grid, k_histogram, 0, stream, a, 1, slots, rows_per_block);
        if (level > 0)
            GBRL_CUDA_LAUNCH(sibling_kernel, dim3(blocks_for(static_cast<index_t>(per_node) * slots, 256)),
                             k_elementwise, 0, stream, a, slots);
        GBRL_CUDA_LAUNCH(level_scan_kernel, dim3(F), k_scan, 0, stream, a, s.n_thresholds.data(), s.weights.data(),
                         static_cast<int>(q.criterion), static_cast<double>(q.min_data_in_leaf), score_acc,
                         flags.data(), best_score, best_bin);
        GBRL_CUDA_LAUNCH(choose_split_kernel, dim3(1), launch_shape{32, 0}, 0, stream, record, level, F, best_score,
                         best_bin, s.thresholds.data(), n_bins);
        int* next = counts[(level + 1) % 2];
        GBRL_CUDA_CHECK(cudaMemsetAsync(next, 0, (std::size_t{2} << level) * sizeof(int), stream));
        const std::size_t partition_shared = (2 << level) <= 4096 ? (std::size_t{2} << level) * sizeof(int) : 0;
        GBRL_CUDA_LAUNCH(partition_kernel, dim3(blocks_for(rows, 256)), k_elementwise, partition_shared, stream, a,
                         next);
    }

    // Leaves.
    s.leaf_sums.reserve(n_leaves * D);
    GBRL_CUDA_CHECK(cudaMemsetAsync(s.leaf_sums.data(), 0, n_leaves * D * sizeof(double), stream));
    GBRL_CUDA_CHECK(cudaMemsetAsync(leaf_counts, 0, n_leaves * sizeof(int), stream));
    const std::size_t leaf_shared = n_leaves * stride * sizeof(float);
    GBRL_CUDA_LAUNCH(leaf_sums_kernel, dim3(blocks_for(rows, 256)), k_elementwise,
                     leaf_shared <= k_shared_budget ? leaf_shared : 0, stream, s.raw_gradients.data(), D,
                     s.node_of.data(), rows, D, static_cast<int>(n_leaves), s.leaf_sums.data(), leaf_counts, record);
    GBRL_CUDA_LAUNCH(leaf_values_kernel, dim3(blocks_for(static_cast<index_t>(n_leaves) * D, 256)), k_elementwise, 0,
                     stream, s.leaf_sums.data(), leaf_counts, D, record);
    GBRL_CUDA_CHECK(cudaEventRecord(c.events[3], stream));
    std::vector<int> result(words);
    GBRL_CUDA_CHECK(
        cudaMemcpyAsync(result.data(), s.state.data(), words * sizeof(int), cudaMemcpyDeviceToHost, stream));
    GBRL_CUDA_CHECK(cudaEventRecord(c.events[4], stream));
    GBRL_CUDA_CHECK(cudaStreamSynchronize(stream));
    c.timing = {elapsed(c.events[0], c.events[1]), elapsed(c.events[1], c.events[2]), elapsed(c.events[2], c.events[3]),
                elapsed(c.events[3], c.events[4])};

    oblivious_tree tree;
    const int levels = result[1];
    for (int l = 0; l < levels; ++l) {
        split_condition condition;
        condition.feature = result[2 + 2 * l];
        std::memcpy(&condition.threshold, &result[2 + 2 * depth + l], sizeof(float));
        tree.levels.push_back(condition);
    }
    const std::size_t n_values = (std::size_t{1} << levels) * D;
    tree.leaf_values.resize(n_values);
    std::memcpy(tree.leaf_values.data(), &result[2 + 3 * depth], n_values * sizeof(float));
    return tree;
}

void context::bind_batch(const binned_matrix& binned, const row_matrix& split_gradients) {
    context_impl& c = ensure_impl(impl_);
    growth_scratch& s = c.growth;
    const std::size_t cells = binned.bins.size();
    s.bins.reserve(cells);
    GBRL_CUDA_CHECK(cudaMemcpyAsync(s.bins.data(), binned.bins.data(), cells * sizeof(std::uint16_t),
                                    cudaMemcpyHostToDevice, c.stream));
    const std::size_t values = static_cast<std::size_t>(split_gradients.size());
    s.split_gradients.reserve(values);
    GBRL_CUDA_CHECK(cudaMemcpyAsync(s.split_gradients.data(), split_gradients.data(), values * sizeof(float),
                                    cudaMemcpyHostToDevice, c.stream));
    std::vector<int> offsets(binned.bin_offset.size());
    for (std::size_t k = 0; k < offsets.size(); ++k) offsets[k] = to_int32(binned.bin_offset[k], "a bin offset");
    s.n_thresholds.reserve(offsets.size());
    GBRL_CUDA_CHECK(
        cudaMemcpy(s.n_thresholds.data(), offsets.data(), offsets.size() * sizeof(int), cudaMemcpyHostToDevice));
    c.bound = &binned;
}

void context::unbind_batch() {
    if (impl_) impl_->bound = nullptr;
}

void context::build_histogram(const binned_matrix& binned, const row_matrix& split_gradients,
                              std::span<const std::int32_t> samples, histogram& out) {
    context_impl& c = ensure_impl(impl_);
    const bool was_bound = c.bound == &binned;
    if (!was_bound) bind_batch(binned, split_gradients);
    growth_scratch& s = c.growth;
    const int n_samples = to_int32(static_cast<index_t>(samples.size()), "samples");
    const int D = to_int32(split_gradients.cols(), "outputs");
    const int stride = D + 1;
    const int F = to_int32(binned.n_features(), "features");
    const std::size_t values = out.values().size();
    s.samples.reserve(samples.size());
    if (n_samples > 0)
        GBRL_CUDA_CHECK(cudaMemcpyAsync(s.samples.data(), samples.data(), samples.size() * sizeof(std::int32_t),
                                        cudaMemcpyHostToDevice, c.stream));
    s.hist.reserve(values);
    GBRL_CUDA_CHECK(cudaMemsetAsync(s.hist.data(), 0, values * sizeof(double), c.stream));
    index_t widest = 0;
    for (index_t f = 0; f < binned.n_features(); ++f) widest = std::max(widest, binned.n_bins(f));
    const std::size_t shared_bytes = static_cast<std::size_t>(widest) * stride * sizeof(float);
    const index_t wanted = index_t{multiprocessor_count()} * 4;
    index_t chunks = std::max<index_t>(1, wanted / std::max(F, 1));
    chunks = std::min<index_t>(chunks, (n_samples + k_rows_per_histogram_block - 1) / k_rows_per_histogram_block);
    chunks = std::max<index_t>(chunks, 1);
    const int per_block = static_cast<int>((n_samples + chunks - 1) / chunks);
    const dim3 grid(F, static_cast<unsigned>(chunks));
    const int rows = to_int32(binned.rows, "rows");
    if (n_samples > 0) {
        if (shared_bytes <= k_shared_budget)
            GBRL_CUDA_LAUNCH(sample_histogram_kernel<true>, grid, k_histogram, shared_bytes, c.stream, s.bins.data(),
                             rows, s.n_thresholds.data(), s.split_gradients.data(), D, s.samples.data(), n_samples,
                             per_block, s.hist.data());
        else
            GBRL_CUDA_LAUNCH(sample_histogram_kernel<false>, grid, k_histogram, 0, c.stream, s.bins.data(), rows,
                             s.n_thresholds.data(), s.split_gradients.data(), D, s.samples.data(), n_samples, per_block,
                             s.hist.data());
    }
    GBRL_CUDA_CHECK(
        cudaMemcpyAsync(out.values().data(), s.hist.data(), values * sizeof(double), cudaMemcpyDeviceToHost, c.stream));
    GBRL_CUDA_CHECK(cudaStreamSynchronize(c.stream));
    if (!was_bound) c.bound = nullptr;
}

} // namespace gbrl::cuda_detail

namespace gbrl::cuda_detail {

binned_matrix context::bin_numeric(const feature_view& features, generator_kind generator, int n_bins) {
    context_impl& c = ensure_impl(impl_);
    const int rows = to_int32(features.rows(), "rows");
    const int F = to_int32(features.n_numeric(), "numeric features");
    binned_matrix binned;
    binned.rows = rows;
    binned.n_numeric = F;
    binned.bin_offset.assign(1, 0);
    if (F == 0) return binned;
    GBRL_CUDA_CHECK(cudaEventRecord(c.events[0], c.stream));
    upload_and_bin(c, features.numeric_row(0), rows > 1 ? features.numeric_row(1) - features.numeric_row(0) : F, rows,
                   F, generator, n_bins);
    std::vector<float> thresholds(static_cast<std::size_t>(F) * n_bins);
    std::vector<int> counts(static_cast<std::size_t>(F));
    binned.bins.resize(static_cast<std::size_t>(rows) * F);
    GBRL_CUDA_CHECK(cudaMemcpyAsync(thresholds.data(), c.growth.thresholds.data(), thresholds.size() * sizeof(float),
                                    cudaMemcpyDeviceToHost, c.stream));
    GBRL_CUDA_CHECK(cudaMemcpyAsync(counts.data(), c.growth.n_thresholds.data(), counts.size() * sizeof(int),
                                    cudaMemcpyDeviceToHost, c.stream));
    GBRL_CUDA_CHECK(cudaMemcpyAsync(binned.bins.data(), c.growth.bins.data(),
                                    binned.bins.size() * sizeof(std::uint16_t), cudaMemcpyDeviceToHost, c.stream));
    GBRL_CUDA_CHECK(cudaStreamSynchronize(c.stream));
    for (int f = 0; f < F; ++f) {
        const auto first = thresholds.begin() + static_cast<std::ptrdiff_t>(f) * n_bins;
        binned.thresholds.emplace_back(first, first + counts[static_cast<std::size_t>(f)]);
        binned.bin_offset.push_back(binned.bin_offset.back() + counts[static_cast<std::size_t>(f)] + 1);
    }
    return binned;
}

} // namespace gbrl::cuda_detail
