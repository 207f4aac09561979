// gbrl::cuda: oblivious trees grown wholly on the device. Every level runs, with no host round
// trip: the level histograms (growth.cuh), the split scan (prefix sums over bins in double, scores
// of every candidate summed over the level's non-empty nodes in node order), the best-split
// reduction (ties to the lower feature, then the lower candidate), and the partition. A level that
// finds no candidate sets a flag that turns the later launches into no-ops. The leaves are the mean
// raw gradients; the tree comes back in one transfer.

#include "growth.cuh"

#include <cstring>
#include <vector>

namespace gbrl::cuda_detail {

namespace {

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
    __device__ int& gain_bits(int level) const { return words[2 + 3 * max_depth + level]; }
};
/// Where the leaf values (float bits, 2^max_depth x D) follow the levels in the record, and after
/// them the leaves' sample counts (their covers).
std::size_t record_leaf_offset(int max_depth) { return 2 + 4 * static_cast<std::size_t>(max_depth); }
std::size_t record_count_offset(int max_depth, index_t n_outputs) {
    return record_leaf_offset(max_depth) + (std::size_t{1} << max_depth) * n_outputs;
}
std::size_t record_words(int max_depth, index_t n_outputs) {
    return record_count_offset(max_depth, n_outputs) + (std::size_t{1} << max_depth);
}

/// Block (feature f, node): the score of each of f's candidates in the node (a candidate after an
/// empty bin repeats the last scored one before it, as the CPU's scan reports it, and gets its
/// score; candidate 0 is always scored) and its flags from the exact counts (bit 0: a side below
/// min_side, bit 1: both sides non-empty), at [(node F + f) bin_stride + j]. Empty nodes write nothing.
__global__ void level_node_scores_kernel(level_args a, const int* n_thresholds, const double* weights, bool cosine,
                                         double min_side, double* node_scores, unsigned char* node_flags) {
    const int f = static_cast<int>(blockIdx.x);
    const int node = static_cast<int>(blockIdx.y);
    if (level_stopped(a) || a.counts[node] == 0) return;
    __shared__ block_scan::TempStorage scan_storage;
    __shared__ block_reduce::TempStorage reduce_storage;
    __shared__ block_index_scan::TempStorage index_storage;
    __shared__ double total[k_max_stride];
    __shared__ double carry[k_max_stride];
    __shared__ double chunk_scores[k_scan_threads];
    __shared__ double carried_score;          // the score of the last scored candidate of the chunks before
    const int n_candidates = n_thresholds[f]; // numeric: bins - 1; categorical: bins - 1 categories
    const int per_feature = a.bin_stride * a.stride;
    const std::size_t per_node = static_cast<std::size_t>(a.n_features) * per_feature;
    const double* node_hist = a.hist + node * per_node;
    const double* h = node_hist + static_cast<std::size_t>(f) * per_feature;
    const std::size_t out = (static_cast<std::size_t>(node) * a.n_features + f) * a.bin_stride;
    const double weight = weights[f];
    // The node's [count, sums...] from feature 0's bins, as the CPU's add_node_to_level.
    block_totals(node_hist, n_thresholds[0] + 1, a.stride, reduce_storage, total, carry);
    const auto flags_of = [min_side](const double* left, const double* right) {
        return static_cast<unsigned char>((left[0] < min_side || right[0] < min_side ? 1 : 0) |
                                          (left[0] > 0 && right[0] > 0 ? 2 : 0));
    };
    if (f >= a.n_numeric) { // categorical: every candidate b = 1 .. n, one-vs-rest
        const int2 mirror = block_mirrored_pair(h, n_candidates, a.stride, reduce_storage);
        for (int b = 1 + static_cast<int>(threadIdx.x); b <= n_candidates; b += k_scan_threads) {
            double left[k_max_stride];
            double right[k_max_stride];
            one_vs_rest_sides(h, b == mirror.y ? mirror.x : b, total, a.stride, left, right);
            node_scores[out + b] = weight * criterion_score(left, right, a.n_outputs, cosine);
            node_flags[out + b] = flags_of(left, right);
        }
        return;
    }
    for (int chunk = 0; chunk < n_candidates; chunk += k_scan_threads) {
        const int j = chunk + static_cast<int>(threadIdx.x);
        double left[k_max_stride];
        block_left_sides(h, j, n_candidates, a.stride, scan_storage, carry, left);
        double right[k_max_stride];
        for (int s = 0; s < a.stride; ++s) right[s] = total[s] - left[s];
        const bool scored = scored_candidate(h, j, n_candidates, a.stride);
        chunk_scores[threadIdx.x] = scored ? weight * criterion_score(left, right, a.n_outputs, cosine) : 0.0;
        int last = -1;
        block_index_scan(index_storage).InclusiveScan(scored ? j : -1, last, ::cuda::maximum<>{});
        __syncthreads();
        if (j < n_candidates) {
            node_scores[out + j] = last >= chunk ? chunk_scores[last - chunk] : carried_score;
            node_flags[out + j] = flags_of(left, right); // a repeat's exact counts are the repeated one's
        }
        __syncthreads();
        if (threadIdx.x == k_scan_threads - 1 && last >= chunk) carried_score = chunk_scores[last - chunk];
        __syncthreads();
    }
}

/// One block per feature: every candidate's level score (its node scores summed over the level's
/// non-empty nodes in node order, as the CPU sums them) and flags, then the feature's best
/// candidate among those useful in some node and valid in all.
__global__ void level_feature_best_kernel(level_args a, const int* n_thresholds, const double* node_scores,
                                          const unsigned char* node_flags, double* best_score, int* best_bin) {
    if (level_stopped(a)) return;
    __shared__ double best_scores[k_scan_threads];
    __shared__ int best_bins[k_scan_threads];
    const int f = static_cast<int>(blockIdx.x);
    const candidate_range candidates = candidates_of(a, n_thresholds, f);
    const int n_nodes = 1 << a.level;
    double best = -INFINITY;
    int best_j = -1;
    for (int j = candidates.first + static_cast<int>(threadIdx.x); j < candidates.last; j += k_scan_threads) {
        double score = 0;
        unsigned char bits = 0;
        for (int node = 0; node < n_nodes; ++node) {
            if (a.counts[node] == 0) continue;
            const std::size_t k = (static_cast<std::size_t>(node) * a.n_features + f) * a.bin_stride + j;
            score += node_scores[k];
            bits |= node_flags[k];
        }
        if (bits == 2 && score > best) { // a thread's candidates rise, so the lower one keeps a tie
            best = score;
            best_j = j;
        }
    }
    block_best(best, best_j, best_scores, best_bins, best_score + f, best_bin + f);
}

/// The level's split: the best feature (ties to the lower one); stops growth when none is left.
__global__ void choose_split_kernel(tree_record record, level_args a, const double* best_score, const int* best_bin,
                                    const float* thresholds, int n_bins) {
    if (record.stopped() || threadIdx.x != 0) return;
    const int level = a.level;
    double top = -INFINITY;
    int top_f = -1;
    for (int f = 0; f < a.n_features; ++f)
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
    record.threshold_bits(level) = threshold_bits_of(a, thresholds, n_bins, top_f, best_bin[top_f]);
    record.gain_bits(level) = __float_as_int(recorded_gain(top));
    record.n_levels() = level + 1;
}

/// node_of[i] = 2 node_of[i] + (whether its bin goes right at the chosen candidate); counts of the
/// next level's nodes.
__global__ void partition_kernel(level_args a, tree_record record, int* next_counts) {
    if (level_stopped(a)) return;
    extern __shared__ int local_counts[];
    const int n_children = 2 << a.level;
    const bool shared = n_children <= 4096;
    if (shared) {
        for (int k = static_cast<int>(threadIdx.x); k < n_children; k += blockDim.x) local_counts[k] = 0;
        __syncthreads();
    }
    const int f = record.feature(a.level);
    const int j = record.bin(a.level);
    const int i = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    int* node_of = const_cast<int*>(a.node_of);
    if (i < a.rows) {
        const int child =
            2 * node_of[i] + (goes_right(a, f, a.bins[static_cast<std::size_t>(f) * a.rows + i], j) ? 1 : 0);
        node_of[i] = child;
        atomicAdd(shared ? local_counts + child : next_counts + child, 1);
    }
    if (shared) {
        __syncthreads();
        for (int k = static_cast<int>(threadIdx.x); k < n_children; k += blockDim.x)
            if (local_counts[k] > 0) atomicAdd(next_counts + k, local_counts[k]);
    }
}

} // namespace

bool growth_fits_device(index_t n_numeric, index_t n_categorical, index_t n_outputs, const tree_settings& settings) {
    // Every feature gets the most bins of any (a categorical feature keeps at most k_max_bins categories).
    const index_t most_categories =
        n_categorical > 0 ? std::min<index_t>(k_max_bins, settings.categorical_candidates(n_categorical)) : 0;
    const auto bin_stride = static_cast<std::size_t>(std::max<index_t>(settings.n_bins, most_categories) + 1);
    const std::size_t nodes = std::size_t{1} << (settings.max_depth - 1);
    const std::size_t bytes = 2 * nodes * static_cast<std::size_t>(n_numeric + n_categorical) * bin_stride *
                              static_cast<std::size_t>(n_outputs + 1) * sizeof(double);
    return n_outputs + 1 <= k_max_stride && bytes <= k_max_histogram_bytes;
}

oblivious_tree context::grow_oblivious(const growth_request& q) {
    context_impl& c = ensure_impl(impl_);
    growth_scratch& s = c.growth;
    const staged_batch batch = stage_batch(c, q);
    const int rows = batch.rows;
    const int F = batch.n_features;
    const int D = batch.n_outputs;
    const int n_bins = q.n_bins;
    const int depth = q.max_depth;
    cudaStream_t stream = c.stream;

    // Levels.
    const int bin_stride = batch.bin_stride;
    const std::size_t words = record_words(depth, D);
    const std::size_t n_leaves = std::size_t{1} << depth;
    const tree_buffers buffers = prepare_tree_buffers(c, batch, depth, words);
    const std::size_t per_level = (std::size_t{1} << (depth - 1)) * F * bin_stride; // the deepest level's
    s.level_score.reserve(per_level + F);
    double* node_scores = s.level_score.data();
    double* best_score = s.level_score.data() + per_level;
    // Buffers of their own, not the binning's (its sort may still be running: reserving one of those
    // would free it under the sort).
    int* best_bin = s.node_bin.reserve(static_cast<std::size_t>(F));
    unsigned char* node_flags = s.node_flags.reserve(per_level);
    tree_record record{s.state.data(), depth, D};

    level_args first = level_arguments(s, batch);
    first.stopped = s.state.data(); // tree_record word 0
    for (int level = 0; level < depth; ++level) {
        const level_args a = arguments_at(first, buffers, level);
        enqueue_level_histograms(a, stream);
        GBRL_CUDA_LAUNCH(level_node_scores_kernel, dim3(F, 1u << level), k_scan, 0, stream, a, s.n_thresholds.data(),
                         s.weights.data(), q.criterion == criterion_kind::cosine,
                         static_cast<double>(q.min_data_in_leaf), node_scores, node_flags);
        GBRL_CUDA_LAUNCH(level_feature_best_kernel, dim3(F), k_scan, 0, stream, a, s.n_thresholds.data(), node_scores,
                         node_flags, best_score, best_bin);
        GBRL_CUDA_LAUNCH(choose_split_kernel, dim3(1), launch_shape{32, 0}, 0, stream, record, a, best_score, best_bin,
                         s.thresholds.data(), n_bins);
        const next_level next = clear_next_level(buffers, level, stream);
        GBRL_CUDA_LAUNCH(partition_kernel, dim3(blocks_for(rows, 256)), k_elementwise, next.partition_shared_bytes,
                         stream, a, record, next.counts);
    }

    // Leaves (written as float bits into the record, so that one transfer brings the tree back).
    enqueue_leaf_values(s.raw_gradients.data(), rows, D, s.node_of.data(), 0, static_cast<int>(n_leaves),
                        s.leaf_sums.reserve(n_leaves * D), s.state.data() + record_count_offset(depth, D),
                        reinterpret_cast<float*>(s.state.data() + record_leaf_offset(depth)), stream);
    const std::vector<int> result = download_record(c, words);

    oblivious_tree tree;
    const int levels = result[1];
    for (int l = 0; l < levels; ++l) {
        tree.levels.push_back(
            condition_from_device(q, result[2 + 2 * l], result[3 + 2 * l], result[2 + 2 * depth + l]));
        float gain = 0;
        std::memcpy(&gain, &result[2 + 3 * static_cast<std::size_t>(depth) + l], sizeof(float));
        tree.level_gains.push_back(gain);
    }
    const std::size_t n_leaves_grown = std::size_t{1} << levels;
    const std::size_t n_values = n_leaves_grown * D;
    tree.leaf_values.resize(n_values);
    std::memcpy(tree.leaf_values.data(), &result[record_leaf_offset(depth)], n_values * sizeof(float));
    const int* counts = &result[record_count_offset(depth, D)];
    tree.leaf_covers.assign(counts, counts + n_leaves_grown);
    return tree;
}
} // namespace gbrl::cuda_detail
