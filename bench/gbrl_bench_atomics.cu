// gbrl_bench_atomics: what one level histogram of gbrl's device growth costs on this card, by the
// type of its shared-memory sums (the CUDA backend's aim: "atomics over their rate").
//
//   gbrl_bench_atomics [--out atomics.json]
//
// The kernel has the shape of cuda/level_histograms.cu at level 0 of the benchmark's fit
// (N = 65,536 rows, F = 64 features, 257 bins a feature, D = 3 outputs, so 4 atomic adds per
// (sample, feature)): blocks of (feature group, sample chunk), sums in shared memory, flushed with
// global atomics. It runs with int32, float, double and uint64 sums, uint64 sums made of two 32-bit adds, with the same
// work but no atomics (the loop's floor: bins and gradients read, sums in registers), and with the flush alone. Bins
// are uniform random, as quantile bins are. Times are medians of 21 launches (CUDA events); ratios are against the
// int32 kernel of the same run.

#include <cuda_runtime.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace {

constexpr int k_rows = 65536;
constexpr int k_features = 64;
constexpr int k_bin_stride = 257;
constexpr int k_outputs = 3;
constexpr int k_values = k_outputs + 1; // a count and the gradients
constexpr int k_threads = 256;
constexpr std::size_t k_shared_budget = 48 * 1024;
constexpr int k_repetitions = 21;

void check(cudaError_t status, const char* what) {
    if (status == cudaSuccess) return;
    std::fprintf(stderr, "gbrl_bench_atomics: %s failed: %s\n", what, cudaGetErrorString(status));
    std::exit(1);
}

/// The value added for a gradient: the float itself, or a fixed-point integer of it.
template <class T> __device__ T as_sum(float g) {
    if constexpr (std::is_floating_point_v<T>)
        return static_cast<T>(g);
    else
        return static_cast<T>(static_cast<long long>(g * 1048576.0f)); // 2^20 (wraps as integers do)
}

/// A 64-bit add into two 32-bit words (low first) with two native 32-bit atomics: the low word's
/// carry goes into the high word. The sum is exact modulo 2^64 in any order, so fixed-point sums
/// made this way are the same from run to run.
__device__ inline void add_two_words(unsigned long long* sum, unsigned long long x) {
    auto* words = reinterpret_cast<unsigned*>(sum);
    const auto low = static_cast<unsigned>(x);
    const unsigned old = atomicAdd(words, low);
    const unsigned high = static_cast<unsigned>(x >> 32) + (old + low < old ? 1u : 0u);
    if (high != 0) atomicAdd(words + 1, high);
}

// atomics: atomicAdd of T; two_words: add_two_words (T = unsigned long long, fixed point).
enum class mode { atomics, two_words, registers_only, flush_only };

template <class T, mode Mode>
__global__ void level_histogram(const std::uint16_t* bins, const float* gradients, int features_per_block,
                                int rows_per_block, T* hist) {
    extern __shared__ unsigned char raw[];
    T* sums = reinterpret_cast<T*>(raw);
    const int f0 = static_cast<int>(blockIdx.x) * features_per_block;
    const int n_f = min(features_per_block, k_features - f0);
    const int per_feature = k_bin_stride * k_values;
    for (int k = static_cast<int>(threadIdx.x); k < n_f * per_feature; k += blockDim.x) sums[k] = T{};
    __syncthreads();
    const int begin = static_cast<int>(blockIdx.y) * rows_per_block;
    const int end = min(k_rows, begin + rows_per_block);
    T kept{};
    if constexpr (Mode != mode::flush_only) {
        for (int i = begin + static_cast<int>(threadIdx.x); i < end; i += blockDim.x) {
            const float* g = gradients + static_cast<std::size_t>(i) * k_outputs;
            for (int f = 0; f < n_f; ++f) {
                const int b = bins[static_cast<std::size_t>(f0 + f) * k_rows + i];
                T* row = sums + f * per_feature + b * k_values;
                if constexpr (Mode == mode::atomics) {
                    atomicAdd(row, T{1});
                    for (int d = 0; d < k_outputs; ++d) atomicAdd(row + 1 + d, as_sum<T>(g[d]));
                } else if constexpr (Mode == mode::two_words) {
                    add_two_words(row, 1);
                    for (int d = 0; d < k_outputs; ++d) add_two_words(row + 1 + d, as_sum<T>(g[d]));
                } else {
                    kept += static_cast<T>(b);
                    for (int d = 0; d < k_outputs; ++d) kept += as_sum<T>(g[d]);
                }
            }
        }
    }
    __syncthreads();
    if constexpr (Mode == mode::registers_only) {
        if (kept == T{12345}) sums[threadIdx.x] = kept; // keeps the loop; never true for this data
        __syncthreads();
    }
    for (int k = static_cast<int>(threadIdx.x); k < n_f * per_feature; k += blockDim.x) {
        const T v = Mode == mode::flush_only ? T{1} : sums[k];
        if (v == T{}) continue;
        atomicAdd(hist + static_cast<std::size_t>(f0) * per_feature + k, v);
    }
}

struct result {
    std::string name;
    double ms;
    double shared_atomics;
    double global_atomics;                // at most: the flush skips sums that stayed zero
    std::vector<unsigned char> histogram; // the last launch's sums, as bytes
};

template <class T, mode Mode> result time_kernel(const char* name, const std::uint16_t* bins, const float* gradients) {
    const std::size_t feature_bytes = sizeof(T) * k_bin_stride * k_values;
    // The level-0 rule of enqueue_level_histograms: as many features as fit, but 8 groups at least.
    const int features_per_block =
        std::max(1, std::min<int>(static_cast<int>(k_shared_budget / feature_bytes), (k_features + 7) / 8));
    const int feature_groups = (k_features + features_per_block - 1) / features_per_block;
    int sms = 0;
    check(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, 0), "cudaDeviceGetAttribute");
    const int chunks = std::max(1, std::min(sms * 4 / feature_groups, (k_rows + 4095) / 4096));
    const int rows_per_block = (k_rows + chunks - 1) / chunks;
    T* hist = nullptr;
    const std::size_t hist_values = static_cast<std::size_t>(k_features) * k_bin_stride * k_values;
    check(cudaMalloc(&hist, hist_values * sizeof(T)), "cudaMalloc");
    cudaEvent_t start;
    cudaEvent_t stop;
    check(cudaEventCreate(&start), "cudaEventCreate");
    check(cudaEventCreate(&stop), "cudaEventCreate");
    std::vector<double> times;
    for (int k = 0; k < k_repetitions + 2; ++k) {
        check(cudaMemset(hist, 0, hist_values * sizeof(T)), "cudaMemset");
        check(cudaEventRecord(start), "cudaEventRecord");
        level_histogram<T, Mode><<<dim3(feature_groups, chunks), k_threads, features_per_block * feature_bytes>>>(
            bins, gradients, features_per_block, rows_per_block, hist);
        check(cudaGetLastError(), name);
        check(cudaEventRecord(stop), "cudaEventRecord");
        check(cudaEventSynchronize(stop), "cudaEventSynchronize");
        float ms = 0;
        check(cudaEventElapsedTime(&ms, start, stop), "cudaEventElapsedTime");
        if (k >= 2) times.push_back(ms); // two warm-up launches
    }
    std::sort(times.begin(), times.end());
    std::vector<unsigned char> histogram(hist_values * sizeof(T));
    check(cudaMemcpy(histogram.data(), hist, histogram.size(), cudaMemcpyDeviceToHost), "cudaMemcpy");
    check(cudaFree(hist), "cudaFree");
    check(cudaEventDestroy(start), "cudaEventDestroy");
    check(cudaEventDestroy(stop), "cudaEventDestroy");
    const bool adds = Mode == mode::atomics || Mode == mode::two_words;
    const double atomics = adds ? static_cast<double>(k_rows) * k_features * k_values : 0.0;
    const double flushed = static_cast<double>(chunks) * hist_values;
    return {name, times[times.size() / 2], atomics, flushed, std::move(histogram)};
}

} // namespace

int main(int argc, char** argv) {
    std::string out;
    for (int k = 1; k + 1 < argc; ++k)
        if (std::string(argv[k]) == "--out") out = argv[k + 1];

    std::mt19937 random(7);
    std::vector<std::uint16_t> bins(static_cast<std::size_t>(k_rows) * k_features);
    std::uniform_int_distribution<int> bin(0, k_bin_stride - 1);
    for (auto& b : bins) b = static_cast<std::uint16_t>(bin(random));
    std::vector<float> gradients(static_cast<std::size_t>(k_rows) * k_outputs);
    std::normal_distribution<float> normal(0.0f, 1.0f);
    for (auto& g : gradients) g = normal(random);
    std::uint16_t* device_bins = nullptr;
    float* device_gradients = nullptr;
    check(cudaMalloc(&device_bins, bins.size() * sizeof(std::uint16_t)), "cudaMalloc");
    check(cudaMalloc(&device_gradients, gradients.size() * sizeof(float)), "cudaMalloc");
    check(cudaMemcpy(device_bins, bins.data(), bins.size() * sizeof(std::uint16_t), cudaMemcpyHostToDevice),
          "cudaMemcpy");
    check(cudaMemcpy(device_gradients, gradients.data(), gradients.size() * sizeof(float), cudaMemcpyHostToDevice),
          "cudaMemcpy");

    cudaDeviceProp properties{};
    check(cudaGetDeviceProperties(&properties, 0), "cudaGetDeviceProperties");
    int clock_khz = 0;
    check(cudaDeviceGetAttribute(&clock_khz, cudaDevAttrClockRate, 0), "cudaDeviceGetAttribute");
    const int sms = properties.multiProcessorCount;

    std::vector<result> results;
    results.push_back(time_kernel<int, mode::atomics>("shared int32 sums", device_bins, device_gradients));
    results.push_back(time_kernel<float, mode::atomics>("shared float sums", device_bins, device_gradients));
    results.push_back(time_kernel<double, mode::atomics>("shared double sums", device_bins, device_gradients));
    results.push_back(
        time_kernel<unsigned long long, mode::atomics>("shared uint64 sums", device_bins, device_gradients));
    results.push_back(time_kernel<unsigned long long, mode::two_words>("shared uint64 as two uint32 adds", device_bins,
                                                                       device_gradients));
    results.push_back(
        time_kernel<float, mode::registers_only>("no atomics (float, registers)", device_bins, device_gradients));
    results.push_back(
        time_kernel<double, mode::registers_only>("no atomics (double, registers)", device_bins, device_gradients));
    results.push_back(time_kernel<float, mode::flush_only>("flush only (float)", device_bins, device_gradients));
    results.push_back(time_kernel<double, mode::flush_only>("flush only (double)", device_bins, device_gradients));

    std::printf("%s, %d SMs, %.2f GHz peak; one level-0 histogram: N %d, F %d, %d bins, D %d\n", properties.name, sms,
                clock_khz / 1e6, k_rows, k_features, k_bin_stride, k_outputs);
    std::printf("%-32s %10s %9s %24s %18s\n", "kernel", "ms", "/ int32", "shared adds/SM/clock", "flush atomics/ns");
    const double baseline = results.front().ms;
    std::ofstream json;
    if (!out.empty()) json.open(out);
    if (json)
        json << "{\"device\": \"" << properties.name << "\", \"sms\": " << sms << ", \"clock_ghz\": " << clock_khz / 1e6
             << ", \"cases\": [";
    for (std::size_t k = 0; k < results.size(); ++k) {
        const result& r = results[k];
        const double per_sm_clock = r.shared_atomics / (r.ms * 1e-3) / sms / (clock_khz * 1e3);
        const double flushed_per_ns = r.global_atomics / (r.ms * 1e6);
        std::printf("%-32s %10.4f %9.2f %24.3f %18.2f\n", r.name.c_str(), r.ms, r.ms / baseline, per_sm_clock,
                    flushed_per_ns);
        if (json)
            json << (k ? ", " : "") << "{\"name\": \"" << r.name << "\", \"median_ms\": " << r.ms
                 << ", \"ratio_to_int32\": " << r.ms / baseline << ", \"shared_atomics_per_sm_clock\": " << per_sm_clock
                 << ", \"global_atomics_at_most\": " << r.global_atomics << "}";
    }
    // The two-word sums must equal the native 64-bit ones bit for bit (integer sums in any order).
    const bool two_words_exact = results[3].histogram == results[4].histogram;
    std::printf("uint64 sums from two 32-bit adds equal the 64-bit atomics' sums: %s\n",
                two_words_exact ? "yes" : "NO");
    if (json) json << "], \"two_words_exact\": " << (two_words_exact ? "true" : "false") << "}\n";
    check(cudaFree(device_bins), "cudaFree");
    check(cudaFree(device_gradients), "cudaFree");
    return 0;
}
