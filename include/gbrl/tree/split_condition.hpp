#pragma once
// One decision of a tree: numeric "x[f] > threshold" or categorical "code[c] == category" goes right.

#include "gbrl/core/config.hpp"

#include <cstdint>

namespace gbrl {

/// feature is in the unified index space: [0, n_numeric) numeric, then categorical.
struct split_condition {
    std::int32_t feature = 0;
    float threshold = 0;        ///< numeric: right when x > threshold
    std::int32_t category = -1; ///< categorical: right when code == category (never k_unseen_category)

    /// True when the sample given by its numeric row and code row goes right.
    GBRL_HOST_DEVICE bool goes_right(const float* numeric_row, const std::int32_t* code_row,
                                     std::int32_t n_numeric) const {
        return feature < n_numeric ? numeric_row[feature] > threshold : code_row[feature - n_numeric] == category;
    }

    friend bool operator==(const split_condition&, const split_condition&) = default;
};

} // namespace gbrl
