#pragma once
// Observation and action spaces, after Gymnasium's spaces.Discrete and spaces.Box.

#include "gbrl/core/config.hpp"

#include <cmath>
#include <cstddef>
#include <functional> // for std::multiplies
#include <numeric>
#include <ranges>
#include <vector>

namespace gbrl {

/// The integers {0, ..., n - 1} (Gymnasium's Discrete(n) with start 0).
struct discrete_space {
    index_t n = 0;

    [[nodiscard]] bool contains(index_t action) const { return action >= 0 && action < n; }
};

/// A box of real vectors, low <= x <= high componentwise (Gymnasium's Box).
///
/// The bounds are those of Gymnasium's float32 Box, stored as doubles: each is a float value, so a
/// float observation that Gymnasium's Box contains is contained here too.
struct box_space {
    std::vector<double> low;
    std::vector<double> high;
    std::vector<index_t> shape;

    /// Number of components: the product of the shape.
    [[nodiscard]] index_t size() const {
        return std::accumulate(shape.begin(), shape.end(), index_t{1}, std::multiplies<>{});
    }

    /// True when values has size() components, none NaN, each within its bounds.
    template <std::ranges::sized_range Values> [[nodiscard]] bool contains(const Values& values) const {
        if (static_cast<index_t>(std::ranges::size(values)) != size()) return false;
        std::size_t i = 0;
        for (const auto value : values) {
            const auto x = static_cast<double>(value);
            // NaN fails both comparisons, so it is outside every box.
            if (!(x >= low[i] && x <= high[i])) return false;
            ++i;
        }
        return true;
    }
};

} // namespace gbrl
