#pragma once
// Predictions of a fixed sample set, kept current as trees are appended. Trees are only ever added,
// so bringing the cache up to date costs the new trees alone, never a full-ensemble predict.

#include "gbrl/backend/cache_attachment.hpp"
#include "gbrl/data/matrix.hpp"
#include "gbrl/data/string_matrix.hpp"

#include <cstdint>
#include <utility>

namespace gbrl {

namespace detail {
struct cache_access;
}

/// Made by ensemble::make_cache and refreshed by ensemble::update. Holds its own copy of the
/// observations, so the caller's storage may change or go away; a device backend keeps them on the
/// device with the cache too (uploaded once), for update() and for steps on the cache's rows. Like
/// the ensemble, a cache is not for use from two threads at once (a step on its rows may make its
/// device copy).
class prediction_cache {
  public:
    prediction_cache() = default;

    /// rows x n_outputs: bias plus every tree applied so far.
    [[nodiscard]] const row_matrix& predictions() const { return predictions_; }
    /// Number of trees the predictions include.
    [[nodiscard]] index_t n_trees() const { return n_trees_; }
    [[nodiscard]] index_t rows() const { return predictions_.rows(); }
    [[nodiscard]] const row_matrix& numeric() const { return numeric_; }
    [[nodiscard]] const code_matrix& codes() const { return codes_; }

  private:
    friend struct detail::cache_access;
    prediction_cache(row_matrix numeric, code_matrix codes, row_matrix predictions, index_t n_trees,
                     std::uint64_t owner)
        : numeric_(std::move(numeric)), codes_(std::move(codes)), predictions_(std::move(predictions)),
          n_trees_(n_trees), owner_(owner) {}

    row_matrix numeric_;
    code_matrix codes_;
    row_matrix predictions_;
    index_t n_trees_ = 0;
    std::uint64_t owner_ = 0; ///< the lineage of the ensemble that last updated it (0: none)
    /// The strings, where made from strings the dictionary did not all know yet (else empty).
    string_matrix strings_;
    /// The backend's copy of the observations and predictions (cuda: device memory; cpu: empty).
    /// Mutable: steps on a const cache's rows may make it.
    mutable backend_attachment attachment_;
};

namespace detail {
/// The ensemble's way to refresh a cache it made.
struct cache_access {
    static row_matrix& predictions(prediction_cache& cache) { return cache.predictions_; }
    static index_t& n_trees(prediction_cache& cache) { return cache.n_trees_; }
    static code_matrix& codes(prediction_cache& cache) { return cache.codes_; }
    static string_matrix& strings(prediction_cache& cache) { return cache.strings_; }
    static std::uint64_t owner(const prediction_cache& cache) { return cache.owner_; }
    static std::uint64_t& owner(prediction_cache& cache) { return cache.owner_; }
    static backend_attachment& attachment(const prediction_cache& cache) { return cache.attachment_; }
    static prediction_cache make(row_matrix numeric, code_matrix codes, row_matrix predictions, index_t n_trees,
                                 std::uint64_t owner) {
        return {std::move(numeric), std::move(codes), std::move(predictions), n_trees, owner};
    }
};
} // namespace detail

} // namespace gbrl
