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
        spares& pool = thread_pool();
        if (!pool.histograms.empty()) {
            hist_ = std::move(pool.histograms.back());
            pool.histograms.pop_back();
            pool.bytes -= bytes_of(hist_);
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
    /// At most this many spare histograms are kept per thread (a depth-d level holds 2^(d-1) at once),
    static constexpr std::size_t k_max_spare = 64;
    /// and at most this many bytes of them: the histograms of a very wide batch are freed instead.
    static constexpr std::size_t k_max_spare_bytes = std::size_t{256} << 20;

    struct spares {
        std::vector<histogram> histograms;
        std::size_t bytes = 0;
        // Reserved up front, so that giving a histogram back (in a destructor) never allocates.
        spares() { histograms.reserve(k_max_spare); }
    };
    static spares& thread_pool() {
        thread_local spares pool;
        return pool;
    }
    static std::size_t bytes_of(const histogram& hist) { return hist.values().size() * sizeof(double); }

    void give_back() noexcept {
        if (!held_) return;
        held_ = false;
        spares& pool = thread_pool();
        const std::size_t bytes = bytes_of(hist_);
        if (pool.histograms.size() < k_max_spare && pool.bytes + bytes <= k_max_spare_bytes) {
            pool.histograms.push_back(std::move(hist_)); // within the reserved capacity: no allocation
            pool.bytes += bytes;
        }
        hist_ = histogram();
    }

    histogram hist_;
    bool held_ = false;
};

} // namespace gbrl
