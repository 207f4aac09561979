// One-row prediction of an oblivious ensemble (an agent acting on one observation): the tree-lane
// predictor (16 trees to a register, backend/detail/vector_predict.hpp) against the 16-sample block
// predictor it replaced for batches of one or two rows, in the same process, on random forests of K
// depth-4 trees built directly. Medians of repeated calls, taken round-robin; both give the same
// sums bit for bit (checked).
//
//   gbrl_bench_one_row [--repetitions R]
#include <gbrl/backend/detail/vector_predict.hpp>
#include <gbrl/core/rng.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace {

using gbrl::index_t;

gbrl::oblivious_forest random_forest(index_t trees, int n_numeric, int n_outputs, gbrl::rng& random) {
    gbrl::oblivious_forest forest(n_outputs, n_numeric);
    for (index_t t = 0; t < trees; ++t) {
        gbrl::oblivious_tree tree;
        for (int l = 0; l < 4; ++l)
            tree.levels.push_back({static_cast<std::int32_t>(random.below(static_cast<std::uint64_t>(n_numeric))),
                                   static_cast<float>(2 * random.uniform() - 1), -1});
        tree.leaf_values.resize(16 * static_cast<std::size_t>(n_outputs));
        for (float& v : tree.leaf_values) v = static_cast<float>(0.01 * (random.uniform() - 0.5));
        forest.append(tree);
    }
    return forest;
}

double median(std::vector<double> values) {
    std::sort(values.begin(), values.end());
    return values[values.size() / 2];
}

} // namespace

int main(int argc, char** argv) {
#if GBRL_HAS_AVX512_PREDICT
    if (!gbrl::detail::avx512_predict_available()) {
        std::printf("this processor has no AVX-512: neither predictor runs\n");
        return 0;
    }
    const int repetitions = argc > 2 && std::strcmp(argv[1], "--repetitions") == 0 ? std::atoi(argv[2]) : 51;
    std::printf("| features | outputs | trees | block predictor (us) | tree lanes (us) | ns per tree | ratio |\n");
    std::printf("|---|---|---|---|---|---|---|\n");
    gbrl::rng random(7);
    for (const auto& [n_numeric, n_outputs] : {std::pair{4, 3}, std::pair{20, 3}, std::pair{8, 8}})
        for (const index_t trees : {index_t{1000}, index_t{10000}, index_t{75000}}) {
            const gbrl::oblivious_forest forest = random_forest(trees, n_numeric, n_outputs, random);
            gbrl::row_matrix x(1, n_numeric);
            for (int f = 0; f < n_numeric; ++f) x(0, f) = static_cast<float>(2 * random.uniform() - 1);
            const auto view = gbrl::feature_view::of(x);
            const std::vector<char> tested(static_cast<std::size_t>(n_numeric), 1);
            gbrl::detail::transposed_block scratch;
            std::vector<float> block(static_cast<std::size_t>(n_outputs)), lanes(block.size());
            std::vector<double> block_seconds, lane_seconds;
            for (int r = 0; r < repetitions; ++r) {
                std::fill(block.begin(), block.end(), 0.0f);
                auto start = std::chrono::steady_clock::now();
                gbrl::detail::predict_block_avx512(forest, view, tested, 0, trees, 0, 1, block.data(), scratch);
                block_seconds.push_back(
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
                std::fill(lanes.begin(), lanes.end(), 0.0f);
                start = std::chrono::steady_clock::now();
                gbrl::detail::predict_tree_lanes(forest, view, 0, trees, lanes.data());
                lane_seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
                if (lanes != block) {
                    std::printf("the two predictors differ\n");
                    return 1;
                }
            }
            const double b = median(block_seconds), l = median(lane_seconds);
            std::printf("| %d | %d | %lld | %.1f | %.1f | %.2f | %.2f |\n", n_numeric, n_outputs,
                        static_cast<long long>(trees), b * 1e6, l * 1e6, l * 1e9 / static_cast<double>(trees), b / l);
        }
    return 0;
#else
    (void)argc, (void)argv;
    std::printf("this build has no AVX-512 predictor\n");
    return 0;
#endif
}
