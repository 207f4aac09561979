#pragma once
// What a tree saw when it was grown: how many training rows reached each node (its cover) and the
// gain of each split. Path-dependent SHAP weighs a node's children by their covers, and importances
// sum the gains, so both are recorded at growth time and stored with the trees. Trees loaded from
// files written before they were recorded carry k_unrecorded_cover instead.

#include "gbrl/core/config.hpp"
#include "gbrl/core/error.hpp"

#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

namespace gbrl {

/// The cover of every node of a tree whose statistics were not recorded.
inline constexpr float k_unrecorded_cover = -1.0f;

/// A split's gain as stored: the scan's double, clamped to the float range so that a saved model
/// never holds an infinite gain (one definition for the host's learners and the device's).
GBRL_HOST_DEVICE inline float recorded_gain(double gain) {
    constexpr double largest = 3.4028234663852886e38; // FLT_MAX
    return static_cast<float>(gain > largest ? largest : gain < -largest ? -largest : gain);
}

namespace detail {

/// Checks one tree's saved statistics: either all covers k_unrecorded_cover and all gains 0, or all
/// covers finite and >= 0 and all gains finite.
inline void check_tree_statistics(std::span<const float> covers, std::span<const float> gains, index_t tree) {
    if (covers.empty()) return;
    const bool unrecorded = covers.front() == k_unrecorded_cover;
    for (std::size_t k = 0; k < covers.size(); ++k) {
        if (unrecorded) {
            require<model_file_error>(covers[k] == k_unrecorded_cover, "tree ", tree,
                                      " has covers for some nodes and not for others");
        } else {
            require<model_file_error>(std::isfinite(covers[k]) && covers[k] >= 0, "tree ", tree, " has a cover of ",
                                      covers[k]);
        }
    }
    for (std::size_t k = 0; k < gains.size(); ++k) {
        require<model_file_error>(std::isfinite(gains[k]), "tree ", tree, " has a split gain of ", gains[k]);
        if (unrecorded) require<model_file_error>(gains[k] == 0, "tree ", tree, " has split gains but no covers");
    }
}

/// A tree's statistics as given by a learner, or the unrecorded marker when it gave none.
inline void append_statistics(std::vector<float>& all, const std::vector<float>& tree_values, std::size_t count,
                              float unrecorded, const char* what) {
    require<value_error>(tree_values.empty() || tree_values.size() == count, "a tree gives ", tree_values.size(), " ",
                         what, " for ", count, " entries");
    if (tree_values.empty())
        all.insert(all.end(), count, unrecorded);
    else
        all.insert(all.end(), tree_values.begin(), tree_values.end());
}

} // namespace detail
} // namespace gbrl
