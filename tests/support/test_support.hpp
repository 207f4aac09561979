#pragma once
// Helpers that several test files wrote out identically. Generators whose distributions or shapes differ
// between tests stay in their own files.

#include <gbrl/boosting/ensemble_settings.hpp>
#include <gbrl/boosting/learning_rate.hpp>
#include <gbrl/core/rng.hpp>
#include <gbrl/data/matrix.hpp>
#include <gbrl/split/l2.hpp>
#include <gbrl/tree/greedy_forest.hpp>
#include <gbrl/tree/oblivious_forest.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

namespace gbrl_test {

/// The settings a model file gives back: all but n_threads, which files do not store (0 on load).
inline gbrl::ensemble_settings without_threads(gbrl::ensemble_settings settings) {
    settings.n_threads = 0;
    return settings;
}

/// Category strings and names: prefix followed by the number ("v" and 3 give "v3").
inline std::string label(const char* prefix, std::uint64_t number) {
    std::string text = prefix;
    text += std::to_string(number);
    return text;
}

/// A constant learning-rate schedule, short enough to write inside a list of slices.
inline gbrl::lr_schedule constant(double rate) { return {gbrl::schedule_kind::constant, rate, rate, 0}; }

/// Random observations: rows x cols, every entry uniform in [-1, 1), drawn row by row.
inline gbrl::row_matrix uniform_matrix(gbrl::rng& random, gbrl::index_t rows, gbrl::index_t cols) {
    gbrl::row_matrix x(rows, cols);
    for (gbrl::index_t i = 0; i < rows; ++i)
        for (gbrl::index_t f = 0; f < cols; ++f) x(i, f) = static_cast<float>(2 * random.uniform() - 1);
    return x;
}

/// Bit-for-bit comparison of predictions: entries that differ (any shape mismatch counts as every entry).
inline gbrl::index_t n_different(const gbrl::row_matrix& a, const gbrl::row_matrix& b) {
    if (a.rows() != b.rows() || a.cols() != b.cols()) return std::max(a.size(), b.size()) + 1;
    gbrl::index_t count = 0;
    for (gbrl::index_t k = 0; k < a.size(); ++k) count += a.data()[k] == b.data()[k] ? 0 : 1;
    return count;
}

/// Split conditions of the whole forest, whatever its kind, to compare or inspect the splits grown.
inline std::vector<gbrl::split_condition> all_conditions(const gbrl::greedy_forest& forest) {
    std::vector<gbrl::split_condition> out;
    for (const auto& node : forest.nodes())
        if (!node.is_leaf()) out.push_back(node.condition);
    return out;
}
inline std::vector<gbrl::split_condition> all_conditions(const gbrl::oblivious_forest& forest) {
    return forest.conditions();
}

/// Euclidean norm of the first cols entries of row i, to check gradient clipping.
inline double row_norm(const gbrl::row_matrix& m, gbrl::index_t i, gbrl::index_t cols) {
    double sum = 0;
    for (gbrl::index_t j = 0; j < cols; ++j) sum += static_cast<double>(m(i, j)) * m(i, j);
    return std::sqrt(sum);
}
/// The same over the whole row.
inline double row_norm(const gbrl::row_matrix& m, gbrl::index_t i) { return row_norm(m, i, m.cols()); }

// ---- finite differences (distributions and losses): exact steps on a 2^-10 grid ----

/// The finite-difference step: x +- 2^-16 is exact for every float on_grid gives.
inline constexpr float k_fd_step = 0x1p-16f;

/// A multiple of 2^-10 in [lo, hi], so that perturbing it by k_fd_step is exact.
inline float on_grid(gbrl::rng& random, double lo, double hi) {
    const auto first = static_cast<std::int64_t>(std::ceil(lo * 1024));
    const auto last = static_cast<std::int64_t>(std::floor(hi * 1024));
    return static_cast<float>(first +
                              static_cast<std::int64_t>(random.below(static_cast<std::uint64_t>(last - first + 1)))) *
           0x1p-10f;
}

/// Whether an analytic derivative matches a central difference: within 1e-7 (1 + |numeric|).
inline bool fd_close(double analytic, double numeric) {
    return std::abs(analytic - numeric) <= 1e-7 * (1 + std::abs(numeric));
}

// ---- split scores straight from the samples (the reference implementation's formulas: split/l2.hpp, cosine.hpp) ----

/// The mean of the gradients g of a set of samples (zero for an empty set).
inline std::vector<double> mean_of(const gbrl::row_matrix& g, const std::vector<std::int32_t>& samples) {
    std::vector<double> mean(static_cast<std::size_t>(g.cols()), 0.0);
    for (const auto i : samples)
        for (gbrl::index_t d = 0; d < g.cols(); ++d) mean[static_cast<std::size_t>(d)] += g(i, d);
    for (auto& m : mean) m = samples.empty() ? 0.0 : m / static_cast<double>(samples.size());
    return mean;
}

/// n |mu|^2 of one side: its sample count times the squared norm of its mean.
inline double mass_of(const std::vector<std::int32_t>& samples, const std::vector<double>& mu) {
    double s = 0;
    for (const double m : mu) s += m * m;
    return static_cast<double>(samples.size()) * s;
}

/// sum over i in samples of g_i . mu, the cosine score's numerator for one side.
inline double sum_of_dots(const gbrl::row_matrix& g, const std::vector<std::int32_t>& samples,
                          const std::vector<double>& mu) {
    double s = 0;
    for (const auto i : samples)
        for (gbrl::index_t d = 0; d < g.cols(); ++d) s += g(i, d) * mu[static_cast<std::size_t>(d)];
    return s;
}

/// Score of a split: L2 n_L |mu_L|^2 + n_R |mu_R|^2; cosine (sum_L g.mu_L + sum_R g.mu_R) / sqrt(that).
template <class Criterion>
double reference_score(const gbrl::row_matrix& g, const std::vector<std::int32_t>& left,
                       const std::vector<std::int32_t>& right) {
    const std::vector<double> mu_l = mean_of(g, left);
    const std::vector<double> mu_r = mean_of(g, right);
    const double mass = mass_of(left, mu_l) + mass_of(right, mu_r);
    if constexpr (std::is_same_v<Criterion, gbrl::l2>) {
        return mass;
    } else {
        if (mass == 0) return 0;
        return (sum_of_dots(g, left, mu_l) + sum_of_dots(g, right, mu_r)) / std::sqrt(mass);
    }
}

/// Score of the unsplit node: L2 n_P |mu_P|^2; cosine sum_P g.mu_P / sqrt(n_P |mu_P|^2).
template <class Criterion> double reference_parent(const gbrl::row_matrix& g, const std::vector<std::int32_t>& node) {
    const std::vector<double> mu = mean_of(g, node);
    const double mass = mass_of(node, mu);
    if constexpr (std::is_same_v<Criterion, gbrl::l2>) {
        return mass;
    } else {
        if (mass == 0) return 0;
        return sum_of_dots(g, node, mu) / std::sqrt(mass);
    }
}

} // namespace gbrl_test
