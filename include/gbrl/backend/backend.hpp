#pragma once
// The backend concept: the two hot operations a device may specialise. Learners build every
// histogram through Backend::build_histogram and ensembles predict through Backend::predict, so a
// CUDA backend replaces both without touching learners or ensembles.

#include "gbrl/data/binned_matrix.hpp"
#include "gbrl/data/feature_view.hpp"
#include "gbrl/split/histogram.hpp"
#include "gbrl/tree/greedy_forest.hpp"
#include "gbrl/tree/oblivious_forest.hpp"

#include <concepts>
#include <cstdint>
#include <span>
#include <string_view>
#include <type_traits>

namespace gbrl {

template <class B>
concept backend = requires(const binned_matrix& binned, const row_matrix& split_gradients,
                           std::span<const std::int32_t> samples, histogram& out, const greedy_forest& greedy,
                           const oblivious_forest& oblivious, const feature_view& features, float* predictions,
                           index_t tree, int n_threads) {
    { B::name } -> std::convertible_to<std::string_view>;
    /// out = histogram of the given samples (out must already have the binned matrix's shape).
    { B::build_histogram(binned, split_gradients, samples, out, n_threads) } -> std::same_as<void>;
    /// predictions (rows x n_outputs, row-major) += trees [first, last) of the forest, in tree order.
    { B::predict(greedy, features, tree, tree, predictions, n_threads) } -> std::same_as<void>;
    { B::predict(oblivious, features, tree, tree, predictions, n_threads) } -> std::same_as<void>;
};

// --- The device seam -------------------------------------------------------------------------------
// A backend may keep per-ensemble state (cuda: the ensemble's trees mirrored on the device) by
// declaring `template <class Forest> class state`; the ensemble then holds one, and calls the
// backend's stateful predict(state, forest, ...) and grow<Learner, Leaf>(state, input) where the
// backend has them, else the stateless calls above. cpu declares none, so its path is unchanged.
namespace detail {

struct no_backend_state {};

template <class B, class Forest> struct backend_state_of { using type = no_backend_state; };
template <class B, class Forest>
requires requires { typename B::template state<Forest>; }
struct backend_state_of<B, Forest> {
    using type = typename B::template state<Forest>;
};

/// The state an ensemble of this backend and forest keeps (empty for stateless backends).
template <class B, class Forest> using backend_state_t = typename backend_state_of<B, Forest>::type;

template <class B, class Forest>
inline constexpr bool is_stateful_backend = !std::is_same_v<backend_state_t<B, Forest>, no_backend_state>;

} // namespace detail

} // namespace gbrl
