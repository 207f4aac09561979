#pragma once
// Actor-critic models made of tree ensembles: the policy outputs (logits or Gaussian means) and the
// value, either as slices of one ensemble or as two ensembles.

#include "gbrl/boosting/ensemble.hpp"
#include "gbrl/rl/gradient_clipping.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace gbrl::rl {

/// Settings shared by both actor-critic layouts.
struct actor_critic_settings {
    int n_numeric = 0;
    int n_categorical = 0;
    int n_policy_outputs = 1;
    tree_settings tree;
    lr_schedule policy_lr{schedule_kind::constant, 0.1, 0.1, 0};
    lr_schedule value_lr{schedule_kind::constant, 0.01, 0.01, 0};
    double max_policy_grad_norm = 0; ///< 0: no clipping
    double max_value_grad_norm = 0;  ///< 0: no clipping
    int n_threads = 0;
    /// Each categorical column's strings in code order (an environment's vocabularies): every
    /// ensemble's dictionary starts with them, so environment codes are ensemble codes.
    std::vector<std::vector<std::string>> categories;

    void validate() const {
        detail::require(n_numeric >= 0 && n_categorical >= 0 && n_numeric + n_categorical >= 1,
                        "an actor-critic needs at least one observation column; got ", n_numeric, " numeric and ",
                        n_categorical, " categorical");
        detail::require<shape_error>(static_cast<int>(categories.size()) == n_categorical,
                                     "actor-critic settings: ", n_categorical,
                                     " categorical columns but vocabularies for ", categories.size());
        detail::require(n_policy_outputs >= 1, "n_policy_outputs must be >= 1, got ", n_policy_outputs);
        detail::require(std::isfinite(max_policy_grad_norm) && max_policy_grad_norm >= 0 &&
                            std::isfinite(max_value_grad_norm) && max_value_grad_norm >= 0,
                        "gradient-norm bounds must be finite and >= 0 (0: no clipping)");
    }
    /// These settings, after validate(): for member initialisers.
    [[nodiscard]] const actor_critic_settings& validated() const {
        validate();
        return *this;
    }
};

/// Appends to an ensemble's category dictionary the strings of `from` it does not have yet (an open
/// column's new values); the codes both already hold must agree.
template <class Ensemble> void extend_categories(Ensemble& model, const category_dictionary& from) {
    category_dictionary& to = model.categories();
    detail::require<shape_error>(to.n_features() == from.n_features(), "the environment has ", from.n_features(),
                                 " categorical columns, the ensemble ", to.n_features());
    for (int c = 0; c < from.n_features(); ++c) {
        if (to.size(c) == from.size(c)) continue; // the common case: nothing new, no string touched
        detail::require(to.size(c) < from.size(c), "categorical column ", c, ": the ensemble knows ", to.size(c),
                        " values, more than the environment's ", from.size(c));
        for (std::int32_t k = to.size(c); k < from.size(c); ++k) {
            const std::int32_t code = to.encode(c, from.name(c, k), unseen_category::add);
            detail::require(code == k, "categorical column ", c, ": \"", from.name(c, k),
                            "\" has another code in the ensemble");
        }
    }
}

/// Throws unless the gradients of a minibatch agree with its number of observations.
inline void check_minibatch(index_t n_observations, const row_matrix& policy_gradients,
                            const std::vector<float>& value_gradients, int n_policy_outputs) {
    detail::require<shape_error>(policy_gradients.rows() == n_observations &&
                                     policy_gradients.cols() == n_policy_outputs &&
                                     static_cast<index_t>(value_gradients.size()) == n_observations,
                                 "actor-critic step: ", n_observations, " observations, policy gradients ",
                                 policy_gradients.rows(), " x ", policy_gradients.cols(), " (expected ",
                                 n_policy_outputs, " columns), ", value_gradients.size(), " value gradients");
}

/// Checks a minibatch's gradients against its number of observations, then clips each slice's rows
/// to its bound (0: none).
inline void check_and_clip(index_t n_observations, row_matrix& policy_gradients, std::vector<float>& value_gradients,
                           const actor_critic_settings& settings) {
    check_minibatch(n_observations, policy_gradients, value_gradients, settings.n_policy_outputs);
    clip_rows(policy_gradients, settings.max_policy_grad_norm);
    clip_values(value_gradients, settings.max_value_grad_norm);
}

/// The outputs of an actor-critic for a set of samples: policy parameters and values.
struct actor_critic_outputs {
    row_matrix policy;        ///< N x n_policy_outputs
    std::vector<float> value; ///< N
};

/// One ensemble with D = policy outputs + 1; the policy and value gradients are concatenated and one
/// tree is fit on both, with a learning rate per slice (the paper's shared actor-critic).
/// \tparam Ensemble an ensemble<...> type.
template <class Ensemble> class shared_actor_critic {
  public:
    static constexpr std::string_view name = "shared";
    using ensemble_type = Ensemble;
    struct cache_type {
        prediction_cache outputs;
    };

    explicit shared_actor_critic(const actor_critic_settings& settings)
        : settings_(settings.validated()), model_(ensemble_settings_of(settings)) {
        rl::extend_categories(model_, category_dictionary::from_names(settings_.categories));
    }
    shared_actor_critic(const actor_critic_settings& settings, Ensemble model)
        : settings_(settings.validated()), model_(std::move(model)) {
        model_.set_n_threads(settings_.n_threads); // the run's choice (a loaded model has none)
        detail::require<shape_error>(model_.n_outputs() == settings.n_policy_outputs + 1,
                                     "a shared actor-critic ensemble needs ", settings.n_policy_outputs + 1,
                                     " outputs, this one has ", model_.n_outputs());
    }

    [[nodiscard]] const actor_critic_settings& settings() const { return settings_; }
    [[nodiscard]] int n_policy_outputs() const { return settings_.n_policy_outputs; }
    [[nodiscard]] index_t n_trees() const { return model_.n_trees(); }
    [[nodiscard]] const Ensemble& ensemble() const { return model_; }

    /// The categorical columns' dictionary (the environment's vocabularies, then open columns' values).
    [[nodiscard]] const category_dictionary& categories() const { return model_.categories(); }
    /// Adds the strings an environment's open columns brought since the last call.
    void extend_categories(const category_dictionary& from) { rl::extend_categories(model_, from); }

    [[nodiscard]] row_matrix predict_raw(const matrix_cref& numeric, const code_cref& codes) const {
        return model_.predict(numeric, codes);
    }
    [[nodiscard]] row_matrix predict_raw(const matrix_cref& numeric) const { return model_.predict(numeric); }
    [[nodiscard]] actor_critic_outputs predict(const matrix_cref& numeric, const code_cref& codes) const {
        return split(predict_raw(numeric, codes));
    }
    [[nodiscard]] actor_critic_outputs predict(const matrix_cref& numeric) const { return split(predict_raw(numeric)); }

    /// A cache from outputs predicted by this model in its current state (saves a second predict).
    [[nodiscard]] cache_type adopt_cache(const row_matrix& numeric, const code_matrix& codes,
                                         const row_matrix& raw_outputs) const {
        return {model_.adopt_cache(numeric, codes, raw_outputs)};
    }
    [[nodiscard]] cache_type adopt_cache(const row_matrix& numeric, const row_matrix& raw_outputs) const {
        return adopt_cache(numeric, code_matrix(numeric.rows(), 0), raw_outputs);
    }
    void update(cache_type& cache) const { model_.update(cache.outputs); }
    /// Every row's outputs as the cache holds them, [policy outputs, value].
    [[nodiscard]] row_matrix outputs(const cache_type& cache) const { return cache.outputs.predictions(); }
    [[nodiscard]] actor_critic_outputs gather(const cache_type& cache, std::span<const std::int32_t> rows) const {
        return split(gather_rows(cache.outputs.predictions(), rows));
    }

    /// Adds one tree fit on [policy gradients, value gradients] after per-slice clipping.
    void step(const matrix_cref& numeric, const code_cref& codes, row_matrix policy_gradients,
              std::vector<float> value_gradients) {
        check_and_clip(numeric.rows(), policy_gradients, value_gradients, settings_);
        model_.step(numeric, codes, concatenated(policy_gradients, value_gradients));
    }
    void step(const matrix_cref& numeric, row_matrix policy_gradients, std::vector<float> value_gradients) {
        step(numeric, code_matrix(numeric.rows(), 0), std::move(policy_gradients), std::move(value_gradients));
    }
    /// The same on rows of the cache's observations (a minibatch of the rollout the cache holds).
    void step(const cache_type& cache, std::span<const std::int32_t> rows, row_matrix policy_gradients,
              std::vector<float> value_gradients) {
        check_and_clip(static_cast<index_t>(rows.size()), policy_gradients, value_gradients, settings_);
        model_.step(cache.outputs, rows, concatenated(policy_gradients, value_gradients));
    }

  private:
    static ensemble_settings ensemble_settings_of(const actor_critic_settings& s) {
        ensemble_settings e;
        e.n_outputs = s.n_policy_outputs + 1;
        e.n_numeric = s.n_numeric;
        e.n_categorical = s.n_categorical;
        e.tree = s.tree;
        e.learning_rates = {{0, s.n_policy_outputs, s.policy_lr},
                            {s.n_policy_outputs, s.n_policy_outputs + 1, s.value_lr}};
        e.n_threads = s.n_threads;
        return e;
    }
    static row_matrix concatenated(const row_matrix& policy_gradients, const std::vector<float>& value_gradients) {
        row_matrix gradients(policy_gradients.rows(), policy_gradients.cols() + 1);
        gradients.leftCols(policy_gradients.cols()) = policy_gradients;
        for (index_t i = 0; i < gradients.rows(); ++i)
            gradients(i, policy_gradients.cols()) = value_gradients[static_cast<std::size_t>(i)];
        return gradients;
    }
    [[nodiscard]] actor_critic_outputs split(const row_matrix& raw) const {
        const int p = settings_.n_policy_outputs;
        actor_critic_outputs out{raw.leftCols(p), std::vector<float>(static_cast<std::size_t>(raw.rows()))};
        for (index_t i = 0; i < raw.rows(); ++i) out.value[static_cast<std::size_t>(i)] = raw(i, p);
        return out;
    }
    static row_matrix gather_rows(const row_matrix& all, std::span<const std::int32_t> rows) {
        row_matrix out(static_cast<index_t>(rows.size()), all.cols());
        for (std::size_t k = 0; k < rows.size(); ++k) out.row(static_cast<index_t>(k)) = all.row(rows[k]);
        return out;
    }

    actor_critic_settings settings_;
    Ensemble model_;
};

/// Two ensembles, one for the policy outputs and one for the value, each fit on its own gradients
/// with its own learning rate (the paper's separate actor-critic).
/// \tparam Ensemble an ensemble<...> type.
template <class Ensemble> class separate_actor_critic {
  public:
    static constexpr std::string_view name = "separate";
    using ensemble_type = Ensemble;
    struct cache_type {
        prediction_cache policy;
        prediction_cache value;
    };

    explicit separate_actor_critic(const actor_critic_settings& settings)
        : settings_(settings.validated()),
          policy_(settings_of(settings, settings.n_policy_outputs, settings.policy_lr)),
          value_(settings_of(settings, 1, settings.value_lr)) {
        extend_categories(category_dictionary::from_names(settings_.categories));
    }
    separate_actor_critic(const actor_critic_settings& settings, Ensemble policy, Ensemble value)
        : settings_(settings.validated()), policy_(std::move(policy)), value_(std::move(value)) {
        policy_.set_n_threads(settings_.n_threads); // the run's choice (a loaded model has none)
        value_.set_n_threads(settings_.n_threads);
        detail::require<shape_error>(policy_.n_outputs() == settings.n_policy_outputs && value_.n_outputs() == 1,
                                     "separate actor-critic ensembles need ", settings.n_policy_outputs,
                                     " and 1 outputs");
    }

    [[nodiscard]] const actor_critic_settings& settings() const { return settings_; }
    [[nodiscard]] int n_policy_outputs() const { return settings_.n_policy_outputs; }
    [[nodiscard]] index_t n_trees() const { return policy_.n_trees() + value_.n_trees(); }
    [[nodiscard]] const Ensemble& policy_ensemble() const { return policy_; }
    [[nodiscard]] const Ensemble& value_ensemble() const { return value_; }

    /// The categorical columns' dictionary (both ensembles hold the same one).
    [[nodiscard]] const category_dictionary& categories() const { return policy_.categories(); }
    /// Adds the strings an environment's open columns brought since the last call.
    void extend_categories(const category_dictionary& from) {
        rl::extend_categories(policy_, from);
        rl::extend_categories(value_, from);
    }

    /// [policy outputs, value], N x (P + 1).
    [[nodiscard]] row_matrix predict_raw(const matrix_cref& numeric, const code_cref& codes) const {
        row_matrix out(numeric.rows(), settings_.n_policy_outputs + 1);
        out.leftCols(settings_.n_policy_outputs) = policy_.predict(numeric, codes);
        out.rightCols(1) = value_.predict(numeric, codes);
        return out;
    }
    [[nodiscard]] row_matrix predict_raw(const matrix_cref& numeric) const {
        return predict_raw(numeric, code_matrix(numeric.rows(), 0));
    }
    [[nodiscard]] actor_critic_outputs predict(const matrix_cref& numeric, const code_cref& codes) const {
        const row_matrix raw = predict_raw(numeric, codes);
        return {raw.leftCols(settings_.n_policy_outputs), column_of(raw, settings_.n_policy_outputs)};
    }
    [[nodiscard]] actor_critic_outputs predict(const matrix_cref& numeric) const {
        return predict(numeric, code_matrix(numeric.rows(), 0));
    }
    [[nodiscard]] cache_type adopt_cache(const row_matrix& numeric, const code_matrix& codes,
                                         const row_matrix& raw_outputs) const {
        return {policy_.adopt_cache(numeric, codes, raw_outputs.leftCols(settings_.n_policy_outputs)),
                value_.adopt_cache(numeric, codes, raw_outputs.rightCols(1))};
    }
    [[nodiscard]] cache_type adopt_cache(const row_matrix& numeric, const row_matrix& raw_outputs) const {
        return adopt_cache(numeric, code_matrix(numeric.rows(), 0), raw_outputs);
    }
    void update(cache_type& cache) const {
        policy_.update(cache.policy);
        value_.update(cache.value);
    }
    /// Every row's outputs as the caches hold them, [policy outputs, value].
    [[nodiscard]] row_matrix outputs(const cache_type& cache) const {
        row_matrix out(cache.policy.rows(), settings_.n_policy_outputs + 1);
        out.leftCols(settings_.n_policy_outputs) = cache.policy.predictions();
        out.rightCols(1) = cache.value.predictions();
        return out;
    }
    [[nodiscard]] actor_critic_outputs gather(const cache_type& cache, std::span<const std::int32_t> rows) const {
        actor_critic_outputs out{row_matrix(static_cast<index_t>(rows.size()), settings_.n_policy_outputs),
                                 std::vector<float>(rows.size())};
        for (std::size_t k = 0; k < rows.size(); ++k) {
            out.policy.row(static_cast<index_t>(k)) = cache.policy.predictions().row(rows[k]);
            out.value[k] = cache.value.predictions()(rows[k], 0);
        }
        return out;
    }

    /// Adds one tree to each ensemble, each fit on its own clipped gradients.
    void step(const matrix_cref& numeric, const code_cref& codes, row_matrix policy_gradients,
              std::vector<float> value_gradients) {
        check_and_clip(numeric.rows(), policy_gradients, value_gradients, settings_);
        policy_.step(numeric, codes, policy_gradients);
        value_.step(numeric, codes, as_column(value_gradients));
    }
    void step(const matrix_cref& numeric, row_matrix policy_gradients, std::vector<float> value_gradients) {
        step(numeric, code_matrix(numeric.rows(), 0), std::move(policy_gradients), std::move(value_gradients));
    }
    /// The same on rows of the cache's observations (a minibatch of the rollout the cache holds).
    void step(const cache_type& cache, std::span<const std::int32_t> rows, row_matrix policy_gradients,
              std::vector<float> value_gradients) {
        check_and_clip(static_cast<index_t>(rows.size()), policy_gradients, value_gradients, settings_);
        policy_.step(cache.policy, rows, policy_gradients);
        value_.step(cache.value, rows, as_column(value_gradients));
    }

  private:
    static ensemble_settings settings_of(const actor_critic_settings& s, int n_outputs, const lr_schedule& lr) {
        ensemble_settings e;
        e.n_outputs = n_outputs;
        e.n_numeric = s.n_numeric;
        e.n_categorical = s.n_categorical;
        e.tree = s.tree;
        e.learning_rates = {{0, n_outputs, lr}};
        e.n_threads = s.n_threads;
        return e;
    }
    static Eigen::Map<const row_matrix> as_column(const std::vector<float>& values) {
        return {values.data(), static_cast<index_t>(values.size()), 1};
    }
    static std::vector<float> column_of(const row_matrix& raw, index_t column) {
        std::vector<float> out(static_cast<std::size_t>(raw.rows()));
        for (index_t i = 0; i < raw.rows(); ++i) out[static_cast<std::size_t>(i)] = raw(i, column);
        return out;
    }

    actor_critic_settings settings_;
    Ensemble policy_;
    Ensemble value_;
};

} // namespace gbrl::rl
