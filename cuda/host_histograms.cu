// gbrl::cuda: histograms for the host learner (batches with categorical features): the batch's bins
// and split gradients are bound once per tree, and each node's histogram is built on the device
// from its sample indices and copied back.

#include "growth.cuh"

#include <vector>

namespace gbrl::cuda_detail {

namespace {

/// out (total_bins x stride doubles) += histogram of the samples; block (feature, sample chunk).
template <bool Shared>
__global__ void sample_histogram_kernel(const std::uint16_t* bins, int rows, const int* bin_offset, const float* g,
                                        int n_outputs, const int* samples, int n_samples, int per_block, double* out) {
    extern __shared__ double sums[]; // double, as the level histograms (level_histograms.cu)
    const int f = static_cast<int>(blockIdx.x);
    const int stride = 1 + n_outputs;
    const int first_bin = bin_offset[f];
    const int n_bins = bin_offset[f + 1] - first_bin;
    if constexpr (Shared) {
        for (int k = static_cast<int>(threadIdx.x); k < n_bins * stride; k += blockDim.x) sums[k] = 0;
        __syncthreads();
    }
    const int begin = static_cast<int>(blockIdx.y) * per_block;
    const int end = min(n_samples, begin + per_block);
    for (int k = begin + static_cast<int>(threadIdx.x); k < end; k += blockDim.x) {
        const int i = samples[k];
        const int b = bins[static_cast<std::size_t>(f) * rows + i];
        const float* gi = g + static_cast<std::size_t>(i) * n_outputs;
        if constexpr (Shared) {
            atomicAdd(sums + b * stride, 1.0);
            for (int d = 0; d < n_outputs; ++d) atomicAdd(sums + b * stride + 1 + d, static_cast<double>(gi[d]));
        } else {
            double* row = out + static_cast<std::size_t>(first_bin + b) * stride;
            atomicAdd(row, 1.0);
            for (int d = 0; d < n_outputs; ++d) atomicAdd(row + 1 + d, static_cast<double>(gi[d]));
        }
    }
    if constexpr (Shared) {
        __syncthreads();
        for (int k = static_cast<int>(threadIdx.x); k < n_bins * stride; k += blockDim.x)
            if (sums[k] != 0.0) atomicAdd(out + static_cast<std::size_t>(first_bin) * stride + k, sums[k]);
    }
}

} // namespace

void context::bind_batch(const binned_matrix& binned, const row_matrix& split_gradients) {
    context_impl& c = ensure_impl(impl_);
    growth_scratch& s = c.growth;
    const std::size_t cells = binned.bins.size();
    s.bins.reserve(cells);
    GBRL_CUDA_CHECK(cudaMemcpyAsync(s.bins.data(), binned.bins.data(), cells * sizeof(std::uint16_t),
                                    cudaMemcpyHostToDevice, c.stream));
    const std::size_t values = static_cast<std::size_t>(split_gradients.size());
    s.split_gradients.reserve(values);
    GBRL_CUDA_CHECK(cudaMemcpyAsync(s.split_gradients.data(), split_gradients.data(), values * sizeof(float),
                                    cudaMemcpyHostToDevice, c.stream));
    std::vector<int> offsets(binned.bin_offset.size());
    for (std::size_t k = 0; k < offsets.size(); ++k) offsets[k] = to_int32(binned.bin_offset[k], "a bin offset");
    s.n_thresholds.reserve(offsets.size());
    GBRL_CUDA_CHECK(
        cudaMemcpy(s.n_thresholds.data(), offsets.data(), offsets.size() * sizeof(int), cudaMemcpyHostToDevice));
    c.bound = &binned;
}

void context::unbind_batch() {
    if (impl_) impl_->bound = nullptr;
}

void context::build_histogram(const binned_matrix& binned, const row_matrix& split_gradients,
                              std::span<const std::int32_t> samples, histogram& out) {
    context_impl& c = ensure_impl(impl_);
    const bool was_bound = c.bound == &binned;
    if (!was_bound) bind_batch(binned, split_gradients);
    growth_scratch& s = c.growth;
    const int n_samples = to_int32(static_cast<index_t>(samples.size()), "samples");
    const int D = to_int32(split_gradients.cols(), "outputs");
    const int stride = D + 1;
    const int F = to_int32(binned.n_features(), "features");
    const std::size_t values = out.values().size();
    s.samples.reserve(samples.size());
    if (n_samples > 0)
        GBRL_CUDA_CHECK(cudaMemcpyAsync(s.samples.data(), samples.data(), samples.size() * sizeof(std::int32_t),
                                        cudaMemcpyHostToDevice, c.stream));
    s.hist.reserve(values);
    GBRL_CUDA_CHECK(cudaMemsetAsync(s.hist.data(), 0, values * sizeof(double), c.stream));
    index_t widest = 0;
    for (index_t f = 0; f < binned.n_features(); ++f) widest = std::max(widest, binned.n_bins(f));
    const std::size_t shared_bytes = static_cast<std::size_t>(widest) * stride * sizeof(double);
    const index_t wanted = index_t{multiprocessor_count()} * 4;
    index_t chunks = std::max<index_t>(1, wanted / std::max(F, 1));
    chunks = std::min<index_t>(chunks, (n_samples + k_rows_per_histogram_block - 1) / k_rows_per_histogram_block);
    chunks = std::max<index_t>(chunks, 1);
    const int per_block = static_cast<int>((n_samples + chunks - 1) / chunks);
    const dim3 grid(F, static_cast<unsigned>(chunks));
    const int rows = to_int32(binned.rows, "rows");
    if (n_samples > 0) {
        if (shared_bytes <= k_shared_budget)
            GBRL_CUDA_LAUNCH(sample_histogram_kernel<true>, grid, k_histogram, shared_bytes, c.stream, s.bins.data(),
                             rows, s.n_thresholds.data(), s.split_gradients.data(), D, s.samples.data(), n_samples,
                             per_block, s.hist.data());
        else
            GBRL_CUDA_LAUNCH(sample_histogram_kernel<false>, grid, k_histogram, 0, c.stream, s.bins.data(), rows,
                             s.n_thresholds.data(), s.split_gradients.data(), D, s.samples.data(), n_samples, per_block,
                             s.hist.data());
    }
    GBRL_CUDA_CHECK(
        cudaMemcpyAsync(out.values().data(), s.hist.data(), values * sizeof(double), cudaMemcpyDeviceToHost, c.stream));
    GBRL_CUDA_CHECK(cudaStreamSynchronize(c.stream));
    if (!was_bound) c.bound = nullptr;
}

} // namespace gbrl::cuda_detail
