// gbrl::cuda: binning a batch on the device, as the CPU bins it. The observations are transposed to
// feature-major columns; thresholds are computed as the CPU generators compute them (quantile: each
// column sorted, then v[floor(k n / (n_bins + 1))]; uniform: min + k (max - min) / n_bins in double,
// rounded to float; duplicates removed), and each bin is the lower bound of the value in its
// feature's thresholds.

#include "growth.cuh"

#include <cub/block/block_reduce.cuh>
#include <cub/block/block_scan.cuh>
#include <cub/device/device_segmented_radix_sort.cuh>

#include <vector>

namespace gbrl::cuda_detail {

namespace {

constexpr launch_shape k_select{256, 0};
constexpr launch_shape k_transpose{32 * 8, 0};

// --- binning -------------------------------------------------------------------------------------

/// columns[f][i] = numeric[row i][f], through 32 x 32 shared tiles; row i is rows_of[i] where a
/// cache's rows are gathered, else i.
__global__ void transpose_kernel(const float* numeric, const int* rows_of, int rows, int n_features, float* columns) {
    __shared__ float tile[32][33];
    const int i0 = static_cast<int>(blockIdx.x) * 32;
    const int f0 = static_cast<int>(blockIdx.y) * 32;
    const int tx = static_cast<int>(threadIdx.x % 32);
    const int ty = static_cast<int>(threadIdx.x / 32);
    for (int r = ty; r < 32; r += 8) {
        const int i = i0 + r;
        const int f = f0 + tx;
        if (i < rows && f < n_features) {
            const int source = rows_of != nullptr ? rows_of[i] : i;
            tile[r][tx] = numeric[static_cast<std::size_t>(source) * n_features + f];
        }
    }
    __syncthreads();
    for (int r = ty; r < 32; r += 8) {
        const int f = f0 + r;
        const int i = i0 + tx;
        if (i < rows && f < n_features) columns[static_cast<std::size_t>(f) * rows + i] = tile[tx][r];
    }
}

__global__ void segment_offsets_kernel(int n_segments, int length, int* offsets) {
    const int k = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    if (k <= n_segments) offsets[k] = k * length;
}

/// Candidate c (0 .. n_bins - 1) of feature f, as the CPU generators compute it.
struct candidate_value {
    bool uniform;
    const float* sorted; // quantile: the sorted column
    unsigned long long n;
    unsigned long long parts;
    double low;
    double width;
    __device__ float operator()(int c) const {
        if (uniform) return __double2float_rn(__dadd_rn(low, __dmul_rn(static_cast<double>(c), width)));
        const unsigned long long k = static_cast<unsigned long long>(c) + 1;
        const unsigned long long index = min(n - 1, k * n / parts);
        return sorted[index];
    }
};

/// One block per feature: the feature's thresholds, duplicates removed, and their count.
__global__ void select_thresholds_kernel(const float* columns, const float* sorted, int rows, int n_bins, bool uniform,
                                         float* thresholds, int* n_thresholds) {
    using reduce = cub::BlockReduce<float, 256>;
    using scan = cub::BlockScan<int, 256>;
    __shared__ typename reduce::TempStorage reduce_storage;
    __shared__ typename scan::TempStorage scan_storage;
    __shared__ double low_high[2];
    const int f = static_cast<int>(blockIdx.x);
    const float* column = columns + static_cast<std::size_t>(f) * rows;
    if (uniform) {
        float low = INFINITY;
        float high = -INFINITY;
        for (int i = static_cast<int>(threadIdx.x); i < rows; i += 256) {
            low = fminf(low, column[i]);
            high = fmaxf(high, column[i]);
        }
        const float block_low = reduce(reduce_storage).Reduce(low, [](float a, float b) { return fminf(a, b); });
        __syncthreads();
        const float block_high = reduce(reduce_storage).Reduce(high, [](float a, float b) { return fmaxf(a, b); });
        if (threadIdx.x == 0) {
            low_high[0] = block_low;
            low_high[1] = block_high;
        }
        __syncthreads();
    }
    candidate_value value{uniform,
                          sorted + static_cast<std::size_t>(f) * rows,
                          static_cast<unsigned long long>(rows),
                          static_cast<unsigned long long>(n_bins) + 1,
                          uniform ? low_high[0] : 0.0,
                          uniform ? __ddiv_rn(__dsub_rn(low_high[1], low_high[0]), static_cast<double>(n_bins)) : 0.0};
    float* out = thresholds + static_cast<std::size_t>(f) * n_bins;
    int written = 0;
    for (int chunk = 0; chunk < n_bins; chunk += 256) {
        const int c = chunk + static_cast<int>(threadIdx.x);
        float v = 0;
        int keep = 0;
        if (c < n_bins) {
            v = value(c);
            keep = c == 0 || v > value(c - 1) ? 1 : 0; // candidates never decrease in c
        }
        int position = 0;
        int total = 0;
        scan(scan_storage).ExclusiveSum(keep, position, total);
        __syncthreads();
        if (keep) out[written + position] = v;
        written += total;
    }
    if (threadIdx.x == 0) n_thresholds[f] = written;
}

/// bins[f][i] = number of thresholds of f below x (std::lower_bound's index).
__global__ void bin_kernel(const float* columns, int rows, int n_bins, const float* thresholds, const int* n_thresholds,
                           std::uint16_t* bins) {
    const int i = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    const int f = static_cast<int>(blockIdx.y);
    if (i >= rows) return;
    const float x = columns[static_cast<std::size_t>(f) * rows + i];
    const float* t = thresholds + static_cast<std::size_t>(f) * n_bins;
    int low = 0;
    int high = n_thresholds[f];
    while (low < high) {
        const int middle = (low + high) / 2;
        if (t[middle] < x)
            low = middle + 1;
        else
            high = middle;
    }
    bins[static_cast<std::size_t>(f) * rows + i] = static_cast<std::uint16_t>(low);
}

/// Bins the row-major observations at device address numeric (rows_of: the rows to take, or null).
void bin_device_rows(context_impl& c, const float* numeric, const int* rows_of, int rows, int F,
                     generator_kind generator, int n_bins) {
    growth_scratch& s = c.growth;
    cudaStream_t stream = c.stream;
    const std::size_t cells = static_cast<std::size_t>(rows) * F;
    s.columns.reserve(cells);
    GBRL_CUDA_LAUNCH(transpose_kernel, dim3(blocks_for(rows, 32), blocks_for(F, 32)), k_transpose, 0, stream, numeric,
                     rows_of, rows, F, s.columns.data());
    const float* sorted = s.columns.data();
    if (generator == generator_kind::quantile) {
        s.sorted.reserve(cells);
        s.samples.reserve(static_cast<std::size_t>(F) + 1);
        GBRL_CUDA_LAUNCH(segment_offsets_kernel, dim3(blocks_for(F + 1, 256)), k_elementwise, 0, stream, F, rows,
                         s.samples.data());
        std::size_t temp_bytes = 0;
        GBRL_CUDA_CHECK(cub::DeviceSegmentedRadixSort::SortKeys(nullptr, temp_bytes, s.columns.data(), s.sorted.data(),
                                                                static_cast<int>(cells), F, s.samples.data(),
                                                                s.samples.data() + 1, 0, 32, stream));
        s.sort_temp.reserve(temp_bytes);
        GBRL_CUDA_CHECK(cub::DeviceSegmentedRadixSort::SortKeys(s.sort_temp.data(), temp_bytes, s.columns.data(),
                                                                s.sorted.data(), static_cast<int>(cells), F,
                                                                s.samples.data(), s.samples.data() + 1, 0, 32, stream));
        sorted = s.sorted.data();
    }
    s.thresholds.reserve(static_cast<std::size_t>(F) * n_bins);
    s.n_thresholds.reserve(static_cast<std::size_t>(F));
    GBRL_CUDA_LAUNCH(select_thresholds_kernel, dim3(F), k_select, 0, stream, s.columns.data(), sorted, rows, n_bins,
                     generator == generator_kind::uniform, s.thresholds.data(), s.n_thresholds.data());
    s.bins.reserve(cells);
    GBRL_CUDA_LAUNCH(bin_kernel, dim3(blocks_for(rows, 256), F), k_elementwise, 0, stream, s.columns.data(), rows,
                     n_bins, s.thresholds.data(), s.n_thresholds.data(), s.bins.data());
}

/// Uploads a host batch (rows x F, row stride in floats) and bins it.
void bin_host_rows(context_impl& c, const float* numeric, index_t numeric_stride, int rows, int F,
                   generator_kind generator, int n_bins) {
    growth_scratch& s = c.growth;
    s.numeric.reserve(static_cast<std::size_t>(rows) * F);
    upload_rows(s.numeric.data(), numeric, rows, F, numeric_stride == 0 ? F : numeric_stride, c.stream);
    GBRL_CUDA_CHECK(cudaEventRecord(c.events[1], c.stream));
    bin_device_rows(c, s.numeric.data(), nullptr, rows, F, generator, n_bins);
}

/// The request's numeric observations on the device (a cache's rows: their indices through the
/// staging area), then event 1 and their binning.
void bin_observations(context_impl& c, const growth_request& q, int rows, int F, unsigned char* staging,
                      std::size_t& offset) {
    if (q.from_cache == nullptr) {
        bin_host_rows(c, q.numeric, q.numeric_stride, rows, F, q.generator, q.n_bins);
        return;
    }
    const cache_rows& source = *q.from_cache;
    const cached_batch& batch = attached_batch(source.attachment, source.observations, source.predictions.data(),
                                               source.predictions.cols(), c.stream);
    growth_scratch& s = c.growth;
    upload_staged(s.rows_of.reserve(static_cast<std::size_t>(rows)), source.rows.data(), rows, 1, 1, staging, offset,
                  c.stream);
    GBRL_CUDA_CHECK(cudaEventRecord(c.events[1], c.stream));
    bin_device_rows(c, batch.numeric.data(), s.rows_of.data(), rows, F, q.generator, q.n_bins);
}

/// The gradients and feature weights on the device, through the staging area; returns the split
/// gradients.
const float* upload_gradients(context_impl& c, const growth_request& q, int rows, int D, int F, unsigned char* staging,
                              std::size_t& offset) {
    growth_scratch& s = c.growth;
    upload_staged(s.raw_gradients.reserve(static_cast<std::size_t>(rows) * D), q.raw_gradients, rows, D,
                  q.raw_stride == 0 ? D : q.raw_stride, staging, offset, c.stream);
    upload_staged(s.weights.reserve(static_cast<std::size_t>(F)), q.feature_weights, F, 1, 1, staging, offset,
                  c.stream);
    if (q.criterion == criterion_kind::cosine) return s.raw_gradients.data(); // cosine splits on the raw gradients
    upload_staged(s.split_gradients.reserve(static_cast<std::size_t>(rows) * D), q.split_gradients, rows, D, D, staging,
                  offset, c.stream);
    return s.split_gradients.data();
}

} // namespace

staged_batch stage_batch(context_impl& c, const growth_request& q) {
    staged_batch batch{};
    batch.rows = to_int32(q.rows, "rows");
    batch.n_numeric = to_int32(q.n_numeric, "numeric features");
    batch.n_features = to_int32(q.n_numeric + q.n_categorical, "features");
    batch.n_outputs = to_int32(q.n_outputs, "outputs");
    to_int32(q.rows * std::max(batch.n_features, batch.n_outputs), "the batch size");
    detail::require<value_error>(batch.n_outputs + 1 <= k_max_stride, "gbrl::cuda: device growth takes at most ",
                                 k_max_stride - 1, " outputs, got ", batch.n_outputs);
    std::vector<int> n_categories(static_cast<std::size_t>(q.n_categorical));
    int most_bins = batch.n_numeric > 0 ? q.n_bins : 0;
    for (std::size_t k = 0; k < n_categories.size(); ++k) {
        n_categories[k] = static_cast<int>((*q.categories)[k].size());
        most_bins = std::max(most_bins, n_categories[k]);
    }
    batch.bin_stride = most_bins + 1;
    growth_scratch& s = c.growth;
    // Every feature's bins and candidate counts, numeric first (the numeric binning fills its part),
    // and the gradients' buffers: reserved before any work is enqueued, so that none moves under it.
    s.bins.reserve(static_cast<std::size_t>(q.rows) * batch.n_features);
    s.n_thresholds.reserve(static_cast<std::size_t>(batch.n_features));
    s.weights.reserve(static_cast<std::size_t>(batch.n_features));
    s.raw_gradients.reserve(static_cast<std::size_t>(q.rows) * batch.n_outputs);
    if (q.criterion != criterion_kind::cosine)
        s.split_gradients.reserve(static_cast<std::size_t>(q.rows) * batch.n_outputs);
    // The staging area is refilled below: no copy from it may still be in flight (a failed growth
    // can leave one). The stream is idle here in the trainers' flow, so this costs a few microseconds.
    GBRL_CUDA_CHECK(cudaStreamSynchronize(c.stream));
    const bool split_differs = q.criterion != criterion_kind::cosine;
    unsigned char* staging =
        c.staging.reserve(staged_bytes<float>(q.rows, q.n_outputs) * (split_differs ? 2 : 1) +
                          staged_bytes<double>(batch.n_features, 1) + staged_bytes<std::int32_t>(q.rows, 1) +
                          staged_bytes<std::uint16_t>(q.rows, q.n_categorical) + staged_bytes<int>(q.n_categorical, 1));
    std::size_t offset = 0;
    GBRL_CUDA_CHECK(cudaEventRecord(c.events[0], c.stream));
    if (batch.n_numeric > 0)
        bin_observations(c, q, batch.rows, batch.n_numeric, staging, offset);
    else
        GBRL_CUDA_CHECK(cudaEventRecord(c.events[1], c.stream));
    if (q.n_categorical > 0) {
        upload_staged(s.bins.data() + static_cast<std::size_t>(q.rows) * batch.n_numeric, q.categorical_bins,
                      q.n_categorical, q.rows, q.rows, staging, offset, c.stream);
        upload_staged(s.n_thresholds.data() + batch.n_numeric, n_categories.data(), q.n_categorical, 1, 1, staging,
                      offset, c.stream);
    }
    GBRL_CUDA_CHECK(cudaEventRecord(c.events[2], c.stream));
    // The host stages the gradients while the device bins.
    batch.split_gradients = upload_gradients(c, q, batch.rows, batch.n_outputs, batch.n_features, staging, offset);
    return batch;
}

binned_matrix context::bin_numeric(const feature_view& features, generator_kind generator, int n_bins) {
    context_impl& c = ensure_impl(impl_);
    const int rows = to_int32(features.rows(), "rows");
    const int F = to_int32(features.n_numeric(), "numeric features");
    binned_matrix binned;
    binned.rows = rows;
    binned.n_numeric = F;
    binned.bin_offset.assign(1, 0);
    if (F == 0) return binned;
    GBRL_CUDA_CHECK(cudaEventRecord(c.events[0], c.stream));
    bin_host_rows(c, features.numeric_row(0), rows > 1 ? features.numeric_row(1) - features.numeric_row(0) : F, rows, F,
                  generator, n_bins);
    std::vector<float> thresholds(static_cast<std::size_t>(F) * n_bins);
    std::vector<int> counts(static_cast<std::size_t>(F));
    binned.bins.resize(static_cast<std::size_t>(rows) * F);
    GBRL_CUDA_CHECK(cudaMemcpyAsync(thresholds.data(), c.growth.thresholds.data(), thresholds.size() * sizeof(float),
                                    cudaMemcpyDeviceToHost, c.stream));
    GBRL_CUDA_CHECK(cudaMemcpyAsync(counts.data(), c.growth.n_thresholds.data(), counts.size() * sizeof(int),
                                    cudaMemcpyDeviceToHost, c.stream));
    GBRL_CUDA_CHECK(cudaMemcpyAsync(binned.bins.data(), c.growth.bins.data(),
                                    binned.bins.size() * sizeof(std::uint16_t), cudaMemcpyDeviceToHost, c.stream));
    GBRL_CUDA_CHECK(cudaStreamSynchronize(c.stream));
    for (int f = 0; f < F; ++f) {
        const auto first = thresholds.begin() + static_cast<std::ptrdiff_t>(f) * n_bins;
        binned.thresholds.emplace_back(first, first + counts[static_cast<std::size_t>(f)]);
        binned.bin_offset.push_back(binned.bin_offset.back() + counts[static_cast<std::size_t>(f)] + 1);
    }
    return binned;
}

} // namespace gbrl::cuda_detail
