// gbrl::cuda: greedy trees grown wholly on the device, level by level, with no host round trip per
// node. Every level runs: the level histograms of its open nodes (growth.cuh: the smaller child of
// each pair from its samples, the larger by subtraction), one split scan per (feature, node) (gain
// w_f * score - parent term, the sides' sums as prefix sums over bins in double), the best split
// of each node (ties to the lower feature, then the lower candidate, as the CPU learner breaks
// them), and the partition, in which the samples of a node that closes as a leaf leave the level.
// The result is a record per heap slot (slot 0 the root, slot g's children 2g + 1 and 2g + 2) that
// comes back in one transfer with the leaves' mean raw gradients; the host lays the tree out in the
// CPU learner's order (nodes breadth first, leaves numbered as they close).

#include "growth.cuh"

#include <cstring>
#include <vector>

namespace gbrl::cuda_detail {

namespace {

enum node_status : int { k_absent = 0, k_split = 1, k_leaf = 2 };

/// The device's record of the greedy tree being grown: five words per heap slot (status, feature,
/// candidate, threshold bits, split gain as float bits), then the leaf values per slot (float bits),
/// then each leaf slot's sample count (its cover; an inner node's is the sum of its children's).
constexpr std::size_t k_slot_words = 5;
struct greedy_record {
    int* words;
    __device__ int& status(int slot) const { return words[k_slot_words * slot]; }
    __device__ int& feature(int slot) const { return words[k_slot_words * slot + 1]; }
    __device__ int& bin(int slot) const { return words[k_slot_words * slot + 2]; }
    __device__ int& threshold_bits(int slot) const { return words[k_slot_words * slot + 3]; }
    __device__ int& gain_bits(int slot) const { return words[k_slot_words * slot + 4]; }
};
std::size_t greedy_slots(int max_depth) { return (std::size_t{2} << max_depth) - 1; }
std::size_t greedy_leaf_value_offset(int max_depth) { return k_slot_words * greedy_slots(max_depth); }
std::size_t greedy_leaf_count_offset(int max_depth, index_t n_outputs) {
    return greedy_leaf_value_offset(max_depth) + greedy_slots(max_depth) * static_cast<std::size_t>(n_outputs);
}
std::size_t greedy_record_words(int max_depth, index_t n_outputs) {
    return greedy_leaf_count_offset(max_depth, n_outputs) + greedy_slots(max_depth);
}

/// Block (feature f, node): the node's best candidate of feature f, by gain w_f * score - parent
/// term among candidates leaving at least min_side samples each side; -1 where none.
__global__ void node_scan_kernel(level_args a, const int* n_thresholds, const double* weights, bool cosine,
                                 double min_side, double* best_gain, int* best_bin) {
    __shared__ block_scan::TempStorage scan_storage;
    __shared__ block_reduce::TempStorage reduce_storage;
    __shared__ double total[k_max_stride];
    __shared__ double carry[k_max_stride];
    __shared__ double thread_gain[k_scan_threads];
    __shared__ int thread_bin[k_scan_threads];
    const int f = static_cast<int>(blockIdx.x);
    const int node = static_cast<int>(blockIdx.y);
    const std::size_t out = static_cast<std::size_t>(node) * a.n_features + f;
    if (a.counts[node] == 0) { // no such node at this level
        if (threadIdx.x == 0) {
            best_gain[out] = -INFINITY;
            best_bin[out] = -1;
        }
        return;
    }
    const int per_feature = a.bin_stride * a.stride;
    const std::size_t per_node = static_cast<std::size_t>(a.n_features) * per_feature;
    const double* node_hist = a.hist + node * per_node;
    // The node's [count, sums...] from feature 0's bins, as the CPU learner's node_total.
    block_totals(node_hist, n_thresholds[0] + 1, a.stride, reduce_storage, total, carry);
    const double parent_term =
        a.level == 0 ? 0.0
                     : (cosine ? sqrt(squared_mean_mass(total, a.n_outputs)) : squared_mean_mass(total, a.n_outputs));
    const double weight = weights[f];
    const int n_candidates = n_thresholds[f];
    const double* h = node_hist + static_cast<std::size_t>(f) * per_feature;
    double best = -INFINITY;
    int best_j = -1;
    const auto consider = [&](int candidate, const double* left, const double* right) {
        if (left[0] >= min_side && right[0] >= min_side) {
            const double gain = weight * criterion_score(left, right, a.n_outputs, cosine) - parent_term;
            if (gain > best) { // a thread's candidates rise, so the lower one keeps a tie
                best = gain;
                best_j = candidate;
            }
        }
    };
    if (f >= a.n_numeric) { // categorical: every candidate b = 1 .. n, one-vs-rest
        const int2 mirror = block_mirrored_pair(h, n_candidates, a.stride, reduce_storage);
        for (int b = 1 + static_cast<int>(threadIdx.x); b <= n_candidates; b += k_scan_threads) {
            double left[k_max_stride];
            double right[k_max_stride];
            one_vs_rest_sides(h, b == mirror.y ? mirror.x : b, total, a.stride, left, right);
            consider(b, left, right);
        }
        block_best(best, best_j, thread_gain, thread_bin, best_gain + out, best_bin + out);
        return;
    }
    for (int chunk = 0; chunk < n_candidates; chunk += k_scan_threads) {
        const int j = chunk + static_cast<int>(threadIdx.x);
        double left[k_max_stride];
        block_left_sides(h, j, n_candidates, a.stride, scan_storage, carry, left);
        if (scored_candidate(h, j, n_candidates, a.stride)) { // a repeat ties with the one before: skipped
            double right[k_max_stride];
            for (int s = 0; s < a.stride; ++s) right[s] = total[s] - left[s];
            consider(j, left, right);
        }
        __syncthreads();
    }
    block_best(best, best_j, thread_gain, thread_bin, best_gain + out, best_bin + out);
}

/// One thread per node of the level: its best feature (ties to the lower one); a split where its
/// gain is at least 0, else a leaf.
__global__ void choose_node_splits_kernel(greedy_record record, level_args a, const double* best_gain,
                                          const int* best_bin, const float* thresholds, int n_bins) {
    const int node = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    if (node >= (1 << a.level)) return;
    const int slot = (1 << a.level) - 1 + node;
    if (a.counts[node] == 0) {
        record.status(slot) = k_absent;
        return;
    }
    double top = -INFINITY;
    int top_f = -1;
    for (int f = 0; f < a.n_features; ++f) {
        const std::size_t k = static_cast<std::size_t>(node) * a.n_features + f;
        if (best_bin[k] >= 0 && best_gain[k] > top) {
            top = best_gain[k];
            top_f = f;
        }
    }
    if (top_f < 0 || !(top >= 0)) {
        record.status(slot) = k_leaf;
        return;
    }
    const int j = best_bin[static_cast<std::size_t>(node) * a.n_features + top_f];
    record.status(slot) = k_split;
    record.gain_bits(slot) = __float_as_int(recorded_gain(top));
    record.feature(slot) = top_f;
    record.bin(slot) = j;
    record.threshold_bits(slot) = threshold_bits_of(a, thresholds, n_bins, top_f, j);
}

/// Samples of split nodes go to child 2 node + (whether their bin goes right); those of nodes that closed leave
/// the level (node_of = -1 - slot). Counts of the next level's nodes.
__global__ void partition_nodes_kernel(level_args a, greedy_record record, int* next_counts) {
    extern __shared__ int local_counts[];
    const int n_children = 2 << a.level;
    const bool shared = n_children <= 4096;
    if (shared) {
        for (int k = static_cast<int>(threadIdx.x); k < n_children; k += blockDim.x) local_counts[k] = 0;
        __syncthreads();
    }
    const int i = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    int* node_of = const_cast<int*>(a.node_of);
    const int node = i < a.rows ? node_of[i] : -1;
    if (node >= 0) {
        const int slot = (1 << a.level) - 1 + node;
        if (record.status(slot) == k_split) {
            const int f = record.feature(slot);
            const int bin = a.bins[static_cast<std::size_t>(f) * a.rows + i];
            const int child = 2 * node + (goes_right(a, f, bin, record.bin(slot)) ? 1 : 0);
            node_of[i] = child;
            atomicAdd(shared ? local_counts + child : next_counts + child, 1);
        } else {
            node_of[i] = -1 - slot;
        }
    }
    if (shared) {
        __syncthreads();
        for (int k = static_cast<int>(threadIdx.x); k < n_children; k += blockDim.x)
            if (local_counts[k] > 0) atomicAdd(next_counts + k, local_counts[k]);
    }
}

/// The host's layout of the record: the CPU learner's node order and leaf numbering.
greedy_tree tree_from_record(const std::vector<int>& words, const growth_request& q) {
    const int max_depth = q.max_depth;
    const auto n_outputs = static_cast<int>(q.n_outputs);
    const int n_slots = (2 << max_depth) - 1;
    const float* leaf_values = reinterpret_cast<const float*>(words.data() + greedy_leaf_value_offset(max_depth));
    const int* leaf_counts = words.data() + greedy_leaf_count_offset(max_depth, q.n_outputs);
    std::vector<std::int32_t> id_of(static_cast<std::size_t>(n_slots), -1);
    std::vector<std::int32_t> slot_of(1, 0);
    greedy_tree tree;
    tree.nodes.emplace_back();
    tree.gains.push_back(0.0f);
    id_of[0] = 0;
    for (int level = 0; level <= max_depth; ++level)
        for (int slot = (1 << level) - 1; slot < (2 << level) - 1; ++slot) {
            const std::int32_t id = id_of[static_cast<std::size_t>(slot)];
            if (id < 0) continue;
            const int* w = words.data() + k_slot_words * static_cast<std::size_t>(slot);
            if (level < max_depth && w[0] == k_split) {
                const auto left = static_cast<std::int32_t>(tree.nodes.size());
                greedy_node& inner = tree.nodes[static_cast<std::size_t>(id)];
                inner.condition = condition_from_device(q, w[1], w[2], w[3]);
                inner.left = left;
                std::memcpy(&tree.gains[static_cast<std::size_t>(id)], &w[4], sizeof(float));
                tree.nodes.resize(tree.nodes.size() + 2);
                tree.gains.resize(tree.gains.size() + 2, 0.0f);
                slot_of.push_back(2 * slot + 1);
                slot_of.push_back(2 * slot + 2);
                id_of[static_cast<std::size_t>(2 * slot + 1)] = left;
                id_of[static_cast<std::size_t>(2 * slot + 2)] = left + 1;
            } else {
                greedy_node& leaf = tree.nodes[static_cast<std::size_t>(id)];
                leaf.leaf = static_cast<std::int32_t>(tree.leaf_values.size() / static_cast<std::size_t>(n_outputs));
                const float* values = leaf_values + static_cast<std::size_t>(slot) * n_outputs;
                tree.leaf_values.insert(tree.leaf_values.end(), values, values + n_outputs);
            }
        }
    // Covers: a leaf's is its sample count; children follow their parent, so a backward pass sums them.
    tree.covers.assign(tree.nodes.size(), 0.0f);
    for (std::size_t k = tree.nodes.size(); k-- > 0;) {
        const greedy_node& node = tree.nodes[k];
        tree.covers[k] = node.is_leaf() ? static_cast<float>(leaf_counts[slot_of[k]])
                                        : tree.covers[static_cast<std::size_t>(node.left)] +
                                              tree.covers[static_cast<std::size_t>(node.left) + 1];
    }
    return tree;
}

} // namespace

greedy_tree context::grow_greedy(const growth_request& q) {
    context_impl& c = ensure_impl(impl_);
    growth_scratch& s = c.growth;
    const staged_batch batch = stage_batch(c, q);
    const int rows = batch.rows;
    const int F = batch.n_features;
    const int D = batch.n_outputs;
    const int n_bins = q.n_bins;
    const int depth = q.max_depth;
    cudaStream_t stream = c.stream;

    const int n_slots = (2 << depth) - 1;
    const std::size_t words = greedy_record_words(depth, D);
    const tree_buffers buffers = prepare_tree_buffers(c, batch, depth, words);
    const greedy_record record{s.state.data()};
    const std::size_t max_nodes = std::size_t{1} << (depth - 1); // of the deepest level with histograms
    s.node_gain.reserve(max_nodes * F);
    s.node_bin.reserve(max_nodes * F);
    const double min_side = static_cast<double>(std::max<index_t>(1, q.min_data_in_leaf));

    level_args first = level_arguments(s, batch);
    for (int level = 0; level < depth; ++level) {
        const level_args a = arguments_at(first, buffers, level);
        const int n_nodes = 1 << level;
        enqueue_level_histograms(a, stream);
        GBRL_CUDA_LAUNCH(node_scan_kernel, dim3(F, n_nodes), k_scan, 0, stream, a, s.n_thresholds.data(),
                         s.weights.data(), q.criterion == criterion_kind::cosine, min_side, s.node_gain.data(),
                         s.node_bin.data());
        GBRL_CUDA_LAUNCH(choose_node_splits_kernel, dim3(blocks_for(n_nodes, 128)), launch_shape{128, 0}, 0, stream,
                         record, a, s.node_gain.data(), s.node_bin.data(), s.thresholds.data(), n_bins);
        const next_level next = clear_next_level(buffers, level, stream);
        GBRL_CUDA_LAUNCH(partition_nodes_kernel, dim3(blocks_for(rows, 256)), k_elementwise,
                         next.partition_shared_bytes, stream, a, record, next.counts);
    }

    // Leaves: the nodes still open after the last level are leaves at depth max_depth.
    enqueue_leaf_values(s.raw_gradients.data(), rows, D, s.node_of.data(), (1 << depth) - 1, n_slots,
                        s.leaf_sums.reserve(static_cast<std::size_t>(n_slots) * D),
                        s.state.data() + greedy_leaf_count_offset(depth, D),
                        reinterpret_cast<float*>(s.state.data() + greedy_leaf_value_offset(depth)), stream);
    const std::vector<int> result = download_record(c, words);
    return tree_from_record(result, q);
}

} // namespace gbrl::cuda_detail
