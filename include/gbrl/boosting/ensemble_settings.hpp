#pragma once
// Run-time settings of an ensemble.

#include "gbrl/boosting/learning_rate.hpp"
#include "gbrl/learners/tree_settings.hpp"

#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

namespace gbrl {

/// Most outputs (D) an ensemble may have. Each leaf stores D floats and each sample D gradients; the
/// bound keeps a model file's n_outputs from asking for gigabytes before anything else is read.
inline constexpr int k_max_outputs = 1 << 16;
/// Most features (numeric plus categorical) an ensemble may have. Observations are dense rows, so a
/// wider model would need more than 4 MB per sample; the bound keeps the per-feature weights and
/// tables of a model file small.
inline constexpr int k_max_features = 1 << 20;
/// Most threads a setting may ask for. More than any machine's hardware threads: a larger value is a
/// damaged file or a typo, not a choice, so it is rejected rather than clamped (a clamped setting
/// would make a loaded model differ from the saved one).
inline constexpr int k_max_threads = 1024;

struct ensemble_settings {
    int n_outputs = 1;     ///< D: outputs of every tree
    int n_numeric = 0;     ///< numeric feature columns
    int n_categorical = 0; ///< categorical feature columns
    tree_settings tree;
    /// Learning-rate slices; they must cover [0, n_outputs) without overlap. Empty: one constant slice
    /// of rate 0.1 over all outputs.
    std::vector<lr_slice> learning_rates;
    /// One weight >= 0 per feature (numeric first); empty: all 1.
    std::vector<double> feature_weights;
    int n_threads = 0;      ///< 0: all the machine's (OpenMP) threads
    std::uint64_t seed = 0; ///< minibatch order of supervised fits

    /// The slices actually used (the default one where none are given).
    [[nodiscard]] std::vector<lr_slice> effective_slices() const {
        if (!learning_rates.empty()) return learning_rates;
        return {lr_slice{0, n_outputs, lr_schedule{}}};
    }
    /// The weights actually used.
    [[nodiscard]] std::vector<double> effective_weights() const {
        if (!feature_weights.empty()) return feature_weights;
        return std::vector<double>(static_cast<std::size_t>(n_numeric + n_categorical), 1.0);
    }

    /// Throws value_error or shape_error. The sizes are checked first, each on its own, so nothing
    /// below (the sum of the feature counts, the slices' per-output table) overflows or allocates much.
    void validate() const {
        detail::require(n_outputs >= 1, "n_outputs must be >= 1, got ", n_outputs);
        detail::require(n_outputs <= k_max_outputs, "n_outputs must be at most ", k_max_outputs, ", got ", n_outputs);
        detail::require(n_numeric >= 0 && n_categorical >= 0 && (n_numeric > 0 || n_categorical > 0),
                        "the model needs at least one feature; got ", n_numeric, " numeric and ", n_categorical,
                        " categorical");
        detail::require(n_numeric <= k_max_features && n_categorical <= k_max_features - n_numeric,
                        "the model may have at most ", k_max_features, " features; got ", n_numeric, " numeric and ",
                        n_categorical, " categorical");
        detail::require(n_threads >= 0, "n_threads must be >= 0, got ", n_threads);
        detail::require(n_threads <= k_max_threads, "n_threads must be at most ", k_max_threads, ", got ", n_threads);
        tree.validate();
        detail::validate_slices(effective_slices(), n_outputs);
        detail::require<shape_error>(feature_weights.empty() ||
                                         feature_weights.size() == static_cast<std::size_t>(n_numeric + n_categorical),
                                     "feature_weights has ", feature_weights.size(), " values, the model has ",
                                     n_numeric + n_categorical, " features");
        for (std::size_t f = 0; f < feature_weights.size(); ++f)
            detail::require(std::isfinite(feature_weights[f]) && feature_weights[f] >= 0, "feature weight ", f, " is ",
                            feature_weights[f], "; weights must be finite and >= 0");
    }

    friend bool operator==(const ensemble_settings&, const ensemble_settings&) = default;
    NLOHMANN_DEFINE_TYPE_INTRUSIVE_WITH_DEFAULT(ensemble_settings, n_outputs, n_numeric, n_categorical, tree,
                                                learning_rates, feature_weights, n_threads, seed)
};

} // namespace gbrl
