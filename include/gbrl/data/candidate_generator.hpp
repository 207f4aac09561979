#pragma once
// The candidate-generator concept: split thresholds for one numeric column of the batch being fit.

#include <concepts>
#include <span>
#include <string_view>
#include <vector>

namespace gbrl {

/// A generator returns at most n_bins strictly increasing thresholds for a column of finite values.
/// A sample goes right at threshold t when its value is greater than t.
template <class G>
concept candidate_generator = requires(std::span<const float> column, int n_bins) {
    { G::thresholds(column, n_bins) } -> std::same_as<std::vector<float>>;
    { G::name } -> std::convertible_to<std::string_view>;
};

} // namespace gbrl
