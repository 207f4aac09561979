#pragma once
// gbrl::cuda: the prediction kernels and their launch (included by predict.cu only).
//
// Prediction is tiled over (sample block x tree block): a block of threads takes a block of samples
// (their features staged in shared memory, feature-major so a warp reads consecutive words) and a
// contiguous block of trees; each thread walks its trees and keeps the D sums in registers. With one
// tree block the sums start at the caller's predictions and add the trees in tree order, exactly as
// the CPU backend does, so the results are bit-identical (the cache update of one tree is this
// case). With several tree blocks each block writes its partial sums, and a second kernel adds them
// in tree-block order: no global atomics, deterministic.

#include "common.cuh"

namespace gbrl::cuda_detail::predict_kernels {

constexpr int k_predict_tile = 128;
constexpr launch_shape k_predict_shape{k_predict_tile, 0};
constexpr launch_shape k_reduce_shape{256, 0};
/// Largest shared feature tile; wider rows read the features from global memory.
constexpr std::size_t k_max_tile_bytes = 48 * 1024;
/// Outputs per kernel pass (register sums per thread); more outputs take several passes.
constexpr int k_max_output_chunk = 4;

struct predict_args {
    const float* numeric;      ///< rows x n_numeric, row-major
    const std::int32_t* codes; ///< rows x n_categorical, row-major
    std::int32_t rows;
    std::int32_t n_numeric;
    std::int32_t n_categorical;
    const device_condition* conditions;
    const device_node* nodes;
    const float* leaves;
    const std::int32_t* structure_begin;
    const std::int32_t* leaf_begin;
    std::int32_t first_tree;
    std::int32_t last_tree;
    std::int32_t trees_per_block;
    std::int32_t n_outputs;
    std::int32_t first_output; ///< this pass's outputs are [first_output, first_output + chunk)
    float* predictions;        ///< rows x n_outputs
    float* partials;           ///< n_tree_blocks x rows x chunk, where gridDim.y > 1
};

template <bool Shared> struct sample_features {
    const float* tile;
    const float* numeric_row;
    const std::int32_t* code_row;
    int lane;
    int n_numeric;
    __device__ float numeric(int f) const { return Shared ? tile[f * k_predict_tile + lane] : numeric_row[f]; }
    __device__ std::int32_t code(int c) const {
        return Shared ? __float_as_int(tile[(n_numeric + c) * k_predict_tile + lane]) : code_row[c];
    }
    __device__ bool goes_right(std::int32_t feature, float value) const {
        return feature < n_numeric ? numeric(feature) > value : code(feature - n_numeric) == __float_as_int(value);
    }
};

template <int Chunk, bool Greedy, bool Shared> __global__ void predict_kernel(predict_args a) {
    extern __shared__ float tile[];
    const int lane = static_cast<int>(threadIdx.x);
    const int first_row = static_cast<int>(blockIdx.x) * k_predict_tile;
    const int i = first_row + lane;
    const int n_features = a.n_numeric + a.n_categorical;
    if constexpr (Shared) {
        const int rows_here = min(k_predict_tile, a.rows - first_row);
        for (int k = lane; k < rows_here * a.n_numeric; k += k_predict_tile) {
            const int r = k / a.n_numeric;
            const int f = k - r * a.n_numeric;
            tile[f * k_predict_tile + r] = a.numeric[static_cast<std::size_t>(first_row + r) * a.n_numeric + f];
        }
        for (int k = lane; k < rows_here * a.n_categorical; k += k_predict_tile) {
            const int r = k / a.n_categorical;
            const int c = k - r * a.n_categorical;
            tile[(a.n_numeric + c) * k_predict_tile + r] =
                __int_as_float(a.codes[static_cast<std::size_t>(first_row + r) * a.n_categorical + c]);
        }
        __syncthreads();
    }
    (void)n_features;
    if (i >= a.rows) return;
    const sample_features<Shared> x{tile, a.numeric + static_cast<std::size_t>(i) * a.n_numeric,
                                    a.codes + static_cast<std::size_t>(i) * a.n_categorical, lane, a.n_numeric};
    const int first = a.first_tree + static_cast<int>(blockIdx.y) * a.trees_per_block;
    const int last = min(a.last_tree, first + a.trees_per_block);
    const bool single_block = gridDim.y == 1;
    float* out = a.predictions + static_cast<std::size_t>(i) * a.n_outputs + a.first_output;
    float sum[Chunk];
#pragma unroll
    for (int d = 0; d < Chunk; ++d) sum[d] = single_block ? out[d] : 0.0f;
    for (int t = first; t < last; ++t) {
        int leaf = 0;
        if constexpr (Greedy) {
            const device_node* root = a.nodes + __ldg(a.structure_begin + t);
            device_node node = root[0];
            while (node.feature >= 0) node = root[node.left + (x.goes_right(node.feature, node.value) ? 1 : 0)];
            leaf = -1 - node.feature;
        } else {
            const int begin = __ldg(a.structure_begin + t);
            const int depth = __ldg(a.structure_begin + t + 1) - begin;
            for (int l = 0; l < depth; ++l) {
                const device_condition c = a.conditions[begin + l];
                leaf = (leaf << 1) | (x.goes_right(c.feature, c.value) ? 1 : 0);
            }
        }
        const float* values = a.leaves + __ldg(a.leaf_begin + t) + leaf * a.n_outputs + a.first_output;
#pragma unroll
        for (int d = 0; d < Chunk; ++d) sum[d] += __ldg(values + d);
    }
    if (single_block) {
#pragma unroll
        for (int d = 0; d < Chunk; ++d) out[d] = sum[d];
    } else {
        float* partial = a.partials + (static_cast<std::size_t>(blockIdx.y) * a.rows + i) * Chunk;
#pragma unroll
        for (int d = 0; d < Chunk; ++d) partial[d] = sum[d];
    }
}

/// Oblivious trees with the tile in shared memory: each thread takes Samples samples (lane,
/// lane + 128, ...), so every condition is loaded once for all of them; the leaf index is built
/// with the depth loop unrolled up to 8 levels.
template <int Chunk, bool Categorical, int Samples> __global__ void predict_oblivious_kernel(predict_args a) {
    extern __shared__ float tile[];
    constexpr int width = k_predict_tile * Samples;
    const int lane = static_cast<int>(threadIdx.x);
    const int first_row = static_cast<int>(blockIdx.x) * width;
    const int rows_here = min(width, a.rows - first_row);
    const int n_features = a.n_numeric + a.n_categorical;
    for (int k = lane; k < width * n_features; k += k_predict_tile) {
        const int r = k % width;
        const int f = k / width;
        float v = 0.0f; // rows past the batch read zeros, never uninitialised memory
        if (r < rows_here)
            v = f < a.n_numeric
                    ? a.numeric[static_cast<std::size_t>(first_row + r) * a.n_numeric + f]
                    : __int_as_float(
                          a.codes[static_cast<std::size_t>(first_row + r) * a.n_categorical + (f - a.n_numeric)]);
        tile[f * width + r] = v;
    }
    __syncthreads();
    const int first = a.first_tree + static_cast<int>(blockIdx.y) * a.trees_per_block;
    const int last = min(a.last_tree, first + a.trees_per_block);
    const bool single_block = gridDim.y == 1;
    float sum[Samples][Chunk];
#pragma unroll
    for (int s = 0; s < Samples; ++s) {
        const int i = first_row + lane + s * k_predict_tile;
        const float* out = a.predictions + static_cast<std::size_t>(i) * a.n_outputs + a.first_output;
#pragma unroll
        for (int d = 0; d < Chunk; ++d) sum[s][d] = single_block && i < a.rows ? out[d] : 0.0f;
    }
    int begin = first < last ? __ldg(a.structure_begin + first) : 0;
    for (int t = first; t < last; ++t) {
        const int end = __ldg(a.structure_begin + t + 1);
        const int depth = end - begin;
        int leaf[Samples];
#pragma unroll
        for (int s = 0; s < Samples; ++s) leaf[s] = 0;
#pragma unroll 8
        for (int l = 0; l < depth; ++l) {
            const device_condition c = a.conditions[begin + l];
            const float* column = tile + c.feature * width + lane;
            if (Categorical && c.feature >= a.n_numeric) {
#pragma unroll
                for (int s = 0; s < Samples; ++s)
                    leaf[s] = (leaf[s] << 1) |
                              (__float_as_int(column[s * k_predict_tile]) == __float_as_int(c.value) ? 1 : 0);
            } else {
#pragma unroll
                for (int s = 0; s < Samples; ++s)
                    leaf[s] = (leaf[s] << 1) | (column[s * k_predict_tile] > c.value ? 1 : 0);
            }
        }
        begin = end;
        const float* values = a.leaves + __ldg(a.leaf_begin + t) + a.first_output;
#pragma unroll
        for (int s = 0; s < Samples; ++s)
#pragma unroll
            for (int d = 0; d < Chunk; ++d) sum[s][d] += __ldg(values + leaf[s] * a.n_outputs + d);
    }
#pragma unroll
    for (int s = 0; s < Samples; ++s) {
        const int i = first_row + lane + s * k_predict_tile;
        if (i >= a.rows) continue;
        if (single_block) {
            float* out = a.predictions + static_cast<std::size_t>(i) * a.n_outputs + a.first_output;
#pragma unroll
            for (int d = 0; d < Chunk; ++d) out[d] = sum[s][d];
        } else {
            float* partial = a.partials + (static_cast<std::size_t>(blockIdx.y) * a.rows + i) * Chunk;
#pragma unroll
            for (int d = 0; d < Chunk; ++d) partial[d] = sum[s][d];
        }
    }
}

/// predictions[i][first_output + d] += partials of every tree block, in tree-block order.
template <int Chunk>
__global__ void add_partials_kernel(const float* partials, int n_blocks, int rows, int n_outputs, int first_output,
                                    float* predictions) {
    const int i = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    if (i >= rows) return;
    float* out = predictions + static_cast<std::size_t>(i) * n_outputs + first_output;
#pragma unroll
    for (int d = 0; d < Chunk; ++d) {
        float value = out[d];
        for (int b = 0; b < n_blocks; ++b) value += partials[(static_cast<std::size_t>(b) * rows + i) * Chunk + d];
        out[d] = value;
    }
}

/// Samples per thread of the oblivious kernel.
constexpr int k_oblivious_samples = 2;

template <int Chunk, bool Greedy>
void launch_predict(const predict_args& args, dim3 grid, bool shared, std::size_t tile_bytes, cudaStream_t stream) {
    if (!Greedy && tile_bytes * k_oblivious_samples <= k_max_tile_bytes) {
        const dim3 wide(blocks_for(args.rows, k_predict_tile * k_oblivious_samples), grid.y);
        if (args.n_categorical > 0)
            GBRL_CUDA_LAUNCH((predict_oblivious_kernel<Chunk, true, k_oblivious_samples>), wide, k_predict_shape,
                             tile_bytes * k_oblivious_samples, stream, args);
        else
            GBRL_CUDA_LAUNCH((predict_oblivious_kernel<Chunk, false, k_oblivious_samples>), wide, k_predict_shape,
                             tile_bytes * k_oblivious_samples, stream, args);
    } else if (shared)
        GBRL_CUDA_LAUNCH((predict_kernel<Chunk, Greedy, true>), grid, k_predict_shape, tile_bytes, stream, args);
    else
        GBRL_CUDA_LAUNCH((predict_kernel<Chunk, Greedy, false>), grid, k_predict_shape, 0, stream, args);
    if (grid.y > 1) // the same tree blocks in either kernel
        GBRL_CUDA_LAUNCH(add_partials_kernel<Chunk>, dim3(blocks_for(args.rows, k_reduce_shape.threads)),
                         k_reduce_shape, 0, stream, args.partials, static_cast<int>(grid.y), args.rows, args.n_outputs,
                         args.first_output, args.predictions);
}

/// Rows of observations and their predictions, in device memory.
struct device_rows {
    const float* numeric;      ///< rows x n_numeric, row-major
    const std::int32_t* codes; ///< rows x n_categorical, row-major
    index_t rows;
    index_t n_numeric;
    index_t n_categorical;
    float* predictions; ///< rows x n_outputs, row-major: += the trees
};

/// batch.predictions += trees [first, last) of the mirrored forest, enqueued on the stream. Picks the
/// tiling (tree blocks where the samples alone do not fill the device) and the kernel.
template <bool Greedy>
void predict_trees(const device_forest& forest, const device_rows& batch, index_t first, index_t last,
                   device_buffer<float>& partials, cudaStream_t stream) {
    const index_t rows = batch.rows;
    const index_t n_numeric = batch.n_numeric;
    const index_t n_categorical = batch.n_categorical;
    const index_t n_outputs = forest.n_outputs;
    const index_t n_trees = last - first;
    const index_t tiles = (rows + k_predict_tile - 1) / k_predict_tile;
    const index_t target_blocks = index_t{multiprocessor_count()} * 16;
    index_t tree_blocks = std::max<index_t>(1, (target_blocks + tiles - 1) / tiles);
    tree_blocks = std::min(tree_blocks, std::max<index_t>(1, n_trees / 64)); // at least 64 trees per block
    tree_blocks = std::min<index_t>(tree_blocks, 65535);
    const index_t trees_per_block = (n_trees + tree_blocks - 1) / tree_blocks;
    tree_blocks = (n_trees + trees_per_block - 1) / trees_per_block;
    const std::size_t tile_bytes = static_cast<std::size_t>(n_numeric + n_categorical) * k_predict_tile * sizeof(float);
    const bool shared = tile_bytes <= k_max_tile_bytes;
    if (tree_blocks > 1) partials.reserve(static_cast<std::size_t>(tree_blocks * rows * k_max_output_chunk));

    predict_args args{};
    args.numeric = batch.numeric;
    args.codes = batch.codes;
    args.rows = static_cast<std::int32_t>(rows);
    args.n_numeric = static_cast<std::int32_t>(n_numeric);
    args.n_categorical = static_cast<std::int32_t>(n_categorical);
    args.conditions = forest.conditions.data();
    args.nodes = forest.nodes.data();
    args.leaves = forest.leaves.data();
    args.structure_begin = forest.structure_begin.data();
    args.leaf_begin = forest.leaf_begin.data();
    args.first_tree = to_int32(first, "a tree index");
    args.last_tree = to_int32(last, "a tree index");
    args.trees_per_block = static_cast<std::int32_t>(trees_per_block);
    args.n_outputs = static_cast<std::int32_t>(n_outputs);
    args.predictions = batch.predictions;
    args.partials = partials.data();
    const dim3 grid(static_cast<unsigned>(tiles), static_cast<unsigned>(tree_blocks));
    for (index_t d0 = 0; d0 < n_outputs; d0 += k_max_output_chunk) {
        args.first_output = static_cast<std::int32_t>(d0);
        switch (std::min<index_t>(k_max_output_chunk, n_outputs - d0)) {
        case 1:
            launch_predict<1, Greedy>(args, grid, shared, tile_bytes, stream);
            break;
        case 2:
            launch_predict<2, Greedy>(args, grid, shared, tile_bytes, stream);
            break;
        case 3:
            launch_predict<3, Greedy>(args, grid, shared, tile_bytes, stream);
            break;
        default:
            launch_predict<4, Greedy>(args, grid, shared, tile_bytes, stream);
            break;
        }
    }
}

} // namespace gbrl::cuda_detail::predict_kernels
