#pragma once
// Run-time settings of tree growth.

#include "gbrl/core/config.hpp"
#include "gbrl/core/error.hpp"

#include <nlohmann/json.hpp>

namespace gbrl {

struct tree_settings {
    int max_depth = 4;                      ///< 1 .. k_max_tree_depth
    int n_bins = 256;                       ///< most split thresholds per numeric feature, 1 .. k_max_bins
    index_t min_data_in_leaf = 0;           ///< samples each side of a split needs (an empty side is never a split)
    index_t max_categorical_candidates = 0; ///< (feature, category) candidates kept; 0: n_categorical * n_bins

    void validate() const {
        detail::require(max_depth >= 1 && max_depth <= k_max_tree_depth, "max_depth must be in [1, ", k_max_tree_depth,
                        "], got ", max_depth);
        detail::require(n_bins >= 1 && n_bins <= k_max_bins, "n_bins must be in [1, ", k_max_bins, "], got ", n_bins);
        detail::require(min_data_in_leaf >= 0, "min_data_in_leaf must be >= 0, got ", min_data_in_leaf);
        detail::require(max_categorical_candidates >= 0, "max_categorical_candidates must be >= 0, got ",
                        max_categorical_candidates);
    }

    /// The (feature, category) candidates a batch keeps: max_categorical_candidates, or
    /// n_categorical * n_bins where that is 0.
    [[nodiscard]] index_t categorical_candidates(index_t n_categorical) const {
        return max_categorical_candidates > 0 ? max_categorical_candidates : n_categorical * n_bins;
    }

    friend bool operator==(const tree_settings&, const tree_settings&) = default;
    NLOHMANN_DEFINE_TYPE_INTRUSIVE_WITH_DEFAULT(tree_settings, max_depth, n_bins, min_data_in_leaf,
                                                max_categorical_candidates)
};

} // namespace gbrl
