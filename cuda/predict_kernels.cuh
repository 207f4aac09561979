#pragma once
// gbrl::cuda: the prediction kernels and their launch (included by predict.cu only).
//
// Prediction is tiled over (sample block x tree block): a block of threads takes a block of samples
// (their features staged in shared memory, feature-major) and a contiguous block of trees; each
// thread walks its trees and keeps the D sums in registers. With one tree block the sums start at
// the caller's predictions and add the trees in tree order, exactly as the CPU backend does, so the
// results are bit-identical (the cache update of one tree is this case). With several tree blocks
// each block writes its partial sums, and a second kernel adds them in tree-block order: no global
// atomics, deterministic.
//
// Oblivious trees take predict_staged_kernel (4 samples per thread where the tile fits, else 2 or
// 1); greedy trees, and rows too wide for its tile, take predict_kernel (one sample per thread).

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

// --- Oblivious trees with the trees staged in shared memory ---------------------------------------
//
// A block copies a chunk of its trees (offsets, conditions, leaf values) into shared memory with
// coalesced loads, then every thread walks the chunk for its Samples samples. From shared memory the
// conditions are broadcasts and the leaf gathers are conflict-free for odd D and up to 32 leaves
// (leaf x D differs mod 32 between leaves), where read through L1 each gather touched several
// sectors. Each condition read serves Samples samples. Trees are still added one by one in tree
// order.
//
// On an H100 (K = 100,000 depth-4 trees, N = 65,536, F = 8, D = 3) this took the kernel time from
// 20.0 ms (trees read through L1, 2 samples per thread) to 7.3 ms: staging with 4 samples per thread
// about 9.3 ms, a thread's samples as consecutive rows read with one vector load per level about
// 8.9, chunks of one depth walked without per-tree offsets or dispatch, the leaf index built from
// constant bits, 7.3. By count (no profiler was run) the walk is then near the shared-memory
// bandwidth: per sample and tree, 4 feature words and D leaf words. Features held in registers and
// picked by a switch on the feature were slower (13.2 ms against 9.8 for the same staging with the
// tile): the switch costs more than the loads it saves.

/// Trees, conditions and leaf values of one staged chunk (17 KB of shared memory).
constexpr int k_stage_trees = 64;
constexpr int k_stage_conditions = 512;
constexpr int k_stage_leaves = 3072; // 64 trees of depth 4 and D = 3
static_assert(k_stage_trees <= k_predict_tile, "one thread reads the offsets of each staged tree");
struct tree_stage {
    int4 trees[k_stage_trees];           ///< condition begin, depth, leaf begin, leaf end, in the chunk
    int2 conditions[k_stage_conditions]; ///< 16-byte aligned (after trees)
    float leaves[k_stage_leaves];
};
/// The feature tile of the staged kernel shares the 48 KB of a block with the stage.
constexpr std::size_t k_staged_tile_bytes = 48 * 1024 - sizeof(tree_stage);
/// Deepest tree of the unrolled descents; deeper trees loop over their levels.
constexpr int k_unrolled_depth = 8;

/// Features of a thread's Samples samples in the shared tile: feature-major, the block's width rows
/// per feature, a thread's samples consecutive rows (lane * Samples + s), so that a level reads them
/// with one vector load (a quarter warp reads 128 consecutive bytes: no bank conflicts).
template <int Samples, bool Categorical> struct tile_features {
    static constexpr int width = k_predict_tile * Samples;
    const float* column; ///< the thread's first sample in the tile's feature 0
    int n_numeric;

    static __device__ int row(int first_row, int lane, int s) { return first_row + lane * Samples + s; }
    /// Copies the block's rows into the tile; rows past the batch read zeros, never uninitialised memory.
    static __device__ tile_features load(const predict_args& a, float* tile, int first_row, int lane) {
        const int rows_here = min(width, a.rows - first_row);
        const int n_features = a.n_numeric + a.n_categorical;
        for (int k = lane; k < width * n_features; k += k_predict_tile) {
            const int r = k % width;
            const int f = k / width;
            float v = 0.0f;
            if (r < rows_here)
                v = f < a.n_numeric
                        ? a.numeric[static_cast<std::size_t>(first_row + r) * a.n_numeric + f]
                        : __int_as_float(
                              a.codes[static_cast<std::size_t>(first_row + r) * a.n_categorical + (f - a.n_numeric)]);
            tile[f * width + r] = v;
        }
        return {tile + lane * Samples, a.n_numeric};
    }
    __device__ void values(int feature, float (&v)[Samples]) const {
        const float* x = column + feature * width;
        if constexpr (Samples == 4) {
            const float4 q = *reinterpret_cast<const float4*>(x);
            v[0] = q.x;
            v[1] = q.y;
            v[2] = q.z;
            v[3] = q.w;
        } else if constexpr (Samples == 2) {
            const float2 q = *reinterpret_cast<const float2*>(x);
            v[0] = q.x;
            v[1] = q.y;
        } else {
#pragma unroll
            for (int s = 0; s < Samples; ++s) v[s] = x[s];
        }
    }
    /// leaf = 2 leaf + (goes right): the loop over the levels of a deep tree.
    __device__ void level(int2 c, int (&leaf)[Samples]) const {
        float v[Samples];
        values(c.x, v);
        if (Categorical && c.x >= n_numeric) {
#pragma unroll
            for (int s = 0; s < Samples; ++s) leaf[s] = (leaf[s] << 1) | (__float_as_int(v[s]) == c.y ? 1 : 0);
        } else {
            const float value = __int_as_float(c.y);
#pragma unroll
            for (int s = 0; s < Samples; ++s) leaf[s] = (leaf[s] << 1) | (v[s] > value ? 1 : 0);
        }
    }
    /// leaf |= bit where the sample goes right: with bit a constant, a compare, a select and an or.
    __device__ void set_bit(int2 c, int bit, int (&leaf)[Samples]) const {
        float v[Samples];
        values(c.x, v);
        if (Categorical && c.x >= n_numeric) {
#pragma unroll
            for (int s = 0; s < Samples; ++s) leaf[s] |= __float_as_int(v[s]) == c.y ? bit : 0;
        } else {
            const float value = __int_as_float(c.y);
#pragma unroll
            for (int s = 0; s < Samples; ++s) leaf[s] |= v[s] > value ? bit : 0;
        }
    }
};

/// The leaf index of each sample in an oblivious tree of Depth levels (level 0 the highest bit).
/// Aligned: the conditions start on 16 bytes, so that an even depth reads two per load.
template <int Depth, bool Aligned = false, class Features, int Samples>
__device__ __forceinline__ void leaf_of(const Features& x, const int2* conditions, int (&leaf)[Samples]) {
    int2 c[Depth];
    if constexpr (Aligned && Depth % 2 == 0) {
#pragma unroll
        for (int l = 0; l < Depth; l += 2) {
            const int4 pair = *reinterpret_cast<const int4*>(conditions + l);
            c[l] = make_int2(pair.x, pair.y);
            c[l + 1] = make_int2(pair.z, pair.w);
        }
    } else {
#pragma unroll
        for (int l = 0; l < Depth; ++l) c[l] = conditions[l];
    }
#pragma unroll
    for (int s = 0; s < Samples; ++s) leaf[s] = 0;
#pragma unroll
    for (int l = 0; l < Depth; ++l) x.set_bit(c[l], 1 << (Depth - 1 - l), leaf); // a constant once unrolled
}

/// The leaf index for a depth known only at run time: depths up to k_unrolled_depth dispatch to
/// the unrolled descent (the switch is warp-uniform), deeper trees loop over their levels.
template <class Features, int Samples>
__device__ __forceinline__ void leaf_of(const Features& x, const int2* conditions, int depth, int (&leaf)[Samples]) {
    static_assert(k_unrolled_depth == 8, "one case per unrolled depth");
    switch (depth) {
    case 1:
        leaf_of<1>(x, conditions, leaf);
        break;
    case 2:
        leaf_of<2>(x, conditions, leaf);
        break;
    case 3:
        leaf_of<3>(x, conditions, leaf);
        break;
    case 4:
        leaf_of<4>(x, conditions, leaf);
        break;
    case 5:
        leaf_of<5>(x, conditions, leaf);
        break;
    case 6:
        leaf_of<6>(x, conditions, leaf);
        break;
    case 7:
        leaf_of<7>(x, conditions, leaf);
        break;
    case 8:
        leaf_of<8>(x, conditions, leaf);
        break;
    default:
#pragma unroll
        for (int s = 0; s < Samples; ++s) leaf[s] = 0;
        for (int l = 0; l < depth; ++l) x.level(conditions[l], leaf);
        break;
    }
}

template <int Chunk, int Samples>
__device__ __forceinline__ void add_leaves(const float* values, const int (&leaf)[Samples], int n_outputs,
                                           float (&sum)[Samples][Chunk]) {
#pragma unroll
    for (int s = 0; s < Samples; ++s)
#pragma unroll
        for (int d = 0; d < Chunk; ++d) sum[s][d] += values[leaf[s] * n_outputs + d];
}

/// A staged chunk: n trees; where all have the same depth and number of leaf values, that depth
/// and number (else depth is -1).
struct staged_chunk {
    int n;
    int depth;
    int leaf_stride;
};

/// Stages trees [t0, t0 + n) into shared memory, as many as fit (at most k_stage_trees); n is 0
/// where tree t0 alone does not fit. Every thread of the block calls it.
__device__ __forceinline__ staged_chunk stage_trees(const predict_args& a, tree_stage& stage, int t0, int last,
                                                    int lane) {
    __syncthreads(); // the previous chunk is consumed (and the first time, the feature tile is written)
    const int c0 = __ldg(a.structure_begin + t0);
    const int l0 = __ldg(a.leaf_begin + t0);
    const int depth0 = __ldg(a.structure_begin + t0 + 1) - c0;
    const int leaves0 = __ldg(a.leaf_begin + t0 + 1) - l0;
    bool fits = false;
    bool same = true;
    if (lane < k_stage_trees && t0 + lane < last) {
        const int t = t0 + lane;
        const int cb = __ldg(a.structure_begin + t) - c0;
        const int ce = __ldg(a.structure_begin + t + 1) - c0;
        const int lb = __ldg(a.leaf_begin + t) - l0;
        const int le = __ldg(a.leaf_begin + t + 1) - l0;
        fits = ce <= k_stage_conditions && le <= k_stage_leaves;
        if (fits) {
            stage.trees[lane] = make_int4(cb, ce - cb, lb, le);
            same = ce - cb == depth0 && le - lb == leaves0;
        }
    }
    // The offsets grow with t, so the trees that fit are a prefix and their count is its length.
    const int n = __syncthreads_count(fits);
    const bool uniform = __syncthreads_and(same) != 0;
    if (n == 0) return {0, -1, 0};
    const int4 end = stage.trees[n - 1];
    const int2* conditions = reinterpret_cast<const int2*>(a.conditions) + c0;
    for (int k = lane; k < end.x + end.y; k += k_predict_tile) stage.conditions[k] = __ldg(conditions + k);
    for (int k = lane; k < end.w; k += k_predict_tile) stage.leaves[k] = __ldg(a.leaves + l0 + k);
    __syncthreads();
    return {n, uniform ? depth0 : -1, leaves0};
}

/// The n staged trees of one depth: tree j's conditions and leaves at j times their sizes, with no
/// per-tree offsets to read and no dispatch on the depth.
template <int Depth, int Chunk, int Samples, class Features>
__device__ __forceinline__ void walk_uniform(const Features& x, const tree_stage& stage, const staged_chunk& chunk,
                                             const predict_args& a, float (&sum)[Samples][Chunk]) {
    for (int j = 0; j < chunk.n; ++j) {
        int leaf[Samples];
        leaf_of<Depth, true>(x, stage.conditions + j * Depth, leaf);
        add_leaves(stage.leaves + j * chunk.leaf_stride + a.first_output, leaf, a.n_outputs, sum);
    }
}

/// Oblivious trees, staged chunk by chunk; each thread takes Samples samples (Features::row).
template <int Chunk, int Samples, class Features>
__global__ void __launch_bounds__(k_predict_tile) predict_staged_kernel(predict_args a) {
    extern __shared__ __align__(16) float staged_tile[];
    __shared__ tree_stage stage;
    const int lane = static_cast<int>(threadIdx.x);
    const int first_row = static_cast<int>(blockIdx.x) * k_predict_tile * Samples;
    const Features x = Features::load(a, staged_tile, first_row, lane);
    const int first = a.first_tree + static_cast<int>(blockIdx.y) * a.trees_per_block;
    const int last = min(a.last_tree, first + a.trees_per_block);
    const bool single_block = gridDim.y == 1;
    float sum[Samples][Chunk];
#pragma unroll
    for (int s = 0; s < Samples; ++s) {
        const int i = Features::row(first_row, lane, s);
        const float* out = a.predictions + static_cast<std::size_t>(i) * a.n_outputs + a.first_output;
#pragma unroll
        for (int d = 0; d < Chunk; ++d) sum[s][d] = single_block && i < a.rows ? out[d] : 0.0f;
    }
    for (int t = first; t < last;) {
        const staged_chunk chunk = stage_trees(a, stage, t, last, lane);
        if (chunk.n == 0) { // a tree larger than the stage: walked in global memory
            const int begin = __ldg(a.structure_begin + t);
            int leaf[Samples];
            leaf_of(x, reinterpret_cast<const int2*>(a.conditions) + begin, __ldg(a.structure_begin + t + 1) - begin,
                    leaf);
            add_leaves(a.leaves + __ldg(a.leaf_begin + t) + a.first_output, leaf, a.n_outputs, sum);
            t += 1;
            continue;
        }
        static_assert(k_unrolled_depth == 8, "one case per unrolled depth");
        switch (chunk.depth) {
        case 1:
            walk_uniform<1>(x, stage, chunk, a, sum);
            break;
        case 2:
            walk_uniform<2>(x, stage, chunk, a, sum);
            break;
        case 3:
            walk_uniform<3>(x, stage, chunk, a, sum);
            break;
        case 4:
            walk_uniform<4>(x, stage, chunk, a, sum);
            break;
        case 5:
            walk_uniform<5>(x, stage, chunk, a, sum);
            break;
        case 6:
            walk_uniform<6>(x, stage, chunk, a, sum);
            break;
        case 7:
            walk_uniform<7>(x, stage, chunk, a, sum);
            break;
        case 8:
            walk_uniform<8>(x, stage, chunk, a, sum);
            break;
        default: // mixed depths, or deeper than the unrolled descents
            for (int j = 0; j < chunk.n; ++j) {
                const int4 tree = stage.trees[j];
                int leaf[Samples];
                leaf_of(x, stage.conditions + tree.x, tree.y, leaf);
                add_leaves(stage.leaves + tree.z + a.first_output, leaf, a.n_outputs, sum);
            }
            break;
        }
        t += chunk.n;
    }
#pragma unroll
    for (int s = 0; s < Samples; ++s) {
        const int i = Features::row(first_row, lane, s);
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

/// Fewest trees of a tree block (below it, the partial sums cost more than the trees).
constexpr index_t k_min_trees_per_block = 64;

/// Tree blocks for a grid of sample_blocks x tree blocks, given how many blocks of the kernel one SM
/// holds at once: the fewest that keep the device's resident blocks at least 90% busy over all waves
/// (time goes as waves x trees per block), or the best-filled where none does.
inline index_t plan_tree_blocks(index_t sample_blocks, index_t n_trees, int resident_per_sm) {
    const index_t most = std::clamp<index_t>(n_trees / k_min_trees_per_block, 1, 4096);
    const index_t slots = index_t{multiprocessor_count()} * std::max(resident_per_sm, 1);
    index_t best = 1;
    double best_fill = 0;
    for (index_t t = 1; t <= most; ++t) {
        const index_t per_block = (n_trees + t - 1) / t;
        const index_t blocks = sample_blocks * ((n_trees + per_block - 1) / per_block);
        const index_t waves = (blocks + slots - 1) / slots;
        const double fill = static_cast<double>(sample_blocks) * static_cast<double>(n_trees) /
                            (static_cast<double>(waves) * static_cast<double>(slots) * static_cast<double>(per_block));
        if (fill >= 0.9) return t;
        if (fill > best_fill) {
            best = t;
            best_fill = fill;
        }
    }
    return best;
}

/// One output chunk's launch: kernel over sample blocks of samples_per_block rows and the planned tree
/// blocks, then (with several tree blocks) the reduction of their partial sums in tree-block order.
/// With plan_only it launches nothing and returns the partial-sum floats it needs, so that the
/// caller reserves them once for every chunk before any kernel is enqueued.
template <int Chunk, class Kernel>
std::size_t launch_tiled(const char* name, Kernel kernel, predict_args args, index_t samples_per_block,
                         std::size_t shared_bytes, bool plan_only, cudaStream_t stream) {
    const index_t n_trees = args.last_tree - args.first_tree;
    const index_t sample_blocks = (args.rows + samples_per_block - 1) / samples_per_block;
    index_t tree_blocks = 1;
    if (n_trees >= 2 * k_min_trees_per_block) {
        int resident = 0;
        GBRL_CUDA_CHECK(cudaOccupancyMaxActiveBlocksPerMultiprocessor(
            &resident, kernel, static_cast<int>(k_predict_shape.threads), shared_bytes));
        tree_blocks = plan_tree_blocks(sample_blocks, n_trees, resident);
    }
    const index_t trees_per_block = (n_trees + tree_blocks - 1) / tree_blocks;
    tree_blocks = (n_trees + trees_per_block - 1) / trees_per_block;
    const std::size_t partial_floats =
        tree_blocks > 1 ? static_cast<std::size_t>(tree_blocks * args.rows * Chunk) : std::size_t{0};
    if (plan_only) return partial_floats;
    args.trees_per_block = static_cast<std::int32_t>(trees_per_block);
    const dim3 grid(static_cast<unsigned>(sample_blocks), static_cast<unsigned>(tree_blocks));
    launch(name, kernel, grid, k_predict_shape, shared_bytes, stream, args);
    if (tree_blocks > 1)
        GBRL_CUDA_LAUNCH(add_partials_kernel<Chunk>, dim3(blocks_for(args.rows, k_reduce_shape.threads)),
                         k_reduce_shape, 0, stream, args.partials, static_cast<int>(tree_blocks), args.rows,
                         args.n_outputs, args.first_output, args.predictions);
    return partial_floats;
}

template <int Chunk, int Samples, bool Categorical>
std::size_t launch_staged(const predict_args& args, bool plan_only, cudaStream_t stream) {
    const std::size_t tile =
        static_cast<std::size_t>(args.n_numeric + args.n_categorical) * k_predict_tile * Samples * sizeof(float);
    return launch_tiled<Chunk>("predict_staged_kernel",
                               predict_staged_kernel<Chunk, Samples, tile_features<Samples, Categorical>>, args,
                               k_predict_tile * Samples, tile, plan_only, stream);
}

template <int Chunk, int Samples>
std::size_t launch_staged(const predict_args& args, bool plan_only, cudaStream_t stream) {
    return args.n_categorical > 0 ? launch_staged<Chunk, Samples, true>(args, plan_only, stream)
                                  : launch_staged<Chunk, Samples, false>(args, plan_only, stream);
}

/// Picks the kernel of one output chunk by the width of the rows (see launch_tiled for plan_only).
template <int Chunk, bool Greedy>
std::size_t launch_predict(const predict_args& args, bool plan_only, cudaStream_t stream) {
    const std::size_t tile_bytes =
        static_cast<std::size_t>(args.n_numeric + args.n_categorical) * k_predict_tile * sizeof(float);
    if constexpr (!Greedy) {
        if (tile_bytes * 4 <= k_staged_tile_bytes) return launch_staged<Chunk, 4>(args, plan_only, stream);
        if (tile_bytes * 2 <= k_staged_tile_bytes) return launch_staged<Chunk, 2>(args, plan_only, stream);
        if (tile_bytes <= k_staged_tile_bytes) return launch_staged<Chunk, 1>(args, plan_only, stream);
    }
    if (tile_bytes <= k_max_tile_bytes)
        return launch_tiled<Chunk>("predict_kernel", predict_kernel<Chunk, Greedy, true>, args, k_predict_tile,
                                   tile_bytes, plan_only, stream);
    return launch_tiled<Chunk>("predict_kernel", predict_kernel<Chunk, Greedy, false>, args, k_predict_tile, 0,
                               plan_only, stream);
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
/// kernel (by the width of the rows) and its tiling, once per chunk of outputs.
template <bool Greedy>
void predict_trees(const device_forest& forest, const device_rows& batch, index_t first, index_t last,
                   device_buffer<float>& partials, cudaStream_t stream) {
    const index_t n_outputs = forest.n_outputs;
    predict_args args{};
    args.numeric = batch.numeric;
    args.codes = batch.codes;
    args.rows = static_cast<std::int32_t>(batch.rows);
    args.n_numeric = static_cast<std::int32_t>(batch.n_numeric);
    args.n_categorical = static_cast<std::int32_t>(batch.n_categorical);
    args.conditions = forest.conditions.data();
    args.nodes = forest.nodes.data();
    args.leaves = forest.leaves.data();
    args.structure_begin = forest.structure_begin.data();
    args.leaf_begin = forest.leaf_begin.data();
    args.first_tree = to_int32(first, "a tree index");
    args.last_tree = to_int32(last, "a tree index");
    args.n_outputs = static_cast<std::int32_t>(n_outputs);
    args.predictions = batch.predictions;
    // Every chunk of outputs is planned before any is launched: partials grows (and moves) only
    // while no kernel that uses it is in flight.
    const auto each_chunk = [&](bool plan_only) {
        std::size_t partial_floats = 0;
        for (index_t d0 = 0; d0 < n_outputs; d0 += k_max_output_chunk) {
            args.first_output = static_cast<std::int32_t>(d0);
            std::size_t floats = 0;
            switch (std::min<index_t>(k_max_output_chunk, n_outputs - d0)) {
            case 1:
                floats = launch_predict<1, Greedy>(args, plan_only, stream);
                break;
            case 2:
                floats = launch_predict<2, Greedy>(args, plan_only, stream);
                break;
            case 3:
                floats = launch_predict<3, Greedy>(args, plan_only, stream);
                break;
            default:
                floats = launch_predict<4, Greedy>(args, plan_only, stream);
                break;
            }
            partial_floats = std::max(partial_floats, floats);
        }
        return partial_floats;
    };
    const std::size_t partial_floats = each_chunk(true);
    if (partial_floats > 0) args.partials = partials.reserve(partial_floats);
    each_chunk(false);
}

} // namespace gbrl::cuda_detail::predict_kernels
