#pragma once
// The CPU backend's predictors. Both add trees [first, last) to every sample in tree order with one
// float addition per output and tree, so they agree bit for bit with each other, with a sample-by-
// sample walk and with the prediction cache.
//
// predict_scalar walks each sample through each tree (blocks of 64 samples against one tree at a
// time, so the tree stays in cache).
//
// predict_avx512 evaluates 64 samples at once, 16 per AVX-512 register, against the forest's packed
// trees (tree/packed_trees.hpp). A block's features are first transposed to feature-major rows, so a
// condition compares 16 samples with one load and one compare. Oblivious trees build their leaf
// index from one compare per level. Greedy trees compare every inner node and keep the answers as a
// bit word per sample, then descend through the word with shifts: no branch depends on the data and
// no gather reads memory. A leaf value is looked up with a register permute of the output's 16 (or
// 32) leaves. Trees deeper than the packed layout's limit are walked sample by sample inside the
// same block, in their place in the tree order.
//
// The AVX-512 code is compiled for that instruction set through function attributes and chosen at
// run time, so the library's interface needs no -march flag and runs on any x86-64.

#include "gbrl/core/aligned_allocator.hpp"
#include "gbrl/core/threading.hpp"
#include "gbrl/data/feature_view.hpp"
#include "gbrl/tree/greedy_forest.hpp"
#include "gbrl/tree/oblivious_forest.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

#if defined(__x86_64__) && defined(__GNUC__)
#define GBRL_HAS_AVX512_PREDICT 1
#include <immintrin.h>
#define GBRL_TARGET_AVX512 __attribute__((target("avx512f")))
#else
#define GBRL_HAS_AVX512_PREDICT 0
#endif

namespace gbrl::detail {

/// Samples a predictor handles together.
inline constexpr index_t k_predict_block = 64;

/// Observation columns the tree-lane predictor copies onto the stack (more take the block path).
inline constexpr index_t k_max_lane_features = 256;

template <class Forest>
void predict_scalar(const Forest& forest, const feature_view& features, index_t first_tree, index_t last_tree,
                    float* predictions, int n_threads) {
    const index_t n_outputs = forest.n_outputs();
    const index_t rows = features.rows();
    const index_t n_blocks = (rows + k_predict_block - 1) / k_predict_block;
    const bool has_codes = features.n_categorical() > 0;
    const index_t work = rows * (last_tree - first_tree) * 8;
    parallel_for(0, n_blocks, n_threads, work, [&](index_t block) {
        const index_t begin = block * k_predict_block;
        const index_t end = std::min(rows, begin + k_predict_block);
        for (index_t t = first_tree; t < last_tree; ++t)
            for (index_t i = begin; i < end; ++i) {
                const float* leaf = forest.leaf(t, features.numeric_row(i), has_codes ? features.code_row(i) : nullptr);
                float* out = predictions + i * n_outputs;
                for (index_t d = 0; d < n_outputs; ++d) out[d] += leaf[d];
            }
    });
}

/// True when this process may run the AVX-512 predictor.
inline bool avx512_predict_available() {
#if GBRL_HAS_AVX512_PREDICT
    // __builtin_cpu_init first: this may run during static initialisation, before GCC's own.
    static const bool available = [] {
        __builtin_cpu_init();
        return __builtin_cpu_supports("avx512f") != 0;
    }();
    return available;
#else
    return false;
#endif
}

/// Which features trees [first, last) test: the only ones a block needs transposed. When the trees
/// hold more conditions than the batch has values, every feature is marked instead of scanning them.
template <class Forest>
std::vector<char> features_tested(const Forest& forest, index_t first_tree, index_t last_tree, index_t rows,
                                  index_t n_features) {
    std::vector<char> used(static_cast<std::size_t>(n_features), 0);
    const auto mark = [&](const split_condition& condition) { used[static_cast<std::size_t>(condition.feature)] = 1; };
    if constexpr (std::is_same_v<Forest, oblivious_forest>) {
        const index_t begin = forest.level_begin()[static_cast<std::size_t>(first_tree)];
        const index_t end = forest.level_begin()[static_cast<std::size_t>(last_tree)];
        if (end - begin > rows * n_features) return std::vector<char>(used.size(), 1);
        for (index_t k = begin; k < end; ++k) mark(forest.conditions()[static_cast<std::size_t>(k)]);
    } else {
        const index_t begin = forest.node_begin()[static_cast<std::size_t>(first_tree)];
        const index_t end = forest.node_begin()[static_cast<std::size_t>(last_tree)];
        if (end - begin > rows * n_features) return std::vector<char>(used.size(), 1);
        for (index_t k = begin; k < end; ++k)
            if (const greedy_node& node = forest.nodes()[static_cast<std::size_t>(k)]; !node.is_leaf())
                mark(node.condition);
    }
    return used;
}

#if GBRL_HAS_AVX512_PREDICT

// GCC 12's _mm512_undefined_* (inside _mm512_srlv_epi32 and _mm512_permutexvar_ps) warns about
// itself under -Wmaybe-uninitialized (GCC bug 105593); the register it leaves undefined is never read.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

/// One block's samples, feature-major: row f holds feature f of the block's 64 samples.
/// Cache-line aligned, so that each 16-lane load of a row is one line.
struct transposed_block {
    std::vector<float, aligned_allocator<float>> numeric;            // n_numeric x 64
    std::vector<std::int32_t, aligned_allocator<std::int32_t>> code; // n_categorical x 64
    std::vector<float, aligned_allocator<float>> sums; // n_outputs x 64: the predictions being accumulated
};

/// 16 lanes of "goes right" for one condition; `lane` is the first of the 16 samples.
GBRL_TARGET_AVX512 inline __mmask16 goes_right16(const split_condition& condition, const transposed_block& block,
                                                 index_t n_numeric, index_t lane) {
    if (condition.feature < n_numeric) {
        const __m512 x = _mm512_loadu_ps(block.numeric.data() + condition.feature * k_predict_block + lane);
        return _mm512_cmp_ps_mask(x, _mm512_set1_ps(condition.threshold), _CMP_GT_OQ);
    }
    const __m512i code =
        _mm512_loadu_si512(block.code.data() + (condition.feature - n_numeric) * k_predict_block + lane);
    return _mm512_cmpeq_epi32_mask(code, _mm512_set1_epi32(condition.category));
}

/// Registers of 16 samples a block fills: 4, or 1 for a batch of at most 16 rows (the observations
/// of one environment step), which then costs a quarter as much per tree.
inline constexpr int k_vector_groups = static_cast<int>(k_predict_block / 16);

/// The leaf of one packed tree for each of the block's 64 samples, 16 per register.
template <bool Greedy, int Groups>
GBRL_TARGET_AVX512 inline void packed_leaf_indices(const packed_trees& packed, index_t tree, int depth,
                                                   const transposed_block& block, index_t n_numeric,
                                                   __m512i (&leaf)[Groups]) {
    const split_condition* conditions = packed.conditions(tree);
    for (__m512i& index : leaf) index = _mm512_setzero_si512();
    if constexpr (!Greedy) {
        // Level l decides bit depth - 1 - l of the index.
        for (int level = 0; level < depth; ++level) {
            const __m512i bit = _mm512_set1_epi32(1 << (depth - 1 - level));
            for (int g = 0; g < Groups; ++g)
                leaf[g] = _mm512_mask_add_epi32(leaf[g], goes_right16(conditions[level], block, n_numeric, 16 * g),
                                                leaf[g], bit);
        }
    } else {
        // Nodes are numbered from 1 as in a 1-based heap (children of p: 2p and 2p + 1); bit p of a
        // lane's word says the sample goes right at node p. The walk is then p = 2p | bit p, three
        // operations a level (shift of the word, shift of p, and-or), and the leaf is p - 2^depth.
        const __m512i one = _mm512_set1_epi32(1);
        const int n_inner = (1 << depth) - 1;
        __m512i word[Groups] = {};
        for (int n = 0; n < n_inner; ++n) {
            if (conditions[n].feature == k_no_condition) continue;
            const __m512i bit = _mm512_set1_epi32(static_cast<std::int32_t>(1u << (n + 1)));
            for (int g = 0; g < Groups; ++g)
                word[g] =
                    _mm512_mask_or_epi32(word[g], goes_right16(conditions[n], block, n_numeric, 16 * g), word[g], bit);
        }
        constexpr int k_a_or_b_and_c = 0xF8; // ternary logic: a | (b & c)
        for (int g = 0; g < Groups; ++g) {
            __m512i node = one;
            for (int level = 0; level < depth; ++level)
                node = _mm512_ternarylogic_epi32(_mm512_slli_epi32(node, 1), _mm512_srlv_epi32(word[g], node), one,
                                                 k_a_or_b_and_c);
            leaf[g] = _mm512_sub_epi32(node, _mm512_set1_epi32(n_inner + 1));
        }
    }
}

/// sums[g] += output d's leaf values for the 16 samples of each register g: a permute of the
/// output's 16 (or, at depth 5, 32) leaves.
template <int Groups>
GBRL_TARGET_AVX512 inline void add_packed_leaf_values(const float* values, int depth, const __m512i (&leaf)[Groups],
                                                      __m512 (&sums)[Groups]) {
    const __m512 low = _mm512_loadu_ps(values);
    if (depth <= 4) {
        for (int g = 0; g < Groups; ++g) sums[g] = _mm512_add_ps(sums[g], _mm512_permutexvar_ps(leaf[g], low));
        return;
    }
    const __m512 high = _mm512_loadu_ps(values + 16);
    for (int g = 0; g < Groups; ++g) sums[g] = _mm512_add_ps(sums[g], _mm512_permutex2var_ps(low, leaf[g], high));
}

/// Moves the block's first Outputs rows of sums between block.sums and registers.
template <int Outputs, int Groups>
GBRL_TARGET_AVX512 inline void load_block_sums(const transposed_block& block, __m512 (&sums)[Outputs][Groups]) {
    for (int d = 0; d < Outputs; ++d)
        for (int g = 0; g < Groups; ++g) sums[d][g] = _mm512_loadu_ps(block.sums.data() + d * k_predict_block + 16 * g);
}
template <int Outputs, int Groups>
GBRL_TARGET_AVX512 inline void store_block_sums(transposed_block& block, const __m512 (&sums)[Outputs][Groups]) {
    for (int d = 0; d < Outputs; ++d)
        for (int g = 0; g < Groups; ++g) _mm512_storeu_ps(block.sums.data() + d * k_predict_block + 16 * g, sums[d][g]);
}

/// Adds trees [first, last) to the block's sums. Outputs > 0 keeps the sums in Outputs x 4
/// registers for the whole range (the common D = 1 .. 4); 0 adds into block.sums tree by tree. Trees
/// that are not packed are walked sample by sample on block.sums, in their place in the order.
template <bool Greedy, int Outputs, int Groups, class Forest>
GBRL_TARGET_AVX512 void add_trees_avx512(const Forest& forest, const feature_view& features, index_t first_tree,
                                         index_t last_tree, index_t begin, index_t count, transposed_block& block) {
    const packed_trees& packed = forest.packed();
    const index_t n_numeric = features.n_numeric();
    const index_t n_outputs = forest.n_outputs();
    const bool has_codes = features.n_categorical() > 0;
    // With Outputs = 0 the one row of registers is a scratch row, loaded and stored per output.
    constexpr int k_rows = Outputs > 0 ? Outputs : 1;
    __m512 sums[k_rows][Groups];
    if constexpr (Outputs > 0) load_block_sums<k_rows, Groups>(block, sums);
    __m512i leaf[Groups];
    for (index_t t = first_tree; t < last_tree; ++t) {
        const int depth = packed.depth(t);
        if (depth < 0) {
            if constexpr (Outputs > 0) store_block_sums<k_rows, Groups>(block, sums);
            for (index_t i = 0; i < count; ++i) {
                const float* values =
                    forest.leaf(t, features.numeric_row(begin + i), has_codes ? features.code_row(begin + i) : nullptr);
                for (index_t d = 0; d < n_outputs; ++d)
                    block.sums[static_cast<std::size_t>(d * k_predict_block + i)] += values[d];
            }
            if constexpr (Outputs > 0) load_block_sums<k_rows, Groups>(block, sums);
            continue;
        }
        packed_leaf_indices<Greedy, Groups>(packed, t, depth, block, n_numeric, leaf);
        if constexpr (Outputs > 0) {
            for (int d = 0; d < Outputs; ++d) add_packed_leaf_values(packed.leaves(t, d), depth, leaf, sums[d]);
        } else {
            for (index_t d = 0; d < n_outputs; ++d) {
                float* row = block.sums.data() + d * k_predict_block;
                for (int g = 0; g < Groups; ++g) sums[0][g] = _mm512_loadu_ps(row + 16 * g);
                add_packed_leaf_values(packed.leaves(t, d), depth, leaf, sums[0]);
                for (int g = 0; g < Groups; ++g) _mm512_storeu_ps(row + 16 * g, sums[0][g]);
            }
        }
    }
    if constexpr (Outputs > 0) store_block_sums<k_rows, Groups>(block, sums);
}

template <bool Greedy, int Groups, class Forest>
void add_trees_with_groups(const Forest& forest, const feature_view& features, index_t first_tree, index_t last_tree,
                           index_t begin, index_t count, transposed_block& block) {
    switch (forest.n_outputs()) {
    case 1:
        add_trees_avx512<Greedy, 1, Groups>(forest, features, first_tree, last_tree, begin, count, block);
        break;
    case 2:
        add_trees_avx512<Greedy, 2, Groups>(forest, features, first_tree, last_tree, begin, count, block);
        break;
    case 3:
        add_trees_avx512<Greedy, 3, Groups>(forest, features, first_tree, last_tree, begin, count, block);
        break;
    case 4:
        add_trees_avx512<Greedy, 4, Groups>(forest, features, first_tree, last_tree, begin, count, block);
        break;
    default:
        // A batch of at most 16 rows (one environment step) keeps up to 8 outputs in registers: a
        // shared actor-critic of 7 actions and a value (MiniGrid) avoids a load and a store per output
        // and tree. Four register groups of 5 or more outputs would not fit the 32 registers.
        if constexpr (Groups == 1) {
            switch (forest.n_outputs()) {
            case 5:
                return add_trees_avx512<Greedy, 5, 1>(forest, features, first_tree, last_tree, begin, count, block);
            case 6:
                return add_trees_avx512<Greedy, 6, 1>(forest, features, first_tree, last_tree, begin, count, block);
            case 7:
                return add_trees_avx512<Greedy, 7, 1>(forest, features, first_tree, last_tree, begin, count, block);
            case 8:
                return add_trees_avx512<Greedy, 8, 1>(forest, features, first_tree, last_tree, begin, count, block);
            default:
                break;
            }
        }
        add_trees_avx512<Greedy, 0, Groups>(forest, features, first_tree, last_tree, begin, count, block);
        break;
    }
}

/// Adds trees [first, last) to the block of samples [begin, end).
template <class Forest>
void predict_block_avx512(const Forest& forest, const feature_view& features, const std::vector<char>& tested,
                          index_t first_tree, index_t last_tree, index_t begin, index_t end, float* predictions,
                          transposed_block& block) {
    constexpr bool greedy = std::is_same_v<Forest, greedy_forest>;
    const index_t n_numeric = features.n_numeric();
    const index_t n_outputs = forest.n_outputs();
    const index_t count = end - begin;
    block.numeric.resize(static_cast<std::size_t>(n_numeric * k_predict_block));
    block.code.resize(static_cast<std::size_t>(features.n_categorical() * k_predict_block));
    block.sums.resize(static_cast<std::size_t>(n_outputs * k_predict_block));
    // Lanes past the end of the batch hold 0 and "unseen": finite, never written back.
    for (index_t f = 0; f < n_numeric; ++f) {
        if (!tested[static_cast<std::size_t>(f)]) continue;
        float* row = block.numeric.data() + f * k_predict_block;
        for (index_t i = 0; i < count; ++i) row[i] = features.numeric(begin + i, f);
        std::fill(row + count, row + k_predict_block, 0.0f);
    }
    for (index_t c = 0; c < features.n_categorical(); ++c) {
        if (!tested[static_cast<std::size_t>(n_numeric + c)]) continue;
        std::int32_t* row = block.code.data() + c * k_predict_block;
        for (index_t i = 0; i < count; ++i) row[i] = features.code(begin + i, c);
        std::fill(row + count, row + k_predict_block, k_unseen_category);
    }
    for (index_t d = 0; d < n_outputs; ++d) {
        float* row = block.sums.data() + d * k_predict_block;
        for (index_t i = 0; i < count; ++i) row[i] = predictions[(begin + i) * n_outputs + d];
        std::fill(row + count, row + k_predict_block, 0.0f);
    }
    if (count <= 16)
        add_trees_with_groups<greedy, 1>(forest, features, first_tree, last_tree, begin, count, block);
    else
        add_trees_with_groups<greedy, k_vector_groups>(forest, features, first_tree, last_tree, begin, count, block);
    for (index_t d = 0; d < n_outputs; ++d)
        for (index_t i = 0; i < count; ++i)
            predictions[(begin + i) * n_outputs + d] = block.sums[static_cast<std::size_t>(d * k_predict_block + i)];
}

/// Batches of at most this many rows take the tree-lane predictor (oblivious forests): its cost per
/// tree and row is a fraction of a 16-lane block's, which costs the same for one row as for 16.
inline constexpr index_t k_tree_lane_rows = 2;

/// Where each of a group's 16 trees has the sample's leaf: its first value's offset in the forest's
/// leaves. The sample's 32-bit values are in `row_register` (16 features or fewer) or at `row`.
GBRL_TARGET_AVX512 inline __m512i tree_lane_leaf_offsets(const tree_lanes::group_view& group, __m512i row_register,
                                                         const std::int32_t* row, bool in_register,
                                                         __m512i n_outputs_lanes) {
    __m512i index = _mm512_setzero_si512();
    for (int level = 0; level < group.depth; ++level) {
        const __m512i feature = _mm512_load_si512(group.feature + level * 16);
        const __m512i value = _mm512_load_si512(group.value + level * 16);
        const __m512i x =
            in_register ? _mm512_permutexvar_epi32(feature, row_register) : _mm512_i32gather_epi32(feature, row, 4);
        const __mmask16 categorical = group.category[level];
        const __mmask16 greater = _mm512_cmp_ps_mask(_mm512_castsi512_ps(x), _mm512_castsi512_ps(value), _CMP_GT_OQ);
        const __mmask16 equal = _mm512_cmpeq_epi32_mask(x, value);
        const auto right = static_cast<__mmask16>((greater & ~categorical) | (equal & categorical));
        const __m512i doubled = _mm512_add_epi32(index, index);
        index = _mm512_mask_add_epi32(doubled, right, doubled, _mm512_set1_epi32(1));
    }
    return _mm512_add_epi32(_mm512_load_si512(group.leaf_base), _mm512_mullo_epi32(index, n_outputs_lanes));
}

/// tree_lane_leaf_offsets, with a prefetch of each of the 16 leaves.
GBRL_TARGET_AVX512 inline __m512i locate_tree_lane_leaves(const tree_lanes::group_view& group, __m512i row_register,
                                                          const std::int32_t* row, bool in_register,
                                                          __m512i n_outputs_lanes, const float* leaves) {
    const __m512i offsets = tree_lane_leaf_offsets(group, row_register, row, in_register, n_outputs_lanes);
    alignas(64) std::int32_t at[16];
    _mm512_store_si512(at, offsets);
    for (const std::int32_t offset : at) _mm_prefetch(reinterpret_cast<const char*>(leaves + offset), _MM_HINT_T0);
    return offsets;
}

/// Adds oblivious trees [first, last) to one sample's n_outputs sums, sixteen trees at a time in the
/// lanes of a register (tree/tree_lanes.hpp): the sample's values are permuted (16 features or
/// fewer) or gathered into the lanes by each lane's feature, compared, and the leaf indices built
/// level by level; each output's 16 leaf values are gathered from the forest's leaves and added to
/// the sum one tree after another, in tree order, as every other predictor adds them.
GBRL_TARGET_AVX512 inline void add_tree_lanes_one_row(const oblivious_forest& forest, const float* numeric,
                                                      const std::int32_t* codes, index_t n_numeric,
                                                      index_t n_categorical, index_t first_tree, index_t last_tree,
                                                      float* sums) {
    const tree_lanes& lanes = forest.lanes();
    const index_t n_outputs = forest.n_outputs();
    const float* leaves = forest.leaf_values().data();
    // The sample as 32-bit lanes: numeric values, then codes.
    const index_t n_features = n_numeric + n_categorical;
    alignas(64) std::int32_t row[k_max_lane_features];
    if (n_numeric > 0) std::memcpy(row, numeric, static_cast<std::size_t>(n_numeric) * sizeof(float));
    if (n_categorical > 0)
        std::memcpy(row + n_numeric, codes, static_cast<std::size_t>(n_categorical) * sizeof(std::int32_t));
    std::fill(row + n_features, row + std::max<index_t>(n_features, 16), 0); // the register's unused lanes
    const bool in_register = n_features <= 16;
    const __m512i row_register = in_register ? _mm512_load_si512(row) : _mm512_setzero_si512();
    const __m512i n_outputs_lanes = _mm512_set1_epi32(static_cast<std::int32_t>(n_outputs));
    alignas(64) float values[16];
    const index_t first_group = first_tree / k_tree_lanes;
    const index_t end_group = (last_tree + k_tree_lanes - 1) / k_tree_lanes;
    // Leaf reads are the accesses no hardware prefetcher foresees: each group's leaves are located
    // and prefetched two groups ahead of their addition.
    __m512i offsets[2] = {_mm512_setzero_si512(), _mm512_setzero_si512()};
    for (index_t g = first_group; g < std::min(end_group, first_group + 2); ++g)
        offsets[g - first_group] =
            locate_tree_lane_leaves(lanes.group(g), row_register, row, in_register, n_outputs_lanes, leaves);
    for (index_t g = first_group; g < end_group; ++g) {
        const __m512i current = offsets[0];
        offsets[0] = offsets[1];
        if (g + 2 < end_group)
            offsets[1] =
                locate_tree_lane_leaves(lanes.group(g + 2), row_register, row, in_register, n_outputs_lanes, leaves);
        const index_t lane_begin = std::max(first_tree, g * k_tree_lanes) - g * k_tree_lanes;
        const index_t lane_end = std::min(last_tree, (g + 1) * k_tree_lanes) - g * k_tree_lanes;
        for (index_t d = 0; d < n_outputs; ++d) {
            const __m512i at = _mm512_add_epi32(current, _mm512_set1_epi32(static_cast<std::int32_t>(d)));
            _mm512_store_ps(values, _mm512_i32gather_ps(at, leaves, 4));
            float sum = sums[d];
            for (index_t k = lane_begin; k < lane_end; ++k) sum += values[k];
            sums[d] = sum;
        }
    }
}

/// The tree-lane predictor for a batch of at most k_tree_lane_rows rows of an oblivious forest.
GBRL_TARGET_AVX512 inline void predict_tree_lanes(const oblivious_forest& forest, const feature_view& features,
                                                  index_t first_tree, index_t last_tree, float* predictions) {
    for (index_t i = 0; i < features.rows(); ++i)
        add_tree_lanes_one_row(forest, features.numeric_row(i),
                               features.n_categorical() > 0 ? features.code_row(i) : nullptr, features.n_numeric(),
                               features.n_categorical(), first_tree, last_tree, predictions + i * forest.n_outputs());
}

/// Whether a batch takes predict_tree_lanes.
template <class Forest> bool takes_tree_lanes(const Forest& forest, const feature_view& features) {
    if constexpr (requires { forest.lanes(); })
        return features.rows() <= k_tree_lane_rows && forest.lanes().addressable() &&
               features.n_numeric() + features.n_categorical() <= k_max_lane_features &&
               forest.lanes().n_trees() == forest.n_trees();
    else
        return false;
}

template <class Forest>
void predict_avx512(const Forest& forest, const feature_view& features, index_t first_tree, index_t last_tree,
                    float* predictions, int n_threads) {
    const index_t rows = features.rows();
    if (takes_tree_lanes(forest, features)) { // an agent's one observation: one thread is enough
        if constexpr (requires { forest.lanes(); })
            predict_tree_lanes(forest, features, first_tree, last_tree, predictions);
        return;
    }
    const std::vector<char> tested = features_tested(forest, first_tree, last_tree, rows, features.n_features());
    const index_t n_blocks = (rows + k_predict_block - 1) / k_predict_block;
    const index_t work = rows * (last_tree - first_tree) * 4;
    parallel_for(0, n_blocks, n_threads, work, [&](index_t block) {
        thread_local transposed_block scratch;
        const index_t begin = block * k_predict_block;
        predict_block_avx512(forest, features, tested, first_tree, last_tree, begin,
                             std::min(rows, begin + k_predict_block), predictions, scratch);
    });
}

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

#endif // GBRL_HAS_AVX512_PREDICT

} // namespace gbrl::detail

#if defined(GBRL_TARGET_AVX512)
#undef GBRL_TARGET_AVX512 // GBRL_HAS_AVX512_PREDICT stays: backend/cpu.hpp and the tests read it
#endif
