#pragma once
// Recycled histogram storage. A node's histogram is as large as the batch's bins times D + 1
// doubles (half a megabyte at 64 features, 256 bins, D = 3), and a tree needs one per open node;
// taking them from a per-thread pool of released ones means growing a tree allocates none once the
// first tree has grown.

#include "gbrl/split/histogram.hpp"

#include <utility>
#include <vector>

namespace gbrl {

/// A histogram that returns its storage to the calling thread's pool when it is destroyed.
class pooled_histogram {
  public:
    pooled_histogram() = default;
    /// A zeroed histogram of this shape, on storage from the pool where it has some.
    pooled_histogram(index_t total_bins, index_t n_outputs) {
        std::vector<histogram>& spare = pool();
        if (!spare.empty()) {
            hist_ = std::move(spare.back());
            spare.pop_back();
        }
        hist_.reset(total_bins, n_outputs);
        held_ = true;
    }
    pooled_histogram(pooled_histogram&& other) noexcept : hist_(std::move(other.hist_)), held_(other.held_) {
        other.held_ = false;
    }
    pooled_histogram& operator=(pooled_histogram&& other) noexcept {
        if (this != &other) {
            give_back();
            hist_ = std::move(other.hist_);
            held_ = std::exchange(other.held_, false);
        }
        return *this;
    }
    pooled_histogram(const pooled_histogram&) = delete;
    pooled_histogram& operator=(const pooled_histogram&) = delete;
    ~pooled_histogram() { give_back(); }

    [[nodiscard]] bool has_value() const { return held_; }
    histogram& operator*() { return hist_; }
    const histogram& operator*() const { return hist_; }
    histogram* operator->() { return &hist_; }
    const histogram* operator->() const { return &hist_; }

  private:
    /// At most this many spare histograms are kept per thread (a depth-d level holds 2^(d-1) at once).
    static constexpr std::size_t k_max_spare = 64;

    static std::vector<histogram>& pool() {
        thread_local std::vector<histogram> spare;
        return spare;
    }
    void give_back() {
        if (!held_) return;
        held_ = false;
        std::vector<histogram>& spare = pool();
        if (spare.size() < k_max_spare) spare.push_back(std::move(hist_));
    }

    histogram hist_;
    bool held_ = false;
};

} // namespace gbrl
