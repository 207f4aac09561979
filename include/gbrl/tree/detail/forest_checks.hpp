#pragma once
// Checks shared by the forests' loaders: a saved forest is trusted only after these pass.

#include "gbrl/core/error.hpp"
#include "gbrl/tree/split_condition.hpp"

#include <cmath>
#include <cstdint>
#include <vector>

namespace gbrl {
namespace detail {

/// Checks one condition against the model's features and dictionary.
inline void check_condition(const split_condition& condition, index_t n_numeric,
                            const std::vector<std::int32_t>& category_counts, index_t tree) {
    const auto n_features = n_numeric + static_cast<index_t>(category_counts.size());
    require<model_file_error>(condition.feature >= 0 && condition.feature < n_features, "tree ", tree,
                              " splits on feature ", condition.feature, " but the model has ", n_features);
    if (condition.feature < n_numeric)
        require<model_file_error>(std::isfinite(condition.threshold), "tree ", tree, " has a threshold of ",
                                  condition.threshold);
    else
        require<model_file_error>(condition.category >= 0 &&
                                      condition.category <
                                          category_counts[static_cast<std::size_t>(condition.feature - n_numeric)],
                                  "tree ", tree, " splits on category code ", condition.category,
                                  ", which the category dictionary of feature ", condition.feature, " does not have");
}

/// Checks tree offsets: start at 0, never decrease, end at the array's size.
inline void check_offsets(const std::vector<index_t>& begin, std::size_t size, const char* what) {
    require<model_file_error>(!begin.empty() && begin.front() == 0 && begin.back() == static_cast<index_t>(size),
                              "the ", what, " offsets do not cover the ", what, " array");
    for (std::size_t t = 1; t < begin.size(); ++t)
        require<model_file_error>(begin[t] >= begin[t - 1], "the ", what, " offsets decrease at tree ", t - 1);
}

inline void check_leaf_values(const std::vector<float>& values) {
    for (std::size_t k = 0; k < values.size(); ++k)
        require<model_file_error>(std::isfinite(values[k]), "leaf value ", k, " is ", values[k]);
}

} // namespace detail
} // namespace gbrl
