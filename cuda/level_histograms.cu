// gbrl::cuda: the steps of tree growth that oblivious and greedy trees share: the histograms of a
// level (shared-memory double sums per block of up to 4,096 samples, flushed once per block into
// the level's double sums; the larger child of each pair as its parent minus its sibling, in double) and the
// leaves' mean raw gradients.

#include "growth.cuh"

#include <cstring>

namespace gbrl::cuda_detail {

namespace {

__device__ inline int smaller_bit(const int* counts, int parent) {
    return counts[2 * parent] <= counts[2 * parent + 1] ? 0 : 1;
}

/// Histograms of the smaller child of every node pair (the root at level 0). Block (feature group,
/// sample chunk, slot group); Shared: double sums in shared memory, flushed once as global atomics.
/// Double, not float, block sums: float sums of gradients of spread magnitudes lose the low bits
/// that decide between close candidates, so the device chose other splits than the CPU (which sums
/// in double), and other ones from run to run as the atomics' order changed (docs/cuda.md).
template <bool Shared>
__global__ void level_histogram_kernel(level_args a, int features_per_block, int slots_per_block, int rows_per_block) {
    if (level_stopped(a)) return;
    extern __shared__ double sums[];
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
            if (node < 0) continue; // closed as a leaf
            slot = node >> 1;
            if ((node & 1) != smaller_bit(a.counts, slot)) continue;
        }
        if (slot < slot0 || slot >= slot0 + slots_per_block) continue;
        const float* g = a.gradients + static_cast<std::size_t>(i) * a.n_outputs;
        for (int f = 0; f < n_f; ++f) {
            const int b = a.bins[static_cast<std::size_t>(f0 + f) * a.rows + i];
            if constexpr (Shared) {
                double* row = sums + (slot - slot0) * per_slot + f * per_feature + b * a.stride;
                atomicAdd(row, 1.0);
                for (int d = 0; d < a.n_outputs; ++d) atomicAdd(row + 1 + d, static_cast<double>(g[d]));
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
            const double v = sums[k];
            if (v == 0.0) continue;
            const int slot = slot0 + k / per_slot;
            const int r = k % per_slot;
            const int node = a.level == 0 ? 0 : 2 * slot + smaller_bit(a.counts, slot);
            atomicAdd(
                a.hist + static_cast<std::size_t>(node) * per_node + static_cast<std::size_t>(f0) * per_feature + r, v);
        }
    }
}

/// The larger child of every pair: its parent's histogram minus its sibling's.
__global__ void sibling_kernel(level_args a, int n_parents) {
    if (level_stopped(a)) return;
    const std::size_t per_node = static_cast<std::size_t>(a.n_features) * a.bin_stride * a.stride;
    const std::size_t e = static_cast<std::size_t>(blockIdx.x) * blockDim.x + threadIdx.x;
    if (e >= per_node * n_parents) return;
    const int parent = static_cast<int>(e / per_node);
    const std::size_t r = e % per_node;
    const int small = 2 * parent + smaller_bit(a.counts, parent);
    const int large = 4 * parent + 1 - small;
    a.hist[large * per_node + r] = a.parent_hist[parent * per_node + r] - a.hist[small * per_node + r];
}

/// Sums of raw gradients and counts per leaf.
__global__ void leaf_sums_kernel(const float* raw, const int* node_of, int level_base, int rows, int n_outputs,
                                 int n_leaves, double* sums, int* counts) {
    extern __shared__ double local[]; // n_leaves x (1 + D)
    const bool shared = static_cast<std::size_t>(n_leaves) * (1 + n_outputs) * sizeof(double) <= k_shared_budget;
    const int per = 1 + n_outputs;
    if (shared) {
        for (int k = static_cast<int>(threadIdx.x); k < n_leaves * per; k += blockDim.x) local[k] = 0;
        __syncthreads();
    }
    const int i = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    if (i < rows) {
        const int node = node_of[i];
        const int leaf = node >= 0 ? level_base + node : -1 - node;
        const float* g = raw + static_cast<std::size_t>(i) * n_outputs;
        if (shared) {
            atomicAdd(local + leaf * per, 1.0);
            for (int d = 0; d < n_outputs; ++d) atomicAdd(local + leaf * per + 1 + d, static_cast<double>(g[d]));
        } else {
            atomicAdd(counts + leaf, 1);
            for (int d = 0; d < n_outputs; ++d) atomicAdd(sums + leaf * n_outputs + d, static_cast<double>(g[d]));
        }
    }
    if (shared) {
        __syncthreads();
        for (int k = static_cast<int>(threadIdx.x); k < n_leaves * per; k += blockDim.x) {
            const double v = local[k];
            if (v == 0.0) continue;
            const int leaf = k / per;
            const int s = k % per;
            if (s == 0)
                atomicAdd(counts + leaf, static_cast<int>(v));
            else
                atomicAdd(sums + leaf * n_outputs + s - 1, v);
        }
    }
}

__global__ void leaf_values_kernel(const double* sums, const int* counts, int n_outputs, int n_leaves, float* values) {
    const int k = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    if (k >= n_leaves * n_outputs) return;
    const int leaf = k / n_outputs;
    const double scale = counts[leaf] == 0 ? 0.0 : 1.0 / static_cast<double>(counts[leaf]);
    values[k] = __double2float_rn(sums[k] * scale);
}

} // namespace

void enqueue_level_histograms(const level_args& a, cudaStream_t stream) {
    const int F = a.n_features;
    const std::size_t per_node = static_cast<std::size_t>(F) * a.bin_stride * a.stride;
    const int n_nodes = 1 << a.level;
    const int slots = a.level == 0 ? 1 : n_nodes / 2;
    GBRL_CUDA_CHECK(cudaMemsetAsync(a.hist, 0, n_nodes * per_node * sizeof(double), stream));
    // Shared memory: as many features as fit with every slot; else slot groups; else global.
    const std::size_t feature_bytes = static_cast<std::size_t>(a.bin_stride) * a.stride * sizeof(double);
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
    chunks = std::min<index_t>(chunks, (a.rows + k_rows_per_histogram_block - 1) / k_rows_per_histogram_block);
    chunks = std::max<index_t>(chunks, 1);
    const int rows_per_block = static_cast<int>((a.rows + chunks - 1) / chunks);
    const dim3 grid(feature_groups, static_cast<unsigned>(chunks), slot_groups);
    if (shared)
        GBRL_CUDA_LAUNCH(level_histogram_kernel<true>, grid, k_histogram,
                         feature_bytes * features_per_block * slots_per_block, stream, a, features_per_block,
                         slots_per_block, rows_per_block);
    else
        GBRL_CUDA_LAUNCH(level_histogram_kernel<false>, grid, k_histogram, 0, stream, a, 1, slots, rows_per_block);
    if (a.level > 0)
        GBRL_CUDA_LAUNCH(sibling_kernel, dim3(blocks_for(static_cast<index_t>(per_node) * slots, 256)), k_elementwise,
                         0, stream, a, slots);
}

void enqueue_leaf_values(const float* raw, int rows, int n_outputs, const int* node_of, int level_base, int n_leaves,
                         double* sums, int* counts, float* values, cudaStream_t stream) {
    const std::size_t n_values = static_cast<std::size_t>(n_leaves) * n_outputs;
    GBRL_CUDA_CHECK(cudaMemsetAsync(sums, 0, n_values * sizeof(double), stream));
    GBRL_CUDA_CHECK(cudaMemsetAsync(counts, 0, static_cast<std::size_t>(n_leaves) * sizeof(int), stream));
    const std::size_t shared = static_cast<std::size_t>(n_leaves) * (1 + n_outputs) * sizeof(double);
    GBRL_CUDA_LAUNCH(leaf_sums_kernel, dim3(blocks_for(rows, 256)), k_elementwise,
                     shared <= k_shared_budget ? shared : 0, stream, raw, node_of, level_base, rows, n_outputs,
                     n_leaves, sums, counts);
    GBRL_CUDA_LAUNCH(leaf_values_kernel, dim3(blocks_for(static_cast<index_t>(n_values), 256)), k_elementwise, 0,
                     stream, sums, counts, n_outputs, n_leaves, values);
}

tree_buffers prepare_tree_buffers(context_impl& c, const staged_batch& batch, int depth, std::size_t record_words) {
    growth_scratch& s = c.growth;
    const std::size_t per_node = static_cast<std::size_t>(batch.n_features) * batch.bin_stride * (batch.n_outputs + 1);
    const std::size_t max_nodes = std::size_t{1} << (depth - 1);
    s.hist.reserve(2 * max_nodes * per_node);
    s.state.reserve(record_words);
    GBRL_CUDA_CHECK(cudaMemsetAsync(s.state.data(), 0, record_words * sizeof(int), c.stream));
    s.node_of.reserve(static_cast<std::size_t>(batch.rows));
    GBRL_CUDA_CHECK(cudaMemsetAsync(s.node_of.data(), 0, static_cast<std::size_t>(batch.rows) * sizeof(int), c.stream));
    const std::size_t per_level = std::size_t{1} << depth;
    s.counts.reserve(2 * per_level);
    GBRL_CUDA_CHECK(cudaMemcpyAsync(s.counts.data(), &batch.rows, sizeof(int), cudaMemcpyHostToDevice, c.stream));
    return {{s.hist.data(), s.hist.data() + max_nodes * per_node}, {s.counts.data(), s.counts.data() + per_level}};
}

level_args level_arguments(const growth_scratch& s, const staged_batch& batch) {
    level_args a{};
    a.bins = s.bins.data();
    a.gradients = batch.split_gradients;
    a.node_of = s.node_of.data();
    a.rows = batch.rows;
    a.n_features = batch.n_features;
    a.n_numeric = batch.n_numeric;
    a.n_outputs = batch.n_outputs;
    a.stride = batch.n_outputs + 1;
    a.bin_stride = batch.bin_stride;
    return a;
}

split_condition condition_from_device(const growth_request& q, int f, int candidate, int threshold_bits) {
    split_condition condition;
    condition.feature = f;
    if (f < q.n_numeric)
        std::memcpy(&condition.threshold, &threshold_bits, sizeof(float));
    else
        condition.category =
            (*q.categories)[static_cast<std::size_t>(f - q.n_numeric)][static_cast<std::size_t>(candidate - 1)];
    return condition;
}

std::vector<int> download_record(context_impl& c, std::size_t words) {
    GBRL_CUDA_CHECK(cudaEventRecord(c.events[3], c.stream));
    std::vector<int> record(words);
    GBRL_CUDA_CHECK(
        cudaMemcpyAsync(record.data(), c.growth.state.data(), words * sizeof(int), cudaMemcpyDeviceToHost, c.stream));
    GBRL_CUDA_CHECK(cudaEventRecord(c.events[4], c.stream));
    GBRL_CUDA_CHECK(cudaStreamSynchronize(c.stream));
    c.timing = {elapsed(c.events[0], c.events[1]), elapsed(c.events[1], c.events[2]), elapsed(c.events[2], c.events[3]),
                elapsed(c.events[3], c.events[4])};
    return record;
}

float elapsed(cudaEvent_t from, cudaEvent_t to) {
    float ms = 0;
    GBRL_CUDA_CHECK(cudaEventElapsedTime(&ms, from, to));
    return ms;
}

} // namespace gbrl::cuda_detail
