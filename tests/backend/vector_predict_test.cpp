// The CPU backend's two predictors on random forests built directly (not grown), so every shape
// occurs: greedy trees with leaves at every depth, trees deeper than the packed layout holds,
// depth-0 trees, categorical conditions and unseen codes, partial blocks, several outputs. The
// AVX-512 predictor must equal the sample-by-sample one bit for bit, and both a naive walk.

#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>

#include <algorithm>
#include <cstdint>
#include <tuple>
#include <vector>

namespace {

using gbrl::index_t;

struct random_batch {
    gbrl::row_matrix numeric;
    gbrl::code_matrix codes;
};

constexpr int k_categories = 5;

gbrl::split_condition random_condition(gbrl::rng& random, int n_numeric, int n_categorical) {
    gbrl::split_condition c;
    c.feature = static_cast<std::int32_t>(random.below(static_cast<std::uint64_t>(n_numeric + n_categorical)));
    if (c.feature < n_numeric)
        c.threshold = static_cast<float>(2 * random.uniform() - 1);
    else
        c.category = static_cast<std::int32_t>(random.below(k_categories));
    return c;
}

std::vector<float> random_leaves(gbrl::rng& random, std::size_t count) {
    std::vector<float> values(count);
    for (float& v : values) v = static_cast<float>(random.uniform() - 0.5);
    return values;
}

/// Breadth-first: a node is a leaf with probability 0.3 below the root, always at max_depth.
gbrl::greedy_tree random_greedy_tree(gbrl::rng& random, int max_depth, int n_numeric, int n_categorical,
                                     int n_outputs) {
    gbrl::greedy_tree tree;
    std::vector<int> depth{0};
    tree.nodes.emplace_back();
    std::int32_t n_leaves = 0;
    for (std::size_t k = 0; k < tree.nodes.size(); ++k) {
        if (depth[k] == max_depth || (depth[k] > 0 && random.uniform() < 0.3)) {
            tree.nodes[k].leaf = n_leaves++;
            continue;
        }
        tree.nodes[k].condition = random_condition(random, n_numeric, n_categorical);
        tree.nodes[k].left = static_cast<std::int32_t>(tree.nodes.size());
        tree.nodes.emplace_back();
        tree.nodes.emplace_back();
        depth.push_back(depth[k] + 1);
        depth.push_back(depth[k] + 1);
    }
    tree.leaf_values = random_leaves(random, static_cast<std::size_t>(n_leaves * n_outputs));
    return tree;
}

gbrl::oblivious_tree random_oblivious_tree(gbrl::rng& random, int depth, int n_numeric, int n_categorical,
                                           int n_outputs) {
    gbrl::oblivious_tree tree;
    for (int l = 0; l < depth; ++l) tree.levels.push_back(random_condition(random, n_numeric, n_categorical));
    tree.leaf_values = random_leaves(random, (std::size_t{1} << depth) * static_cast<std::size_t>(n_outputs));
    return tree;
}

random_batch make_batch(gbrl::rng& random, index_t rows, int n_numeric, int n_categorical) {
    random_batch b{gbrl::row_matrix(rows, n_numeric), gbrl::code_matrix(rows, n_categorical)};
    for (index_t i = 0; i < rows; ++i) {
        for (int f = 0; f < n_numeric; ++f) b.numeric(i, f) = static_cast<float>(2 * random.uniform() - 1);
        for (int c = 0; c < n_categorical; ++c)
            b.codes(i, c) = static_cast<std::int32_t>(random.below(k_categories + 1)) - 1; // -1: unseen
    }
    return b;
}

/// Plain walk of the canonical arrays, one sample and one tree at a time, bias 0.
template <class Forest> gbrl::row_matrix naive_predict(const Forest& forest, const random_batch& b) {
    gbrl::row_matrix out = gbrl::row_matrix::Zero(b.numeric.rows(), forest.n_outputs());
    for (index_t i = 0; i < out.rows(); ++i)
        for (index_t t = 0; t < forest.n_trees(); ++t) {
            const float* leaf = forest.leaf(t, b.numeric.row(i).data(), b.codes.row(i).data());
            for (index_t d = 0; d < out.cols(); ++d) out(i, d) += leaf[d];
        }
    return out;
}

template <class Forest> void check_predictors(const Forest& forest, const random_batch& b) {
    const auto view = gbrl::feature_view::of(b.numeric, b.codes);
    gbrl::row_matrix scalar = gbrl::row_matrix::Zero(b.numeric.rows(), forest.n_outputs());
    gbrl::detail::predict_scalar(forest, view, 0, forest.n_trees(), scalar.data(), 1);
    CHECK(scalar == naive_predict(forest, b));
#if GBRL_HAS_AVX512_PREDICT
    if (!gbrl::detail::avx512_predict_available()) {
        WARN("this processor has no AVX-512: the vectorised predictor is not tested");
        return;
    }
    for (const int threads : {1, 2}) {
        gbrl::row_matrix vectorised = gbrl::row_matrix::Zero(b.numeric.rows(), forest.n_outputs());
        gbrl::detail::predict_avx512(forest, view, 0, forest.n_trees(), vectorised.data(), threads);
        CHECK(vectorised == scalar);
    }
    // A sub-range added onto existing sums, as a cache update does.
    const index_t middle = forest.n_trees() / 2;
    gbrl::row_matrix split = gbrl::row_matrix::Zero(b.numeric.rows(), forest.n_outputs());
    gbrl::detail::predict_avx512(forest, view, 0, middle, split.data(), 1);
    gbrl::detail::predict_avx512(forest, view, middle, forest.n_trees(), split.data(), 1);
    CHECK(split == scalar);
#else
    WARN("this build has no AVX-512 predictor");
#endif
}

} // namespace

TEST_CASE("vectorised greedy prediction equals the sample-by-sample walk bit for bit") {
    gbrl::rng random(11);
    for (const int n_outputs : {1, 3, 4, 5})
        for (const int n_categorical : {0, 2}) {
            const int n_numeric = 6;
            gbrl::greedy_forest forest(n_outputs, n_numeric);
            for (int t = 0; t < 60; ++t)
                forest.append(random_greedy_tree(random, t % 8, n_numeric, n_categorical, n_outputs)); // depth 0..7
            check_predictors(forest, make_batch(random, 203, n_numeric, n_categorical));
        }
}

TEST_CASE("vectorised oblivious prediction equals the sample-by-sample walk bit for bit") {
    gbrl::rng random(12);
    for (const int n_outputs : {1, 3, 4, 5})
        for (const int n_categorical : {0, 2}) {
            const int n_numeric = 6;
            gbrl::oblivious_forest forest(n_outputs, n_numeric);
            for (int t = 0; t < 60; ++t)
                forest.append(random_oblivious_tree(random, t % 8, n_numeric, n_categorical, n_outputs));
            check_predictors(forest, make_batch(random, 203, n_numeric, n_categorical));
        }
}

TEST_CASE("vectorised prediction with categorical features only and a one-row batch") {
    gbrl::rng random(13);
    gbrl::greedy_forest greedy(2, 0);
    gbrl::oblivious_forest oblivious(2, 0);
    for (int t = 0; t < 20; ++t) {
        greedy.append(random_greedy_tree(random, 1 + t % 5, 0, 3, 2));
        oblivious.append(random_oblivious_tree(random, 1 + t % 5, 0, 3, 2));
    }
    for (const index_t rows : {1, 64, 65}) {
        const random_batch b = make_batch(random, rows, 0, 3);
        check_predictors(greedy, b);
        check_predictors(oblivious, b);
    }
}

TEST_CASE("vectorised prediction of batches of at most 16 rows with 1 to 9 outputs") {
    // Up to 16 rows keep up to 8 outputs' sums in registers (a MiniGrid actor-critic's 7 logits and
    // value for 16 environments); 9 outputs take the path through memory.
    gbrl::rng random(15);
    for (int n_outputs = 1; n_outputs <= 9; ++n_outputs) {
        gbrl::greedy_forest greedy(n_outputs, 2);
        gbrl::oblivious_forest oblivious(n_outputs, 2);
        for (int t = 0; t < 40; ++t) {
            greedy.append(random_greedy_tree(random, t % 6, 2, 4, n_outputs));
            oblivious.append(random_oblivious_tree(random, t % 6, 2, 4, n_outputs));
        }
        for (const index_t rows : {1, 7, 16, 17}) {
            const random_batch b = make_batch(random, rows, 2, 4);
            check_predictors(greedy, b);
            check_predictors(oblivious, b);
        }
    }
}

TEST_CASE("packed trees survive a model file round trip") {
    gbrl::rng random(14);
    gbrl::greedy_forest forest(3, 4);
    for (int t = 0; t < 30; ++t) forest.append(random_greedy_tree(random, t % 7, 4, 1, 3));
    const gbrl::greedy_forest rebuilt = gbrl::greedy_forest::from_arrays(
        3, 4, {k_categories}, forest.nodes(), forest.leaf_values(), forest.node_begin(), forest.leaf_begin());
    REQUIRE(rebuilt.packed().bytes() == forest.packed().bytes());
    check_predictors(rebuilt, make_batch(random, 100, 4, 1));
}

TEST_CASE("the tree-lane predictor of one or two rows equals the walk for every tree range and shape") {
    // Batches of at most two rows of an oblivious forest take the tree-lane predictor: trees sixteen
    // to a register, groups whose depth grows as deeper trees join them (so shallower trees get
    // levels that send everything left), ranges that start and end inside a group, more features
    // than a register holds (gathered), categorical lanes beside numeric ones, unseen codes.
    gbrl::rng random(16);
    for (const auto& [n_numeric, n_categorical, n_outputs] :
         {std::tuple{4, 0, 3}, std::tuple{6, 2, 1}, std::tuple{0, 3, 2}, std::tuple{14, 6, 17}}) {
        gbrl::oblivious_forest forest(n_outputs, n_numeric);
        for (int t = 0; t < 70; ++t) // depths 0 to 9, shallow ones first within a group
            forest.append(random_oblivious_tree(random, (t % 16) * 10 / 16, n_numeric, n_categorical, n_outputs));
        INFO(n_numeric << " numeric, " << n_categorical << " categorical, " << n_outputs << " outputs");
        REQUIRE(forest.lanes().n_trees() == forest.n_trees());
        for (const index_t rows : {1, 2}) {
            const random_batch b = make_batch(random, rows, n_numeric, n_categorical);
            check_predictors(forest, b);
#if GBRL_HAS_AVX512_PREDICT
            if (!gbrl::detail::avx512_predict_available()) continue;
            const auto view = gbrl::feature_view::of(b.numeric, b.codes);
            REQUIRE(gbrl::detail::takes_tree_lanes(forest, view));
            for (const index_t first : {0, 1, 15, 16, 17, 40})
                for (const index_t last : {first, first + 1, index_t{32}, index_t{47}, index_t{70}}) {
                    if (last < first) continue;
                    gbrl::row_matrix lanes = gbrl::row_matrix::Constant(rows, n_outputs, 0.25f);
                    gbrl::row_matrix walk = lanes;
                    gbrl::detail::predict_avx512(forest, view, first, last, lanes.data(), 1);
                    gbrl::detail::predict_scalar(forest, view, first, last, walk.data(), 1);
                    INFO("trees [" << first << ", " << last << "), " << rows << " rows");
                    CHECK(lanes == walk);
                }
#endif
        }
        // A forest rebuilt from its arrays (a loaded model) has the same lanes.
        const gbrl::oblivious_forest rebuilt = gbrl::oblivious_forest::from_arrays(
            forest.n_outputs(), forest.n_numeric(), std::vector<std::int32_t>(n_categorical, k_categories),
            forest.conditions(), forest.leaf_values(), forest.level_begin(), forest.leaf_begin());
        REQUIRE(rebuilt.lanes().n_trees() == forest.n_trees());
        for (gbrl::index_t g = 0; g < (forest.n_trees() + 15) / 16; ++g) {
            const auto a = forest.lanes().group(g);
            const auto c = rebuilt.lanes().group(g);
            REQUIRE(a.depth == c.depth);
            CHECK(std::equal(a.feature, a.feature + 16 * a.depth, c.feature));
            CHECK(std::equal(a.value, a.value + 16 * a.depth, c.value));
            CHECK(std::equal(a.category, a.category + a.depth, c.category));
            CHECK(std::equal(a.leaf_base, a.leaf_base + 16, c.leaf_base));
        }
        const random_batch b = make_batch(random, 1, n_numeric, n_categorical);
        check_predictors(rebuilt, b);
    }
}
