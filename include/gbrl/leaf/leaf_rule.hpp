#pragma once
// The leaf-rule concept: a leaf's vector from the raw gradients of the samples that reach it.

#include "gbrl/data/matrix.hpp"

#include <concepts>
#include <cstdint>
#include <span>
#include <string_view>

namespace gbrl {

/// leaf_values(raw, samples, out) writes raw.cols() floats; samples may be empty.
template <class L>
concept leaf_rule = requires(const matrix_cref& raw, std::span<const std::int32_t> samples, float* out) {
    { L::name } -> std::convertible_to<std::string_view>;
    { L::leaf_values(raw, samples, out) } -> std::same_as<void>;
};

} // namespace gbrl
