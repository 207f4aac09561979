#pragma once
// What every translation unit of gbrl::cuda shares: checked CUDA calls, checked launches with
// constexpr launch shapes, geometrically grown device buffers, and the context's implementation.

#include "gbrl/backend/cuda.hpp"

#include <cuda_runtime.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace gbrl::cuda_detail {

/// Throws cuda_error naming the call when a CUDA runtime call fails.
inline void check(cudaError_t status, const char* call) {
    if (status != cudaSuccess)
        throw cuda_error(detail::concat("gbrl::cuda: ", call, " failed: ", cudaGetErrorName(status), " (",
                                        cudaGetErrorString(status), ")"));
}
#define GBRL_CUDA_CHECK(call) ::gbrl::cuda_detail::check((call), #call)

/// A kernel's launch shape: threads per block and dynamic shared memory, fixed at compile time; the
/// grid is computed from the problem at each launch.
struct launch_shape {
    unsigned threads = 256;
    std::size_t shared_bytes = 0;
};

/// Launches kernel<<<grid, shape>>>(args...) on the stream and checks the launch, naming the kernel.
template <class... Params, class... Args>
void launch(const char* name, void (*kernel)(Params...), dim3 grid, launch_shape shape, std::size_t shared_bytes,
            cudaStream_t stream, Args&&... args) {
    if (grid.x == 0 || grid.y == 0 || grid.z == 0) return;
    kernel<<<grid, shape.threads, shared_bytes, stream>>>(std::forward<Args>(args)...);
    const cudaError_t status = cudaGetLastError();
    if (status != cudaSuccess)
        throw cuda_error(detail::concat("gbrl::cuda: launch of ", name, " failed: ", cudaGetErrorName(status), " (",
                                        cudaGetErrorString(status), ")"));
}
#define GBRL_CUDA_LAUNCH(kernel, grid, shape, shared, stream, ...)                                                     \
    ::gbrl::cuda_detail::launch(#kernel, kernel, grid, shape, shared, stream, __VA_ARGS__)

inline unsigned blocks_for(index_t items, unsigned per_block) {
    return static_cast<unsigned>((items + per_block - 1) / per_block);
}

/// Device memory for n elements of T, grown geometrically (capacity doubles) and kept.
template <class T> class device_buffer {
  public:
    device_buffer() = default;
    device_buffer(const device_buffer&) = delete;
    device_buffer& operator=(const device_buffer&) = delete;
    device_buffer(device_buffer&& other) noexcept { swap(other); }
    device_buffer& operator=(device_buffer&& other) noexcept {
        device_buffer moved(std::move(other));
        swap(moved);
        return *this;
    }
    ~device_buffer() {
        if (data_ != nullptr) cudaFree(data_); // never throws from a destructor
    }
    void swap(device_buffer& other) noexcept {
        std::swap(data_, other.data_);
        std::swap(capacity_, other.capacity_);
    }

    /// Makes room for n elements; keep_contents copies the old elements over when it moves.
    T* reserve(std::size_t n, bool keep_contents = false, std::size_t used = 0) {
        if (n <= capacity_) return data_;
        const std::size_t capacity = grown_capacity(n);
        T* fresh = nullptr;
        GBRL_CUDA_CHECK(cudaMalloc(reinterpret_cast<void**>(&fresh), capacity * sizeof(T)));
        if (keep_contents && used > 0) {
            const cudaError_t status = cudaMemcpy(fresh, data_, used * sizeof(T), cudaMemcpyDeviceToDevice);
            if (status != cudaSuccess) {
                cudaFree(fresh);
                check(status, "cudaMemcpy(device to device) growing a buffer");
            }
        }
        if (data_ != nullptr) GBRL_CUDA_CHECK(cudaFree(data_));
        data_ = fresh;
        capacity_ = capacity;
        return data_;
    }
    [[nodiscard]] T* data() const { return data_; }
    [[nodiscard]] std::size_t capacity() const { return capacity_; }
    [[nodiscard]] std::size_t bytes() const { return capacity_ * sizeof(T); }

  private:
    /// Geometric growth: doubling while under 64 KiB, then by a sixteenth, so that the ensemble's
    /// trees, appended a few at a time, leave at most about 6% of their buffers unused. The CUDA
    /// backend's target is at most 250 bytes a depth-4 tree of 232: doubling allocated 388 at
    /// K = 100,000; this rule, in a model of the mirror's reservations, 237 there and at most 250 from
    /// 10,000 to 300,000 trees, for 324 reallocations (each a copy at device bandwidth) over 300,000
    /// trees against 61; an H100 measured 241.9 at K = 100,000 with the trees appended 100 at a time
    /// (docs/cuda.md).
    /// A first reservation is exact.
    [[nodiscard]] std::size_t grown_capacity(std::size_t n) const {
        constexpr std::size_t k_doubling_bytes = std::size_t{64} << 10;
        const std::size_t grown = capacity_ * sizeof(T) < k_doubling_bytes ? capacity_ * 2 : capacity_ + capacity_ / 16;
        return std::max<std::size_t>({n, grown, 64});
    }

    T* data_ = nullptr;
    std::size_t capacity_ = 0;
};

/// Page-locked host memory, grown geometrically and kept: the staging area of the small uploads of
/// a tree's growth (gradients, weights, a cache's rows), whose copies then run truly asynchronously
/// while the device bins. A pageable source would make the driver wait for the stream instead.
class pinned_staging {
  public:
    pinned_staging() = default;
    pinned_staging(const pinned_staging&) = delete;
    pinned_staging& operator=(const pinned_staging&) = delete;
    ~pinned_staging() {
        if (data_ != nullptr) cudaFreeHost(data_); // never throws from a destructor
    }
    /// Room for at least bytes; the contents are not kept. Only call it while no copy from the
    /// staging area is in flight.
    unsigned char* reserve(std::size_t bytes) {
        if (bytes <= capacity_) return data_;
        std::size_t capacity = std::max<std::size_t>(capacity_ * 2, 4096);
        while (capacity < bytes) capacity *= 2;
        if (data_ != nullptr) GBRL_CUDA_CHECK(cudaFreeHost(data_));
        data_ = nullptr;
        capacity_ = 0;
        GBRL_CUDA_CHECK(cudaHostAlloc(reinterpret_cast<void**>(&data_), capacity, cudaHostAllocDefault));
        capacity_ = capacity;
        return data_;
    }

  private:
    unsigned char* data_ = nullptr;
    std::size_t capacity_ = 0;
};

/// Copies a host matrix (rows x cols, row stride in elements) into the staging area at *offset
/// (advanced past it, 16-byte aligned), then enqueues its copy to the dense device matrix.
template <class T>
void upload_staged(T* device, const T* host, index_t rows, index_t cols, index_t stride, unsigned char* staging,
                   std::size_t& offset, cudaStream_t stream) {
    if (rows == 0 || cols == 0) return;
    T* staged = reinterpret_cast<T*>(staging + offset);
    const auto row_bytes = static_cast<std::size_t>(cols) * sizeof(T);
    if (stride == cols)
        std::memcpy(staged, host, static_cast<std::size_t>(rows) * row_bytes);
    else
        for (index_t i = 0; i < rows; ++i) std::memcpy(staged + i * cols, host + i * stride, row_bytes);
    const std::size_t bytes = static_cast<std::size_t>(rows) * row_bytes;
    GBRL_CUDA_CHECK(cudaMemcpyAsync(device, staged, bytes, cudaMemcpyHostToDevice, stream));
    offset += (bytes + 15) / 16 * 16;
}

/// Bytes upload_staged takes for rows x cols elements of T.
template <class T> std::size_t staged_bytes(index_t rows, index_t cols) {
    return (static_cast<std::size_t>(rows * cols) * sizeof(T) + 15) / 16 * 16;
}

/// One condition of a mirrored tree, 8 bytes: numeric features compare x > value; categorical ones
/// (feature >= n_numeric) compare code == category, the category's bits stored in value.
struct device_condition {
    std::int32_t feature;
    float value;
};
/// One node of a mirrored greedy tree, 12 bytes: an inner node (feature >= 0) goes to left or
/// left + 1; a leaf stores -1 - its leaf index in feature.
struct device_node {
    std::int32_t feature;
    std::int32_t left;
    float value;
};

/// A forest's trees on the device: conditions (oblivious) or nodes (greedy), leaf values, and the
/// per-tree offsets into both; appended tree by tree, storage grown geometrically.
struct device_forest {
    device_buffer<device_condition> conditions;
    device_buffer<device_node> nodes;
    device_buffer<float> leaves;
    device_buffer<std::int32_t> structure_begin; ///< n_trees + 1 offsets into conditions or nodes
    device_buffer<std::int32_t> leaf_begin;      ///< n_trees + 1 offsets into leaves (floats)
    index_t n_trees = 0;
    std::size_t n_structure = 0;
    std::size_t n_leaves = 0;
    bool greedy = false;
    index_t n_outputs = 0;
    index_t n_numeric = 0;
    [[nodiscard]] std::size_t bytes() const {
        return conditions.bytes() + nodes.bytes() + leaves.bytes() + structure_begin.bytes() + leaf_begin.bytes();
    }
};

/// Device scratch of tree growth, kept between trees.
struct growth_scratch {
    device_buffer<float> numeric; ///< rows x F row-major, as uploaded
    device_buffer<float> columns; ///< F x rows, feature-major
    device_buffer<float> sorted;  ///< F x rows, each column sorted (quantile)
    device_buffer<unsigned char> sort_temp;
    device_buffer<float> thresholds;          ///< F x n_bins
    device_buffer<std::int32_t> n_thresholds; ///< F
    device_buffer<std::uint16_t> bins;        ///< F x rows
    device_buffer<float> split_gradients;
    device_buffer<float> raw_gradients;
    device_buffer<double> weights;
    device_buffer<double> hist; ///< two levels of histograms
    device_buffer<std::int32_t> node_of;
    device_buffer<std::int32_t> counts; ///< per node of the next level
    device_buffer<double>
        level_score; ///< oblivious: the scores per (node, feature, candidate), then the best per feature
    device_buffer<unsigned char> node_flags; ///< oblivious: the side flags per (node, feature, candidate)
    device_buffer<std::int32_t> state;       ///< chosen features/bins per level, flags
    device_buffer<double> leaf_sums;
    device_buffer<std::int32_t> samples;
    device_buffer<std::int32_t> rows_of;  ///< a step on cache rows: the rows, uploaded
    device_buffer<double> node_gain;      ///< greedy: best gain per (node, feature) of a level
    device_buffer<std::int32_t> node_bin; ///< its candidate (-1: none); oblivious: the best per feature
};

/// Copies a host matrix (rows x cols, row stride in elements) to a dense device matrix.
template <class T>
void upload_rows(T* device, const T* host, index_t rows, index_t cols, index_t stride, cudaStream_t stream) {
    if (rows == 0 || cols == 0) return;
    if (stride == cols || rows == 1)
        GBRL_CUDA_CHECK(cudaMemcpyAsync(device, host, static_cast<std::size_t>(rows * cols) * sizeof(T),
                                        cudaMemcpyHostToDevice, stream));
    else
        GBRL_CUDA_CHECK(cudaMemcpy2DAsync(device, static_cast<std::size_t>(cols) * sizeof(T), host,
                                          static_cast<std::size_t>(stride) * sizeof(T),
                                          static_cast<std::size_t>(cols) * sizeof(T), static_cast<std::size_t>(rows),
                                          cudaMemcpyHostToDevice, stream));
}

/// A prediction cache's observations and predictions in device memory: the cuda backend's
/// backend_attachment, uploaded at the cache's first device use and kept for its life.
struct cached_batch {
    device_buffer<float> numeric;      ///< rows x n_numeric, row-major
    device_buffer<std::int32_t> codes; ///< rows x n_categorical, row-major
    device_buffer<float> predictions;  ///< rows x n_outputs, row-major: equal to the cache's
    index_t rows = 0;
    index_t n_numeric = 0;
    index_t n_categorical = 0;
    index_t n_outputs = 0;
};

/// The cache's device copy; made (observations and predictions uploaded on the stream) where the
/// attachment is empty or was made for another shape.
inline cached_batch& attached_batch(backend_attachment& attachment, const feature_view& observations,
                                    const float* predictions, index_t n_outputs, cudaStream_t stream) {
    auto* batch = static_cast<cached_batch*>(attachment.data.get());
    if (batch != nullptr && batch->rows == observations.rows() && batch->n_numeric == observations.n_numeric() &&
        batch->n_categorical == observations.n_categorical() && batch->n_outputs == n_outputs)
        return *batch;
    auto fresh = std::make_shared<cached_batch>();
    const index_t rows = observations.rows();
    fresh->rows = rows;
    fresh->n_numeric = observations.n_numeric();
    fresh->n_categorical = observations.n_categorical();
    fresh->n_outputs = n_outputs;
    fresh->numeric.reserve(static_cast<std::size_t>(rows * fresh->n_numeric));
    fresh->codes.reserve(static_cast<std::size_t>(rows * fresh->n_categorical));
    fresh->predictions.reserve(static_cast<std::size_t>(rows * n_outputs));
    if (rows > 0 && fresh->n_numeric > 0)
        upload_rows(fresh->numeric.data(), observations.numeric_row(0), rows, fresh->n_numeric,
                    rows > 1 ? observations.numeric_row(1) - observations.numeric_row(0) : fresh->n_numeric, stream);
    if (rows > 0 && fresh->n_categorical > 0)
        upload_rows(fresh->codes.data(), observations.code_row(0), rows, fresh->n_categorical,
                    rows > 1 ? observations.code_row(1) - observations.code_row(0) : fresh->n_categorical, stream);
    if (rows > 0) upload_rows(fresh->predictions.data(), predictions, rows, n_outputs, n_outputs, stream);
    attachment.data = fresh;
    return *fresh;
}

struct context_impl {
    cudaStream_t stream = nullptr;
    cudaEvent_t events[5] = {};
    device_forest forest;
    growth_scratch growth;
    pinned_staging staging; ///< growth's small uploads
    // Prediction scratch.
    device_buffer<float> features;
    device_buffer<std::int32_t> codes;
    device_buffer<float> predictions;
    device_buffer<float> partials;
    // The bound batch of host-learner growth.
    const binned_matrix* bound = nullptr;
    growth_timing timing;
    float predict_kernel_ms = 0;

    context_impl();
    ~context_impl();
    context_impl(const context_impl&) = delete;
    context_impl& operator=(const context_impl&) = delete;
};

/// The context's implementation, made on first use.
inline context_impl& ensure_impl(std::unique_ptr<context_impl>& impl) {
    if (!impl) impl = std::make_unique<context_impl>();
    return *impl;
}

/// Streaming multiprocessors of the current device (asked once).
inline int multiprocessor_count() {
    static const int count = [] {
        int device = 0;
        GBRL_CUDA_CHECK(cudaGetDevice(&device));
        int n = 0;
        GBRL_CUDA_CHECK(cudaDeviceGetAttribute(&n, cudaDevAttrMultiProcessorCount, device));
        return n;
    }();
    return count;
}

/// value as the device layout's 32-bit index, or a value_error naming what it is.
inline std::int32_t to_int32(index_t value, const char* what) {
    detail::require<value_error>(value >= 0 && value < (index_t{1} << 31), "gbrl::cuda: ", what, " (", value,
                                 ") does not fit the device's 32-bit indices");
    return static_cast<std::int32_t>(value);
}

} // namespace gbrl::cuda_detail
