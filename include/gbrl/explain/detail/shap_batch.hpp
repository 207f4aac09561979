#pragma once
// What both SHAP algorithms share around the per-tree work: checking the input against the model,
// and the parallel loop over blocks of samples, each block taking every tree of the range in order,
// so that a block's trees are read once for all its samples and every sum has a fixed order.

#include "gbrl/boosting/ensemble.hpp"
#include "gbrl/core/error.hpp"
#include "gbrl/core/threading.hpp"
#include "gbrl/data/feature_view.hpp"
#include "gbrl/explain/shap_values.hpp"

#include <algorithm>
#include <cstdint>
#include <vector>

namespace gbrl::detail {

/// Samples per block: enough that a block reads the trees once for many samples (10,000 depth-4
/// trees are megabytes, past the L2 cache), few enough that two threads get several blocks each.
inline constexpr index_t k_shap_block_rows = 32;

inline void check_tree_range(tree_range range, index_t n_trees, const char* what) {
    detail::require(range.first >= 0 && range.first <= range.last && range.last <= n_trees, what, ": tree range [",
                    range.first, ", ", range.last, ") is not inside the ", n_trees, " trees");
}

/// Throws unless the view has the model's columns, finite numbers and known codes (or unseen ones,
/// which take the "not equal" branch as in predict).
template <class Model> void check_model_input(const Model& model, const feature_view& features, const char* what) {
    const ensemble_settings& settings = model.settings();
    std::vector<std::int32_t> sizes(static_cast<std::size_t>(settings.n_categorical));
    for (int c = 0; c < settings.n_categorical; ++c) sizes[static_cast<std::size_t>(c)] = model.categories().size(c);
    features.validate(settings.n_numeric, settings.n_categorical, sizes.data(), true, what);
}

/// Calls block(first, last, sums) for consecutive blocks of the rows of out, in parallel, where sums
/// is (last - first) x n_features x n_outputs doubles, zeroed, in shap_values' layout; the block adds
/// its rows' SHAP values into it, and they are stored in out as floats.
/// \param work_per_row the caller's estimate of one row's operations, for parallel_for's threshold.
template <class Block> void shap_in_blocks(shap_values& out, int n_threads, index_t work_per_row, Block&& block) {
    const index_t rows = out.n_samples();
    const index_t per_row = out.n_features() * out.n_outputs();
    const index_t n_blocks = (rows + k_shap_block_rows - 1) / k_shap_block_rows;
    float* values = out.data().data();
    parallel_for(0, n_blocks, n_threads, rows * work_per_row, [&](index_t b) {
        const index_t first = b * k_shap_block_rows;
        const index_t last = std::min(rows, first + k_shap_block_rows);
        std::vector<double> sums(static_cast<std::size_t>((last - first) * per_row), 0.0);
        block(first, last, sums.data());
        for (std::size_t k = 0; k < sums.size(); ++k)
            values[static_cast<std::size_t>(first * per_row) + k] = static_cast<float>(sums[k]);
    });
}

} // namespace gbrl::detail
