#pragma once
// The tree-learner concept and what every learner receives.

#include "gbrl/backend/backend.hpp"
#include "gbrl/backend/cpu.hpp" // the backend the concept check grows with
#include "gbrl/data/binned_matrix.hpp"
#include "gbrl/leaf/leaf_rule.hpp"
#include "gbrl/leaf/mean_gradient.hpp" // the leaf rule the concept check grows with
#include "gbrl/split/criterion.hpp"
#include "gbrl/split/split_finder.hpp"

#include <concepts>
#include <string_view>

namespace gbrl {

/// Everything a learner grows one tree from.
struct growth_input {
    const binned_matrix& binned;
    const row_matrix& split_gradients; ///< G' from the criterion, rows x D
    const matrix_cref& raw_gradients;  ///< G, rows x D: what the leaves average
    split_constraints constraints;
    int max_depth;
    int n_threads;
};

/// A learner names its criterion, its tree and forest types, and grows a tree with a leaf rule
/// through a backend; the tree's leaves hold the leaf rule's values, not yet scaled by a learning rate.
template <class L>
concept tree_learner = requires(const growth_input& input) {
    typename L::criterion;
    typename L::tree_type;
    typename L::forest_type;
    requires split_criterion<typename L::criterion>;
    { L::name } -> std::convertible_to<std::string_view>;
    { L::template grow<cpu, mean_gradient>(input) } -> std::same_as<typename L::tree_type>;
};

/// The condition a split choice stands for, in the unified feature index space.
inline split_condition condition_of(const split_choice& choice, const binned_matrix& binned) {
    split_condition condition;
    condition.feature = static_cast<std::int32_t>(choice.feature);
    if (binned.is_categorical(choice.feature))
        condition.category = binned.categories[static_cast<std::size_t>(choice.feature - binned.n_numeric)]
                                              [static_cast<std::size_t>(choice.bin - 1)];
    else
        condition.threshold =
            binned.thresholds[static_cast<std::size_t>(choice.feature)][static_cast<std::size_t>(choice.bin)];
    return condition;
}

} // namespace gbrl
