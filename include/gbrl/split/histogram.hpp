#pragma once
// Per-node histograms: for every (feature, bin), the count and the D sums of split gradients.

#include "gbrl/data/binned_matrix.hpp"

#include <algorithm>
#include <span>
#include <vector>

namespace gbrl {

/// One node's histogram: total_bins rows of D + 1 doubles, [count, sum_0 .. sum_{D-1}], features in
/// the binned matrix's order. Doubles keep sibling subtraction accurate to the last float bit of
/// the gradients.
class histogram {
  public:
    histogram() = default;
    histogram(index_t total_bins, index_t n_outputs) { reset(total_bins, n_outputs); }

    void reset(index_t total_bins, index_t n_outputs) {
        total_bins_ = total_bins;
        stride_ = n_outputs + 1;
        values_.assign(static_cast<std::size_t>(total_bins * stride_), 0.0);
    }

    [[nodiscard]] index_t total_bins() const { return total_bins_; }
    [[nodiscard]] index_t stride() const { return stride_; }
    [[nodiscard]] index_t n_outputs() const { return stride_ - 1; }
    double* row(index_t bin) { return values_.data() + bin * stride_; }
    [[nodiscard]] const double* row(index_t bin) const { return values_.data() + bin * stride_; }
    [[nodiscard]] std::span<const double> values() const { return values_; }
    std::span<double> values() { return values_; }

    /// this = parent - sibling: the histogram of the other child, without touching its samples.
    void assign_difference(const histogram& parent, const histogram& sibling) {
        values_.resize(parent.values_.size());
        total_bins_ = parent.total_bins_;
        stride_ = parent.stride_;
        for (std::size_t k = 0; k < values_.size(); ++k) values_[k] = parent.values_[k] - sibling.values_[k];
    }

  private:
    index_t total_bins_ = 0;
    index_t stride_ = 1;
    std::vector<double> values_;
};

/// Sums one feature's bins of a histogram row by row into total (D + 1 doubles).
inline void feature_total(const histogram& hist, const binned_matrix& binned, index_t feature, double* total) {
    std::fill(total, total + hist.stride(), 0.0);
    for (index_t b = binned.bin_offset[feature]; b < binned.bin_offset[feature + 1]; ++b) {
        const double* row = hist.row(b);
        for (index_t k = 0; k < hist.stride(); ++k) total[k] += row[k];
    }
}

} // namespace gbrl
