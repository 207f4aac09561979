#pragma once
// The gradient-boosted ensemble: theta(x) = bias + sum over trees t of leaf_t(x), where each leaf
// stores its final contribution -lr_d(t) * (leaf rule's value)[d] (GBRL, Algorithm 1).

#include "gbrl/backend/cpu.hpp"
#include "gbrl/boosting/ensemble_lineage.hpp"
#include "gbrl/boosting/ensemble_settings.hpp"
#include "gbrl/boosting/prediction_cache.hpp"
#include "gbrl/data/binned_matrix.hpp"
#include "gbrl/data/category_dictionary.hpp"
#include "gbrl/data/feature_view.hpp"
#include "gbrl/data/quantile.hpp"
#include "gbrl/leaf/mean_gradient.hpp"
#include "gbrl/learners/tree_learner.hpp"

#include <cmath>
#include <limits>
#include <span>
#include <utility>
#include <vector>

namespace gbrl {

/// Trees [first, last) of an ensemble.
struct tree_range {
    index_t first = 0;
    index_t last = 0;
};

/// A gradient-boosted tree ensemble with D outputs, grown one tree per step on per-sample gradients.
/// \tparam Learner models tree_learner (greedy<Criterion> or oblivious<Criterion>).
/// \tparam Generator models candidate_generator (quantile or uniform).
/// \tparam Leaf models leaf_rule (mean_gradient).
/// \tparam Backend models backend (cpu; cuda where gbrl::cuda is linked).
template <tree_learner Learner, candidate_generator Generator = quantile, leaf_rule Leaf = mean_gradient,
          backend Backend = cpu>
class ensemble {
  public:
    using learner_type = Learner;
    using criterion_type = typename Learner::criterion;
    using generator_type = Generator;
    using leaf_rule_type = Leaf;
    using backend_type = Backend;
    using forest_type = typename Learner::forest_type;
    using tree_type = typename Learner::tree_type;

    /// A new ensemble with no trees and a zero bias. Throws value_error or shape_error on bad settings.
    explicit ensemble(ensemble_settings settings)
        : settings_(validated(std::move(settings))), bias_(output_vector::Zero(settings_.n_outputs)),
          categories_(settings_.n_categorical), forest_(settings_.n_outputs, settings_.n_numeric) {
        cache_derived_settings();
    }

    /// An ensemble restored from its parts (what a model file holds); every part is checked.
    ensemble(ensemble_settings settings, output_vector bias, category_dictionary categories, forest_type forest)
        : ensemble(std::move(settings)) {
        set_bias(bias);
        detail::require<shape_error>(categories.n_features() == settings_.n_categorical, "the category dictionary has ",
                                     categories.n_features(), " features, the model has ", settings_.n_categorical);
        detail::require<shape_error>(forest.n_outputs() == settings_.n_outputs &&
                                         forest.n_numeric() == settings_.n_numeric,
                                     "the forest's shape disagrees with the settings");
        categories_ = std::move(categories);
        forest_ = std::move(forest);
        lineage_.set_trees(n_trees());
    }

    [[nodiscard]] const ensemble_settings& settings() const { return settings_; }
    /// Threads for fitting and predicting (0: all the machine's), a run-time choice: model files do not
    /// store it, and results are bit-identical for any count.
    void set_n_threads(int n_threads) {
        detail::require(n_threads >= 0 && n_threads <= k_max_threads, "n_threads must be in [0, ", k_max_threads,
                        "], got ", n_threads);
        settings_.n_threads = n_threads;
    }
    [[nodiscard]] index_t n_trees() const { return forest_.n_trees(); }
    [[nodiscard]] int n_outputs() const { return settings_.n_outputs; }
    [[nodiscard]] const forest_type& forest() const { return forest_; }
    [[nodiscard]] const category_dictionary& categories() const { return categories_; }
    /// The dictionary, for encoding categorical strings once up front (see step's code overload).
    category_dictionary& categories() { return categories_; }
    [[nodiscard]] const output_vector& bias() const { return bias_; }
    void set_bias(const output_vector& bias) {
        detail::require<shape_error>(bias.size() == settings_.n_outputs, "bias has ", bias.size(),
                                     " values, the model has ", settings_.n_outputs, " outputs");
        for (index_t d = 0; d < bias.size(); ++d) detail::require(std::isfinite(bias[d]), "bias ", d, " is ", bias[d]);
        bias_ = bias;
        lineage_.restart(n_trees()); // every cache made before holds the old bias
    }

    /// Learning rate of output d for the tree with index `tree`.
    [[nodiscard]] double learning_rate(index_t tree, int output) const {
        detail::require(output >= 0 && output < settings_.n_outputs, "output ", output, " is not one of the ",
                        settings_.n_outputs, " outputs");
        return slices_[static_cast<std::size_t>(slice_of_output_[static_cast<std::size_t>(output)])].schedule.at(tree);
    }

    /// Adds one tree fit on per-sample gradients G (rows x D) of the observations; returns its index.
    index_t step(const matrix_cref& numeric, const matrix_cref& gradients) {
        return step(feature_view::of(numeric), gradients);
    }
    /// Observations with categorical codes from categories().
    index_t step(const matrix_cref& numeric, const code_cref& codes, const matrix_cref& gradients) {
        return step(feature_view::of(numeric, codes), gradients);
    }
    /// Observations with categorical strings; categories not yet in the dictionary are added, but only
    /// if the step succeeds (a rejected step leaves the ensemble as it was).
    index_t step(const matrix_cref& numeric, const string_matrix& strings, const matrix_cref& gradients) {
        category_dictionary staged = categories_;
        const code_matrix codes = staged.encode(strings, unseen_category::add);
        std::swap(categories_, staged);
        try {
            return step(feature_view::of(numeric, codes), gradients);
        } catch (...) {
            std::swap(categories_, staged);
            throw;
        }
    }
    /// Advanced: observations as a view whose storage the caller keeps alive for the call.
    index_t step(const feature_view& features, const matrix_cref& gradients) {
        validate_features(features, false, "step");
        // Device seam: a backend that grows this kind of tree wholly on the device (cuda:
        // oblivious and greedy trees of the device criteria and generators) bins the batch itself.
        if constexpr (requires {
                          Backend::template grows_on_device<Learner, Generator, Leaf>(features, settings_.tree,
                                                                                      settings_.n_outputs);
                      })
            if (Backend::template grows_on_device<Learner, Generator, Leaf>(features, settings_.tree,
                                                                            settings_.n_outputs))
                return grow_on_device_and_append(features, gradients, features.rows());
        return grow_and_append(features, bin_numeric<Generator>(features, settings_.tree.n_bins, settings_.n_threads),
                               gradients);
    }

    /// Numeric bins of a batch for several steps on the same observations (a full-batch supervised
    /// fit): thresholds depend on the observations alone, so they need not be computed per tree.
    [[nodiscard]] binned_matrix bin_numeric_features(const feature_view& features) const {
        validate_features(features, false, "bin_numeric_features");
        return bin_numeric<Generator>(features, settings_.tree.n_bins, settings_.n_threads);
    }
    /// A step on observations whose numeric bins came from bin_numeric_features of the same view;
    /// the tree is the one step(features, gradients) would grow.
    index_t step(const feature_view& features, const binned_matrix& numeric_bins, const matrix_cref& gradients) {
        validate_features(features, false, "step");
        detail::require<shape_error>(numeric_bins.rows == features.rows() &&
                                         numeric_bins.n_numeric == features.n_numeric() &&
                                         numeric_bins.n_categorical == features.n_categorical(),
                                     "step: the numeric bins were made for another batch");
        return grow_and_append(features, numeric_bins, gradients);
    }

    /// bias + every tree, rows x D.
    [[nodiscard]] row_matrix predict(const matrix_cref& numeric) const {
        return predict(feature_view::of(numeric), {0, n_trees()});
    }
    [[nodiscard]] row_matrix predict(const matrix_cref& numeric, const code_cref& codes) const {
        return predict(feature_view::of(numeric, codes), {0, n_trees()});
    }
    /// Categories the dictionary does not know take the "not equal" branch of every split.
    [[nodiscard]] row_matrix predict(const matrix_cref& numeric, const string_matrix& strings) const {
        const code_matrix codes = categories_.lookup(strings);
        return predict(feature_view::of(numeric, codes), {0, n_trees()});
    }
    /// bias + trees [range.first, range.last).
    [[nodiscard]] row_matrix predict(const matrix_cref& numeric, tree_range range) const {
        return predict(feature_view::of(numeric), range);
    }
    [[nodiscard]] row_matrix predict(const matrix_cref& numeric, const code_cref& codes, tree_range range) const {
        return predict(feature_view::of(numeric, codes), range);
    }
    /// Advanced: observations as a view whose storage the caller keeps alive for the call.
    [[nodiscard]] row_matrix predict(const feature_view& features, tree_range range) const {
        validate_features(features, true, "predict");
        detail::require(range.first >= 0 && range.first <= range.last && range.last <= n_trees(), "tree range [",
                        range.first, ", ", range.last, ") is not inside the ", n_trees(), " trees");
        row_matrix out = bias_.transpose().replicate(features.rows(), 1);
        backend_predict(features, range.first, range.last, out.data());
        detail::require_finite_predictions(out.data(), out.rows(), out.cols(), range.first, range.last, "predict");
        return out;
    }

    /// A cache of the full ensemble's predictions on these observations.
    [[nodiscard]] prediction_cache make_cache(const matrix_cref& numeric) const {
        return make_cache(numeric, code_matrix(numeric.rows(), 0));
    }
    [[nodiscard]] prediction_cache make_cache(const matrix_cref& numeric, const code_cref& codes) const {
        const feature_view features = feature_view::of(numeric, codes);
        row_matrix predictions = predict(features, {0, n_trees()});
        return detail::cache_access::make(row_matrix(numeric), code_matrix(codes), std::move(predictions), n_trees(),
                                          lineage_.id());
    }
    /// A cache from predictions the caller already has: predict(numeric, codes) of this ensemble in its
    /// current state (a trainer's rollout, say), which saves predicting them again.
    [[nodiscard]] prediction_cache adopt_cache(const matrix_cref& numeric, const code_cref& codes,
                                               const matrix_cref& predictions) const {
        validate_features(feature_view::of(numeric, codes), true, "adopt_cache");
        detail::require<shape_error>(predictions.rows() == numeric.rows() && predictions.cols() == settings_.n_outputs,
                                     "adopt_cache: predictions are ", predictions.rows(), " x ", predictions.cols(),
                                     ", expected ", numeric.rows(), " x ", settings_.n_outputs);
        return detail::cache_access::make(row_matrix(numeric), code_matrix(codes), row_matrix(predictions), n_trees(),
                                          lineage_.id());
    }
    /// Strings the dictionary does not know yet are kept, and update() encodes them once a step has
    /// added them, so the cache goes on equalling predict() on these strings.
    [[nodiscard]] prediction_cache make_cache(const matrix_cref& numeric, const string_matrix& strings) const {
        const code_matrix codes = categories_.lookup(strings);
        prediction_cache cache = make_cache(numeric, codes);
        if ((codes.array() == k_unseen_category).any()) detail::cache_access::strings(cache) = strings;
        return cache;
    }
    /// Adds the trees appended since the cache was last brought up to date. The sums are the same, in
    /// the same order, as a full predict, so the cache equals predict() bit for bit.
    void update(prediction_cache& cache) const {
        require_own_cache(cache);
        row_matrix& predictions = detail::cache_access::predictions(cache);
        index_t& applied = detail::cache_access::n_trees(cache);
        if (applied == n_trees()) return;
        if (string_matrix& strings = detail::cache_access::strings(cache); strings.rows() > 0) {
            // The trees applied so far were grown before these strings had codes, so none tests them.
            code_matrix& codes = detail::cache_access::codes(cache);
            bool any_unseen = false;
            for (index_t i = 0; i < codes.rows(); ++i)
                for (index_t c = 0; c < codes.cols(); ++c)
                    if (codes(i, c) == k_unseen_category) {
                        codes(i, c) = categories_.find(static_cast<int>(c), strings(i, c));
                        any_unseen = any_unseen || codes(i, c) == k_unseen_category;
                    }
            if (!any_unseen) strings = string_matrix();
            detail::cache_access::attachment(cache).data.reset(); // the device copy has the old codes
        }
        const feature_view features = feature_view::of(cache.numeric(), cache.codes());
        if constexpr (requires {
                          Backend::predict_cached(backend_state_, forest_, detail::cache_access::attachment(cache),
                                                  features, applied, applied, predictions.data(), settings_.n_threads);
                      })
            Backend::predict_cached(backend_state_, forest_, detail::cache_access::attachment(cache), features, applied,
                                    n_trees(), predictions.data(), settings_.n_threads);
        else
            backend_predict(features, applied, n_trees(), predictions.data());
        detail::require_finite_predictions(predictions.data(), predictions.rows(), predictions.cols(), 0, n_trees(),
                                           "prediction cache update");
        applied = n_trees();
        detail::cache_access::owner(cache) = lineage_.id(); // it holds this ensemble's trees now
    }

    /// Adds one tree fit on rows of the cache's observations (a minibatch of a rollout) with their
    /// per-sample gradients G (rows.size() x D): the tree that step() grows on those rows gathered.
    /// A device backend keeps the cache's observations on the device, so that only the row indices
    /// and the gradients cross to it. The cache itself is not brought up to date (see update()). A
    /// cache made from strings that the dictionary does not know yet takes no step until update()
    /// has given them codes (a step on strings adds categories; this one does not).
    index_t step(const prediction_cache& cache, std::span<const std::int32_t> rows, const matrix_cref& gradients) {
        require_own_cache(cache);
        for (const std::int32_t row : rows)
            detail::require<shape_error>(row >= 0 && row < cache.rows(), "step: row ", row,
                                         " is not one of the cache's ", cache.rows(), " rows");
        const feature_view all = feature_view::of(cache.numeric(), cache.codes());
        if constexpr (requires {
                          Backend::template grows_on_device<Learner, Generator, Leaf>(all, settings_.tree,
                                                                                      settings_.n_outputs);
                      })
            if (!rows.empty() &&
                Backend::template grows_on_device<Learner, Generator, Leaf>(all, settings_.tree, settings_.n_outputs))
                return grow_on_device_and_append(
                    cache_rows{detail::cache_access::attachment(cache), all, cache.predictions(), rows}, gradients,
                    static_cast<index_t>(rows.size()));
        row_matrix numeric(static_cast<index_t>(rows.size()), cache.numeric().cols());
        code_matrix codes(static_cast<index_t>(rows.size()), cache.codes().cols());
        for (std::size_t k = 0; k < rows.size(); ++k) {
            numeric.row(static_cast<index_t>(k)) = cache.numeric().row(rows[k]);
            codes.row(static_cast<index_t>(k)) = cache.codes().row(rows[k]);
        }
        return step(feature_view::of(numeric, codes), gradients);
    }

  private:
    index_t grow_and_append(const feature_view& features, binned_matrix binned, const matrix_cref& gradients) {
        detail::require_finite_matrix(gradients, features.rows(), settings_.n_outputs, "gradients");
        row_matrix split_gradients;
        criterion_type::prepare(gradients, split_gradients);
        const tree_settings& tree = settings_.tree;
        bin_categorical(binned, features, split_gradients.data(), settings_.n_outputs,
                        tree.categorical_candidates(settings_.n_categorical));
        const growth_input input{binned,         split_gradients,
                                 gradients,      split_constraints{tree.min_data_in_leaf, feature_weights_},
                                 tree.max_depth, settings_.n_threads};
        tree_type grown;
        if constexpr (detail::is_stateful_backend<Backend, forest_type>)
            grown = Backend::template grow<Learner, Leaf>(backend_state_, input);
        else
            grown = Learner::template grow<Backend, Leaf>(input);
        return append_grown(std::move(grown));
    }

    /// Device seam: the tree grown by the backend from the unbinned batch (a feature_view, or
    /// cache_rows: rows of a cache's observations, which the backend keeps on the device).
    template <class Observations>
    index_t grow_on_device_and_append(const Observations& observations, const matrix_cref& gradients, index_t rows) {
        detail::require_finite_matrix(gradients, rows, settings_.n_outputs, "gradients");
        row_matrix split_gradients;
        criterion_type::prepare(gradients, split_gradients);
        return append_grown(Backend::template grow_on_device<Learner, Generator, Leaf>(
            backend_state_, observations, split_gradients, gradients, settings_.tree, feature_weights_));
    }

    void require_own_cache(const prediction_cache& cache) const {
        detail::require<shape_error>(
            lineage_.holds_own_trees(detail::cache_access::owner(cache), cache.n_trees()) &&
                cache.predictions().cols() == settings_.n_outputs && cache.n_trees() <= n_trees() &&
                cache.numeric().cols() == settings_.n_numeric && cache.codes().cols() == settings_.n_categorical,
            "the prediction cache was not made by this ensemble (or by the one it was copied from, before "
            "either trained on, or before the bias was set)");
    }

    /// Device seam: predictions += trees [first, last) through the backend (with its state if it has one).
    void backend_predict(const feature_view& features, index_t first, index_t last, float* predictions) const {
        if constexpr (detail::is_stateful_backend<Backend, forest_type>)
            Backend::predict(backend_state_, forest_, features, first, last, predictions, settings_.n_threads);
        else
            Backend::predict(forest_, features, first, last, predictions, settings_.n_threads);
    }

    /// Scales a grown tree's leaves by the learning rates, checks them and appends the tree.
    index_t append_grown(tree_type grown) {
        scale_leaves(grown.leaf_values, n_trees());
        const auto n_outputs = static_cast<std::size_t>(settings_.n_outputs);
        for (std::size_t k = 0; k < grown.leaf_values.size(); ++k)
            detail::require(std::isfinite(grown.leaf_values[k]), "step: leaf ", k / n_outputs, " of output ",
                            k % n_outputs, " overflows: learning rate ",
                            learning_rate(n_trees(), static_cast<int>(k % n_outputs)),
                            " times the mean gradient is not a finite float");
        forest_.append(grown);
        lineage_.set_trees(n_trees());
        return n_trees() - 1;
    }

    static ensemble_settings validated(ensemble_settings settings) {
        settings.validate();
        return settings;
    }

    void cache_derived_settings() {
        slices_ = settings_.effective_slices();
        feature_weights_ = settings_.effective_weights();
        slice_of_output_.assign(static_cast<std::size_t>(settings_.n_outputs), 0);
        for (std::size_t s = 0; s < slices_.size(); ++s)
            for (int d = slices_[s].begin; d < slices_[s].end; ++d)
                slice_of_output_[static_cast<std::size_t>(d)] = static_cast<int>(s);
    }

    void validate_features(const feature_view& features, bool allow_unseen, const char* what) const {
        std::vector<std::int32_t> sizes(static_cast<std::size_t>(settings_.n_categorical));
        for (int c = 0; c < settings_.n_categorical; ++c) sizes[static_cast<std::size_t>(c)] = categories_.size(c);
        features.validate(settings_.n_numeric, settings_.n_categorical, sizes.data(), allow_unseen, what);
        detail::require<shape_error>(features.rows() < std::numeric_limits<std::int32_t>::max(), what, ": ",
                                     features.rows(), " rows is more than one batch may hold");
    }

    /// Turns the leaf rule's values into contributions: -lr_d(tree) * value.
    void scale_leaves(std::vector<float>& leaf_values, index_t tree) const {
        const auto n_outputs = static_cast<std::size_t>(settings_.n_outputs);
        for (std::size_t k = 0; k < leaf_values.size(); ++k) {
            const auto d = static_cast<int>(k % n_outputs);
            leaf_values[k] = static_cast<float>(-learning_rate(tree, d) * leaf_values[k]);
        }
    }

    ensemble_settings settings_;
    output_vector bias_;
    category_dictionary categories_;
    forest_type forest_;
    std::vector<lr_slice> slices_;
    std::vector<int> slice_of_output_;
    std::vector<double> feature_weights_;
    /// Which trees the predictions are made of, for checking prediction caches (ensemble_lineage.hpp).
    detail::ensemble_lineage lineage_;
    /// Device seam: the backend's per-ensemble state (cuda: the trees mirrored on the device; empty
    /// for cpu). Mutable because predict is const; the state locks itself.
    [[no_unique_address]] mutable detail::backend_state_t<Backend, forest_type> backend_state_;
};

} // namespace gbrl
