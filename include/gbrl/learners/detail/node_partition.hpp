#pragma once
// The sample order of a growing tree: every node owns a contiguous range of one index array, and a
// split partitions its range stably, so each node's samples stay in increasing order (sums keep a
// fixed order, and memory is read forwards).

#include "gbrl/data/binned_matrix.hpp"
#include "gbrl/split/split_finder.hpp"

#include <cstdint>
#include <numeric>
#include <span>
#include <vector>

namespace gbrl::detail {

struct sample_range {
    index_t begin = 0;
    index_t end = 0;
    [[nodiscard]] index_t size() const { return end - begin; }
};

class node_partition {
  public:
    explicit node_partition(index_t rows)
        : samples_(static_cast<std::size_t>(rows)), scratch_(static_cast<std::size_t>(rows)) {
        std::iota(samples_.begin(), samples_.end(), 0);
    }

    [[nodiscard]] std::span<const std::int32_t> samples(sample_range range) const {
        return {samples_.data() + range.begin, static_cast<std::size_t>(range.size())};
    }

    /// Splits range by the choice; returns the start of the right part.
    index_t split(sample_range range, const split_choice& choice, const binned_matrix& binned) {
        const std::uint16_t* bins = binned.column(choice.feature);
        const bool categorical = binned.is_categorical(choice.feature);
        const auto bin = static_cast<std::uint16_t>(choice.bin);
        index_t n_left = 0;
        index_t n_right = 0;
        for (index_t k = range.begin; k < range.end; ++k) {
            const std::int32_t i = samples_[static_cast<std::size_t>(k)];
            const bool right = categorical ? bins[i] == bin : bins[i] > bin;
            if (right)
                scratch_[static_cast<std::size_t>(n_right++)] = i;
            else
                samples_[static_cast<std::size_t>(range.begin + n_left++)] = i;
        }
        std::copy(scratch_.begin(), scratch_.begin() + n_right, samples_.begin() + range.begin + n_left);
        return range.begin + n_left;
    }

  private:
    std::vector<std::int32_t> samples_;
    std::vector<std::int32_t> scratch_;
};

} // namespace gbrl::detail
