#pragma once
// What a device backend keeps with a prediction cache: the cache's observations and predictions in
// device memory, uploaded at the cache's first use on the device and kept for its life, so that a
// rollout's observations cross to the device once however many minibatches and trees use them.

#include "gbrl/data/feature_view.hpp"
#include "gbrl/data/matrix.hpp"

#include <cstdint>
#include <memory>
#include <span>

namespace gbrl {

/// Opaque backend data of one prediction cache (empty for cpu). A copy starts empty: the copied
/// cache uploads its own at its first device use, so two caches never share device memory.
class backend_attachment {
  public:
    backend_attachment() = default;
    backend_attachment(const backend_attachment&) noexcept {}
    backend_attachment& operator=(const backend_attachment& other) noexcept {
        if (this != &other) data.reset();
        return *this;
    }
    backend_attachment(backend_attachment&&) noexcept = default;
    backend_attachment& operator=(backend_attachment&&) noexcept = default;
    ~backend_attachment() = default;

    /// Made and read by the backend alone (its own type behind the pointer).
    std::shared_ptr<void> data;
};

/// A step's observations given as rows of a prediction cache (a minibatch of a rollout).
struct cache_rows {
    backend_attachment& attachment;
    feature_view observations;     ///< every row of the cache
    const row_matrix& predictions; ///< the cache's predictions (uploaded with the observations)
    std::span<const std::int32_t> rows;
};

} // namespace gbrl
