// Micro-timing of bin_numeric alone against the reference (docs/binning.md); not part of the test
// build (the test glob takes *_test.cpp only). Build and run from the repository root:
//   g++ -std=c++20 -O3 -DNDEBUG -fopenmp -Iinclude -Itests -I/usr/include/eigen3 \
//       tests/data/binning_timing.cpp -o /tmp/binning_timing
//   /tmp/binning_timing N F THREADS REPETITIONS CHECK   (e.g. 131072 64 1 7 1)
// Normal(0, 1) features; prints medians, and with CHECK the reference's time and whether the
// thresholds and bins are identical.

#include "data/binning_reference.hpp"
#include <chrono>
#include <cstdio>
#include <cstring>
#include <gbrl/data/quantile.hpp>
#include <gbrl/data/uniform.hpp>
#include <random>
template <class F> double median_ms(F&& f, int reps) {
    std::vector<double> t;
    for (int r = 0; r < reps; ++r) {
        auto a = std::chrono::steady_clock::now();
        f();
        auto b = std::chrono::steady_clock::now();
        t.push_back(std::chrono::duration<double, std::milli>(b - a).count());
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}
int main(int argc, char** argv) {
    long N = argc > 1 ? atol(argv[1]) : 2048;
    long F = argc > 2 ? atol(argv[2]) : 64;
    int threads = argc > 3 ? atoi(argv[3]) : 1;
    int reps = argc > 4 ? atoi(argv[4]) : 11;
    bool ref = argc > 5 ? atoi(argv[5]) : 1;
    gbrl::row_matrix X(N, F);
    std::mt19937 g(1);
    std::normal_distribution<float> d;
    for (long i = 0; i < N; ++i)
        for (long f = 0; f < F; ++f) X(i, f) = d(g);
    auto view = gbrl::feature_view::of(X);
    gbrl::binned_matrix bq, bu;
    double tq = median_ms([&] { bq = gbrl::bin_numeric<gbrl::quantile>(view, 256, threads); }, reps);
    double tu = median_ms([&] { bu = gbrl::bin_numeric<gbrl::uniform>(view, 256, threads); }, reps);
    std::printf("N %ld F %ld threads %d: quantile %.3f ms (%.2f ns/value), uniform %.3f ms (%.2f ns/value)\n", N, F,
                threads, tq, tq * 1e6 / (N * F), tu, tu * 1e6 / (N * F));
    if (ref) {
        gbrl_test::reference_binning rq, ru;
        double rtq =
            median_ms([&] { rq = gbrl_test::reference_bin_numeric<gbrl_test::reference_quantile>(view, 256); }, 3);
        double rtu =
            median_ms([&] { ru = gbrl_test::reference_bin_numeric<gbrl_test::reference_uniform>(view, 256); }, 3);
        bool okq =
            rq.thresholds == bq.thresholds && std::memcmp(rq.bins.data(), bq.bins.data(), rq.bins.size() * 2) == 0;
        bool oku =
            ru.thresholds == bu.thresholds && std::memcmp(ru.bins.data(), bu.bins.data(), ru.bins.size() * 2) == 0;
        std::printf("reference: quantile %.3f ms, uniform %.3f ms; identical: %d %d\n", rtq, rtu, okq, oku);
    }
}
