#pragma once
// The machine's own limits, measured in the same run as the cases they bound (docs/benchmarks.md
// compares each hot path with them):
//   limits/read_bandwidth/{dram,l2}: one thread summing 8-byte words of a 512 MiB array (main memory)
//                                     and of a 1 MiB one (resident in this core's L2);
//   limits/histogram_root/N131072/F64/D{1,3}: cpu::build_histogram of one node holding all 131,072
//                                     samples of 64 numeric features with 256 bins, the inner loop of
//                                     every fit, reported per (sample, feature) update.

#include "harness.hpp"
#include "session.hpp"
#include "synthetic_data.hpp"

#include <gbrl/gbrl.hpp>

#include <cstdint>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

namespace gbrl::bench {

inline void run_read_bandwidth_case(session& s, const std::string& name, std::size_t bytes) {
    if (!s.selected(name)) return;
    if (s.listing()) return s.list(name);
    auto words = std::make_shared<std::vector<std::uint64_t>>(bytes / 8, 1);
    const timed_case sum{[words] {
                             std::uint64_t a = 0, b = 0, c = 0, d = 0; // four chains: not latency bound
                             const std::uint64_t* w = words->data();
                             for (std::size_t i = 0; i + 3 < words->size(); i += 4) {
                                 a += w[i];
                                 b += w[i + 1];
                                 c += w[i + 2];
                                 d += w[i + 3];
                             }
                             keep(static_cast<float>(a + b + c + d));
                         },
                         {}};
    const timing t = measure_cases(std::span(&sum, 1), s.options().repeat).front();
    const double gb_per_s = static_cast<double>(bytes) / t.median / 1e9;
    s.record({{"name", name}, {"case", "limits"}, {"bytes", bytes}, {"gb_per_s", gb_per_s}, {"timing", t}},
             timing_line(name, t) + "  " + std::to_string(gb_per_s) + " GB/s");
}

inline void run_histogram_root_case(session& s, int outputs) {
    constexpr index_t rows = 131072;
    constexpr index_t features = 64;
    const std::string name = "limits/histogram_root/N" + std::to_string(rows) + "/F" + std::to_string(features) + "/D" +
                             std::to_string(outputs);
    if (!s.selected(name)) return;
    if (s.listing()) return s.list(name);
    struct state {
        row_matrix numeric;
        row_matrix gradients;
        binned_matrix binned;
        std::vector<std::int32_t> samples;
        histogram hist;
    };
    auto shared = std::make_shared<state>();
    rng random(20240605);
    shared->numeric = gaussian_matrix(rows, features, random);
    shared->gradients = gaussian_matrix(rows, outputs, random);
    shared->binned =
        bin_batch<quantile>(feature_view::of(shared->numeric), shared->gradients.data(), outputs, 256, 0, 1);
    shared->samples.resize(static_cast<std::size_t>(rows));
    std::iota(shared->samples.begin(), shared->samples.end(), 0);
    shared->hist.reset(shared->binned.total_bins(), outputs);
    const timed_case build{
        [shared] { cpu::build_histogram(shared->binned, shared->gradients, shared->samples, shared->hist, 1); }, {}};
    const timing t = measure_cases(std::span(&build, 1), s.options().repeat).front();
    const double ns_per_update = t.median * 1e9 / static_cast<double>(rows * features);
    s.record({{"name", name}, {"case", "limits"}, {"ns_per_update", ns_per_update}, {"timing", t}},
             timing_line(name, t) + "  " + std::to_string(ns_per_update) + " ns per (sample, feature)");
}

inline void run_limit_cases(session& s) {
    run_read_bandwidth_case(s, "limits/read_bandwidth/dram", std::size_t{512} << 20);
    run_read_bandwidth_case(s, "limits/read_bandwidth/l2", std::size_t{1} << 20);
    for (const int outputs : {1, 3}) run_histogram_root_case(s, outputs);
}

} // namespace gbrl::bench
