#pragma once
// Global feature importances of a trained ensemble: how often each feature is split on, the total
// gain of those splits (what the trees saw when grown: needs recorded growth statistics), and the
// mean absolute SHAP value per feature and output over a batch.

#include "gbrl/boosting/ensemble.hpp"
#include "gbrl/core/error.hpp"
#include "gbrl/explain/shap_values.hpp"
#include "gbrl/tree/tree_splits.hpp"

#include <cmath>
#include <vector>

namespace gbrl {

/// Per feature of the unified index space ([0, n_numeric) numeric, then categorical).
struct split_importance {
    std::vector<index_t> split_count; ///< splits on the feature (an oblivious level counts once)
    std::vector<double> total_gain;   ///< summed recorded gain of those splits (the criterion's gain)
};

/// Counts and gains over trees [range.first, range.last). Gain needs growth statistics: a tree in the
/// range without them (from a version 1 model file) is an error naming it, unless gains are not
/// wanted.
enum class importance_gains { required, skipped };

template <class Forest>
split_importance split_importances(const Forest& forest, index_t n_features, tree_range range,
                                   importance_gains gains = importance_gains::required) {
    detail::require<value_error>(range.first >= 0 && range.first <= range.last && range.last <= forest.n_trees(),
                                 "tree range [", range.first, ", ", range.last, ") is not inside the ",
                                 forest.n_trees(), " trees");
    split_importance out{std::vector<index_t>(static_cast<std::size_t>(n_features), 0),
                         std::vector<double>(static_cast<std::size_t>(n_features), 0.0)};
    for (index_t t = range.first; t < range.last; ++t) {
        detail::require<value_error>(gains == importance_gains::skipped || forest.has_statistics(t), "tree ", t,
                                     " has no recorded growth statistics (a model file of version 1), so its split "
                                     "gains are unknown; ask for split counts only (importance_gains::skipped)");
        for_each_split(forest, t, [&](const split_condition& condition, float gain) {
            const auto f = static_cast<std::size_t>(condition.feature);
            ++out.split_count[f];
            out.total_gain[f] += gain;
        });
    }
    return out;
}

/// Split counts and gains of the model's trees in range.
template <class Ensemble>
split_importance split_importances(const Ensemble& model, tree_range range,
                                   importance_gains gains = importance_gains::required) requires requires {
    model.forest();
}
{ return split_importances(model.forest(), model.settings().n_numeric + model.settings().n_categorical, range, gains); }

/// Mean |SHAP| per (feature, output) over the batch's samples: n_features x n_outputs.
inline row_matrix mean_absolute_shap(const shap_values& values) {
    detail::require<value_error>(values.n_samples() > 0, "mean |SHAP| of an empty batch");
    Eigen::MatrixXd sums = Eigen::MatrixXd::Zero(values.n_features(), values.n_outputs());
    for (index_t i = 0; i < values.n_samples(); ++i)
        for (index_t f = 0; f < values.n_features(); ++f)
            for (index_t d = 0; d < values.n_outputs(); ++d) sums(f, d) += std::abs(double{values(i, f, d)});
    return (sums / static_cast<double>(values.n_samples())).cast<float>();
}

} // namespace gbrl
