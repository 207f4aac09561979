#pragma once
// Supervised boosting: fit an ensemble to targets with the MultiRMSE loss, through the same step()
// and prediction cache the RL trainers use.

#include "gbrl/boosting/ensemble.hpp"
#include "gbrl/boosting/multi_rmse.hpp"
#include "gbrl/core/rng.hpp"

#include <functional>
#include <numeric>
#include <span>
#include <vector>

namespace gbrl {

/// What the progress callback receives after each tree.
struct fit_progress {
    index_t iteration = 0; ///< 0-based index of the tree just added in this fit
    double train_rmse = 0; ///< over the whole training set, from the cache
};

struct fit_settings {
    index_t iterations = 100; ///< trees to add
    index_t batch_size = 0;   ///< 0: every tree sees every sample; else minibatches of a reshuffled order
    std::function<void(const fit_progress&)> on_tree; ///< optional, called after each tree
};

/// Fits the ensemble to targets Y (rows x D). A fresh ensemble (no trees) first gets bias = mean(Y);
/// one with trees keeps boosting from where it is. Returns the training RMSE after each tree.
/// \tparam Ensemble an ensemble<...>.
template <class Ensemble>
std::vector<double> fit(Ensemble& model, const matrix_cref& numeric, const code_cref& codes, const matrix_cref& targets,
                        const fit_settings& settings) {
    const index_t rows = numeric.cols() == 0 ? codes.rows() : numeric.rows();
    detail::require<shape_error>(rows > 0, "fit: the training set is empty"); // else the bias is 0 / 0
    detail::require_finite_matrix(targets, rows, model.n_outputs(), "targets");
    detail::require(settings.iterations >= 0, "iterations must be >= 0, got ", settings.iterations);
    detail::require(settings.batch_size >= 0 && settings.batch_size <= rows, "batch_size must be in [0, ", rows,
                    "], got ", settings.batch_size);
    prediction_cache cache = model.make_cache(numeric, codes); // validates the observations first
    if (model.n_trees() == 0) {
        model.set_bias(multi_rmse::initial_bias(targets));
        cache = model.make_cache(numeric, codes);
    }
    std::vector<std::int32_t> order(static_cast<std::size_t>(rows));
    std::iota(order.begin(), order.end(), 0);
    rng random(model.settings().seed);
    std::size_t next = order.size(); // forces a shuffle before the first minibatch
    row_matrix gradients;
    row_matrix batch_numeric;
    code_matrix batch_codes;
    std::vector<double> history;
    history.reserve(static_cast<std::size_t>(settings.iterations));

    // Full-batch fits step on the same observations every time: their numeric bins are made once.
    const feature_view whole = feature_view::of(cache.numeric(), cache.codes());
    const binned_matrix whole_numeric_bins =
        settings.batch_size == 0 && settings.iterations > 0 ? model.bin_numeric_features(whole) : binned_matrix{};
    for (index_t it = 0; it < settings.iterations; ++it) {
        if (settings.batch_size == 0) {
            multi_rmse::gradients(cache.predictions(), targets, order, gradients);
            model.step(whole, whole_numeric_bins, gradients);
        } else {
            const auto batch = static_cast<std::size_t>(settings.batch_size);
            if (next + batch > order.size()) {
                shuffle(std::span<std::int32_t>(order), random);
                next = 0;
            }
            const std::span<const std::int32_t> rows_of_batch(order.data() + next, batch);
            next += batch;
            batch_numeric.resize(settings.batch_size, cache.numeric().cols());
            batch_codes.resize(settings.batch_size, cache.codes().cols());
            for (std::size_t k = 0; k < batch; ++k) {
                batch_numeric.row(static_cast<index_t>(k)) = cache.numeric().row(rows_of_batch[k]);
                batch_codes.row(static_cast<index_t>(k)) = cache.codes().row(rows_of_batch[k]);
            }
            multi_rmse::gradients(cache.predictions(), targets, rows_of_batch, gradients);
            model.step(feature_view::of(batch_numeric, batch_codes), gradients);
        }
        model.update(cache);
        history.push_back(multi_rmse::loss(cache.predictions(), targets));
        if (settings.on_tree) settings.on_tree({it, history.back()});
    }
    return history;
}

/// Numeric observations only.
template <class Ensemble>
std::vector<double> fit(Ensemble& model, const matrix_cref& numeric, const matrix_cref& targets,
                        const fit_settings& settings) {
    return fit(model, numeric, code_matrix(numeric.rows(), 0), targets, settings);
}

/// Categorical strings, interned into the model's dictionary.
template <class Ensemble>
std::vector<double> fit(Ensemble& model, const matrix_cref& numeric, const string_matrix& strings,
                        const matrix_cref& targets, const fit_settings& settings) {
    return fit(model, numeric, model.categories().encode(strings, unseen_category::add), targets, settings);
}

} // namespace gbrl
