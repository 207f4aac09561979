#pragma once
// Interventional TreeSHAP: exact Shapley values of the game v(S) = mean over background rows b of
// f(x_S, b_rest), the prediction at the hybrid point that takes the explained sample's values on S
// and the background row's elsewhere; no covers needed. Lundberg et al. 2020, "From local
// explanations to global understanding with explainable AI for trees" (Nature Machine Intelligence),
// interventional TreeSHAP: for each (sample, background row) pair one walk of the tree in which
// the features where the two take different branches are assigned to the sample's side or the
// background's; a leaf reached with a features on the sample's side and c on the background's is
// the value of the hybrid exactly when S holds the first a and none of the other c, a game whose
// Shapley values are closed-form: +v (a-1)! c! / (a+c)! to each of the a, -v a! (c-1)! / (a+c)! to
// each of the c. Work per pair is at most the tree's leaves, and usually the depth.

#include "gbrl/boosting/ensemble.hpp"
#include "gbrl/core/config.hpp"
#include "gbrl/core/error.hpp"
#include "gbrl/core/threading.hpp"
#include "gbrl/data/feature_view.hpp"
#include "gbrl/data/string_matrix.hpp"
#include "gbrl/explain/detail/shap_batch.hpp"
#include "gbrl/explain/detail/shap_trees.hpp"
#include "gbrl/explain/shap_values.hpp"

#include <cstdint>
#include <utility>
#include <vector>

namespace gbrl {
namespace detail {

/// Which side of a (sample, background) pair a feature follows in the current branch of the walk.
enum class shap_side : std::uint8_t { open, sample, background };

/// w(p, q) = p! q! / (p + q + 1)!, the Shapley weight of a coalition of p players among p + q + 1,
/// for p, q up to k_max_tree_depth; index p * k_shap_weight_stride + q. Doubles hold 17! exactly.
inline constexpr int k_shap_weight_stride = k_max_tree_depth + 1;
inline const std::vector<double>& shap_weights() {
    static const std::vector<double> table = [] {
        std::vector<double> factorial(2 * k_shap_weight_stride + 1, 1.0);
        for (std::size_t n = 1; n < factorial.size(); ++n) factorial[n] = factorial[n - 1] * static_cast<double>(n);
        std::vector<double> weights(k_shap_weight_stride * k_shap_weight_stride);
        for (int p = 0; p < k_shap_weight_stride; ++p)
            for (int q = 0; q < k_shap_weight_stride; ++q)
                weights[static_cast<std::size_t>(p * k_shap_weight_stride + q)] =
                    factorial[static_cast<std::size_t>(p)] * factorial[static_cast<std::size_t>(q)] /
                    factorial[static_cast<std::size_t>(p + q + 1)];
        return weights;
    }();
    return table;
}

/// Where a pair's rows go at a split: from the bit words of tree views' decisions(), computed once
/// per row and tree ...
struct decided_pair {
    std::uint64_t sample;
    std::uint64_t background;
    template <class Tree>
    [[nodiscard]] std::pair<bool, bool> at(const Tree& /*tree*/, typename Tree::node_id node,
                                           const split_condition& /*condition*/, std::int32_t /*n_numeric*/) const {
        return {Tree::decided_right(sample, node), Tree::decided_right(background, node)};
    }
};
/// ... or by testing the rows (trees too large for a bit word).
struct tested_pair {
    const float* sample_numeric;
    const std::int32_t* sample_codes;
    const float* background_numeric;
    const std::int32_t* background_codes;
    template <class Tree>
    [[nodiscard]] std::pair<bool, bool> at(const Tree& /*tree*/, typename Tree::node_id /*node*/,
                                           const split_condition& condition, std::int32_t n_numeric) const {
        return {condition.goes_right(sample_numeric, sample_codes, n_numeric),
                condition.goes_right(background_numeric, background_codes, n_numeric)};
    }
};

/// One tree's walk for one (sample, background row) pair, adding into phi (n_features x n_outputs).
/// \tparam Pair decided_pair or tested_pair.
template <class Tree, class Pair> class interventional_walk {
  public:
    using node_id = typename Tree::node_id;

    /// side holds one entry per feature, all open; stack at least the tree's depth.
    interventional_walk(const Tree& tree, const Pair& pair, std::int32_t n_numeric, index_t n_outputs, shap_side* side,
                        std::int32_t* stack, double* phi)
        : tree_(tree), pair_(pair), n_numeric_(n_numeric), n_outputs_(n_outputs), side_(side), stack_(stack), phi_(phi),
          weights_(shap_weights().data()) {}

    void run() { walk(tree_.root(), 0, 0); }

  private:
    void walk(node_id node, int on_sample, int on_background) {
        while (!tree_.is_leaf(node)) {
            const split_condition& condition = tree_.condition(node);
            const auto [sample_right, background_right] = pair_.at(tree_, node, condition, n_numeric_);
            const shap_side side = side_[condition.feature];
            if (side == shap_side::sample || (side == shap_side::open && sample_right == background_right)) {
                node = tree_.child(node, sample_right);
            } else if (side == shap_side::background) {
                node = tree_.child(node, background_right);
            } else { // the two disagree on a feature not yet assigned: both assignments, in turn
                const int depth = on_sample + on_background;
                stack_[depth] = condition.feature;
                side_[condition.feature] = shap_side::sample;
                walk(tree_.child(node, sample_right), on_sample + 1, on_background);
                side_[condition.feature] = shap_side::background;
                walk(tree_.child(node, background_right), on_sample, on_background + 1);
                side_[condition.feature] = shap_side::open;
                return;
            }
        }
        if (on_sample + on_background == 0) return; // both reach this leaf: no feature matters
        const float* values = tree_.values(node);
        const double to_sample = on_sample > 0 ? weights_[(on_sample - 1) * k_shap_weight_stride + on_background] : 0;
        const double to_background =
            on_background > 0 ? -weights_[on_sample * k_shap_weight_stride + on_background - 1] : 0;
        for (int k = 0; k < on_sample + on_background; ++k) {
            const std::int32_t feature = stack_[k];
            const double scale = side_[feature] == shap_side::sample ? to_sample : to_background;
            double* out = phi_ + static_cast<index_t>(feature) * n_outputs_;
            for (index_t d = 0; d < n_outputs_; ++d) out[d] += scale * values[d];
        }
    }

    const Tree& tree_;
    const Pair& pair_;
    std::int32_t n_numeric_;
    index_t n_outputs_;
    shap_side* side_;
    std::int32_t* stack_;
    double* phi_;
    const double* weights_;
};

} // namespace detail

/// Interventional TreeSHAP of trees [range.first, range.last) of a forest against the rows of
/// background (at least one), averaged over them; the expected value is bias plus the mean over the
/// background of those trees' sum. Neither view's rows are checked here (the model overloads do).
/// \tparam Forest greedy_forest or oblivious_forest.
template <class Forest>
shap_values interventional_shap(const Forest& forest, const output_vector& bias, const feature_view& features,
                                const feature_view& background, tree_range range, int n_threads) {
    detail::check_tree_range(range, forest.n_trees(), "interventional_shap");
    detail::require<shape_error>(bias.size() == forest.n_outputs(), "interventional_shap: bias has ", bias.size(),
                                 " values, the forest has ", forest.n_outputs(), " outputs");
    detail::require<shape_error>(background.rows() > 0, "interventional_shap: the background set is empty");
    detail::require<shape_error>(
        background.n_numeric() == features.n_numeric() && background.n_categorical() == features.n_categorical(),
        "interventional_shap: the background has ", background.n_numeric(), " numeric and ", background.n_categorical(),
        " categorical columns, the samples ", features.n_numeric(), " and ", features.n_categorical());
    using tree_type = detail::shap_tree_t<Forest>;
    const index_t n_outputs = forest.n_outputs();
    const index_t n_features = features.n_features();
    const index_t n_background = background.rows();
    shap_values out(features.rows(), n_features, n_outputs);

    // The mean prediction over the background, per row first so that the sum's order is fixed.
    std::vector<double> predictions(static_cast<std::size_t>(n_background * n_outputs), 0.0);
    parallel_for(0, n_background, n_threads, n_background * (range.last - range.first) * 8, [&](index_t b) {
        double* row = predictions.data() + b * n_outputs;
        for (index_t t = range.first; t < range.last; ++t) {
            const float* values = forest.leaf(t, background.numeric_row(b), background.code_row(b));
            for (index_t d = 0; d < n_outputs; ++d) row[d] += values[d];
        }
    });
    for (index_t d = 0; d < n_outputs; ++d) {
        double sum = 0;
        for (index_t b = 0; b < n_background; ++b) sum += predictions[static_cast<std::size_t>(b * n_outputs + d)];
        out.expected_value()[d] = static_cast<float>(bias[d] + sum / static_cast<double>(n_background));
    }

    const int max_depth = detail::max_depth(forest, range.first, range.last);
    const index_t per_row = n_features * n_outputs;
    const auto n_numeric = static_cast<std::int32_t>(features.n_numeric());
    detail::shap_in_blocks(
        out, n_threads, (range.last - range.first) * n_background * (max_depth + 1) * 4,
        [&](index_t first, index_t last, double* sums) {
            std::vector<detail::shap_side> side(static_cast<std::size_t>(n_features), detail::shap_side::open);
            std::vector<std::int32_t> stack(static_cast<std::size_t>(max_depth + 1));
            std::vector<double> unused;
            std::vector<std::uint64_t> background_bits(static_cast<std::size_t>(n_background));
            for (index_t t = range.first; t < range.last; ++t) {
                const tree_type tree(forest, t, unused);
                if (tree.fits_decisions()) {
                    // Each row's decisions once per tree, not once per pair.
                    for (index_t b = 0; b < n_background; ++b)
                        background_bits[static_cast<std::size_t>(b)] =
                            tree.decisions(background.numeric_row(b), background.code_row(b), n_numeric);
                    for (index_t i = first; i < last; ++i) {
                        const std::uint64_t sample =
                            tree.decisions(features.numeric_row(i), features.code_row(i), n_numeric);
                        for (index_t b = 0; b < n_background; ++b) {
                            const detail::decided_pair pair{sample, background_bits[static_cast<std::size_t>(b)]};
                            detail::interventional_walk<tree_type, detail::decided_pair>(
                                tree, pair, n_numeric, n_outputs, side.data(), stack.data(),
                                sums + (i - first) * per_row)
                                .run();
                        }
                    }
                    continue;
                }
                for (index_t i = first; i < last; ++i)
                    for (index_t b = 0; b < n_background; ++b) {
                        const detail::tested_pair pair{features.numeric_row(i), features.code_row(i),
                                                       background.numeric_row(b), background.code_row(b)};
                        detail::interventional_walk<tree_type, detail::tested_pair>(
                            tree, pair, n_numeric, n_outputs, side.data(), stack.data(), sums + (i - first) * per_row)
                            .run();
                    }
            }
            const double scale = 1.0 / static_cast<double>(n_background);
            for (index_t k = 0; k < (last - first) * per_row; ++k) sums[k] *= scale;
        });
    return out;
}

/// Interventional TreeSHAP of the model's trees in range, for rows and background given as views
/// whose storage the caller keeps alive. Unseen categories take the "not equal" branch.
/// \tparam Model an ensemble (any learner, generator, leaf rule, backend).
template <class Model>
shap_values interventional_shap(const Model& model, const feature_view& features, const feature_view& background,
                                tree_range range) {
    detail::check_model_input(model, features, "interventional_shap");
    detail::check_model_input(model, background, "interventional_shap (background)");
    return interventional_shap(model.forest(), model.bias(), features, background, range, model.settings().n_threads);
}
/// Numeric features only, every tree.
template <class Model>
shap_values interventional_shap(const Model& model, const matrix_cref& numeric, const matrix_cref& background) {
    return interventional_shap(model, feature_view::of(numeric), feature_view::of(background),
                               tree_range{0, model.n_trees()});
}
template <class Model>
shap_values interventional_shap(const Model& model, const matrix_cref& numeric, const matrix_cref& background,
                                tree_range range) {
    return interventional_shap(model, feature_view::of(numeric), feature_view::of(background), range);
}
/// Numeric features and categorical codes from model.categories(), for the samples and the background.
template <class Model>
shap_values interventional_shap(const Model& model, const matrix_cref& numeric, const code_cref& codes,
                                const matrix_cref& background_numeric, const code_cref& background_codes) {
    return interventional_shap(model, feature_view::of(numeric, codes),
                               feature_view::of(background_numeric, background_codes), tree_range{0, model.n_trees()});
}
template <class Model>
shap_values interventional_shap(const Model& model, const matrix_cref& numeric, const code_cref& codes,
                                const matrix_cref& background_numeric, const code_cref& background_codes,
                                tree_range range) {
    return interventional_shap(model, feature_view::of(numeric, codes),
                               feature_view::of(background_numeric, background_codes), range);
}
/// Numeric features and categorical strings, for the samples and the background.
template <class Model>
shap_values interventional_shap(const Model& model, const matrix_cref& numeric, const string_matrix& strings,
                                const matrix_cref& background_numeric, const string_matrix& background_strings,
                                tree_range range) {
    const code_matrix codes = model.categories().lookup(strings);
    const code_matrix background_codes = model.categories().lookup(background_strings);
    return interventional_shap(model, feature_view::of(numeric, codes),
                               feature_view::of(background_numeric, background_codes), range);
}
template <class Model>
shap_values interventional_shap(const Model& model, const matrix_cref& numeric, const string_matrix& strings,
                                const matrix_cref& background_numeric, const string_matrix& background_strings) {
    return interventional_shap(model, numeric, strings, background_numeric, background_strings,
                               tree_range{0, model.n_trees()});
}

} // namespace gbrl
