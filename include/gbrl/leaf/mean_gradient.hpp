#pragma once
// The paper's leaf rule.

#include "gbrl/leaf/leaf_rule.hpp"

#include <span>
#include <string_view>
#include <vector>

namespace gbrl {

/// Models leaf_rule: the mean raw gradient of the leaf's samples (GBRL, Algorithm 1), summed in
/// double in sample order; an empty leaf stores 0.
struct mean_gradient {
    static constexpr std::string_view name = "mean_gradient";

    static void leaf_values(const matrix_cref& raw, std::span<const std::int32_t> samples, float* out) {
        const index_t n_outputs = raw.cols();
        std::vector<double> sum(static_cast<std::size_t>(n_outputs), 0.0);
        for (const std::int32_t i : samples)
            for (index_t d = 0; d < n_outputs; ++d) sum[static_cast<std::size_t>(d)] += raw(i, d);
        const double scale = samples.empty() ? 0.0 : 1.0 / static_cast<double>(samples.size());
        for (index_t d = 0; d < n_outputs; ++d) out[d] = static_cast<float>(sum[static_cast<std::size_t>(d)] * scale);
    }
};

} // namespace gbrl
