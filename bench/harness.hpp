#pragma once
// A small timing harness for gbrl's benchmarks: repeat a callable, summarise the wall-clock times,
// and write the results as JSON next to a note of the machine and the code they were measured on.
//
// Times are wall clock (std::chrono::steady_clock), because the cases compared use several
// threads; on a shared machine the median and the interquartile range say more than the mean.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdio> // for popen
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace gbrl::bench {

/// How often to run a case: untimed warm-up calls first (page faults, thread pools, caches), then
/// timed repetitions.
struct repeat_settings {
    int warmup = 1;
    int repetitions = 5;
    /// A call faster than this (as the warm-up showed) is made several times per sample, and the
    /// sample is the mean of those calls, so that the clock's resolution stays negligible. 0: one call
    /// per sample.
    double min_sample_seconds = 0;
    /// Seconds a set of cases timed together should take. Where the warm-up round shows that
    /// `repetitions` rounds would take longer, fewer are run (at least one); where the warm-up round
    /// alone took longer, its times are the only sample, since a call that long is past its warm-up
    /// effects. 0: no budget.
    double budget_seconds = 0;
};

/// Summary of the repetitions of one case, in seconds.
struct timing {
    std::vector<double> seconds; ///< every repetition, in the order run
    double median = 0;
    double min = 0;
    double max = 0;
    double q1 = 0; ///< first quartile
    double q3 = 0; ///< third quartile
    int calls_per_sample = 1;
    bool warmup_as_sample = false; ///< the budget left only the warm-up round's times

    [[nodiscard]] double iqr() const { return q3 - q1; }
};

/// The q-quantile of sorted values, interpolated linearly between order statistics (the usual
/// "type 7" definition, so 5 samples give q1 and q3 at the 2nd and 4th).
inline double quantile_of_sorted(std::span<const double> sorted, double q) {
    if (sorted.empty()) return 0;
    const double position = q * static_cast<double>(sorted.size() - 1);
    const auto below = static_cast<std::size_t>(std::floor(position));
    const std::size_t above = std::min(below + 1, sorted.size() - 1);
    const double fraction = position - static_cast<double>(below);
    return sorted[below] + fraction * (sorted[above] - sorted[below]);
}

inline timing summarize(std::vector<double> seconds) {
    timing result;
    std::vector<double> sorted = seconds;
    std::sort(sorted.begin(), sorted.end());
    result.seconds = std::move(seconds);
    if (sorted.empty()) return result;
    result.median = quantile_of_sorted(sorted, 0.5);
    result.min = sorted.front();
    result.max = sorted.back();
    result.q1 = quantile_of_sorted(sorted, 0.25);
    result.q3 = quantile_of_sorted(sorted, 0.75);
    return result;
}

/// Wall-clock seconds of one call.
template <class Callable> double seconds_of(Callable&& call) {
    const auto start = std::chrono::steady_clock::now();
    std::forward<Callable>(call)();
    const auto stop = std::chrono::steady_clock::now();
    return std::chrono::duration<double>(stop - start).count();
}

/// One case of a set timed together: `call` is timed; `setup`, where given, runs untimed before every
/// call (to make the state the call consumes, such as a new tree for a cache to apply).
struct timed_case {
    std::function<void()> call;
    std::function<void()> setup;
};

/// Times several cases round-robin (A B C A B C ...) rather than one after another, so that a burst
/// of load from elsewhere on the machine falls on every case alike instead of on one of them. The
/// warm-up round also calibrates calls per sample and the number of rounds (see repeat_settings).
inline std::vector<timing> measure_cases(std::span<const timed_case> cases, const repeat_settings& settings) {
    constexpr int k_max_calls_per_sample = 100000;
    const std::size_t n = cases.size();
    const auto sample = [&](std::size_t c, int calls) {
        double total = 0;
        for (int k = 0; k < calls; ++k) {
            if (cases[c].setup) cases[c].setup();
            total += seconds_of(cases[c].call);
        }
        return total / calls;
    };

    std::vector<double> warm(n, 0.0);
    for (int w = 0; w < settings.warmup; ++w)
        for (std::size_t c = 0; c < n; ++c) warm[c] = sample(c, 1);
    std::vector<int> calls(n, 1);
    int repetitions = settings.repetitions;
    bool warmup_as_sample = false;
    if (settings.warmup > 0) {
        double warm_round = 0;
        double round = 0;
        for (std::size_t c = 0; c < n; ++c) {
            if (settings.min_sample_seconds > 0 && warm[c] > 0)
                calls[c] = static_cast<int>(std::clamp(std::ceil(settings.min_sample_seconds / warm[c]), 1.0,
                                                       static_cast<double>(k_max_calls_per_sample)));
            warm_round += warm[c];
            round += warm[c] * calls[c];
        }
        if (settings.budget_seconds > 0 && warm_round >= settings.budget_seconds) {
            warmup_as_sample = true;
            std::fill(calls.begin(), calls.end(), 1);
        } else if (settings.budget_seconds > 0 && round * repetitions > settings.budget_seconds) {
            repetitions = std::max(1, static_cast<int>(settings.budget_seconds / round));
        }
    }

    std::vector<std::vector<double>> seconds(n);
    if (warmup_as_sample) {
        for (std::size_t c = 0; c < n; ++c) seconds[c].push_back(warm[c]);
    } else {
        for (int r = 0; r < repetitions; ++r)
            for (std::size_t c = 0; c < n; ++c) seconds[c].push_back(sample(c, calls[c]));
    }
    std::vector<timing> result;
    for (std::size_t c = 0; c < n; ++c) {
        result.push_back(summarize(std::move(seconds[c])));
        result.back().calls_per_sample = calls[c];
        result.back().warmup_as_sample = warmup_as_sample;
    }
    return result;
}

template <class Callable> timing measure(Callable&& call, const repeat_settings& settings) {
    const timed_case cases[] = {{std::function<void()>(std::forward<Callable>(call)), {}}};
    return measure_cases(cases, settings).front();
}

inline std::vector<timing> measure_interleaved(std::span<const std::function<void()>> calls,
                                               const repeat_settings& settings) {
    std::vector<timed_case> cases;
    for (const auto& call : calls) cases.push_back({call, {}});
    return measure_cases(cases, settings);
}

/// Written by keep(): a volatile store the optimiser must make, so the value must be computed.
inline volatile float kept_value = 0;

/// Keeps a result alive in the optimiser's eyes, so that a timed call is not removed as dead code.
inline void keep(float value) { kept_value = value; }

inline void to_json(nlohmann::json& out, const timing& t) {
    out = {{"median_s", t.median},
           {"min_s", t.min},
           {"max_s", t.max},
           {"q1_s", t.q1},
           {"q3_s", t.q3},
           {"iqr_s", t.iqr()},
           {"seconds", t.seconds},
           {"samples", t.seconds.size()},
           {"calls_per_sample", t.calls_per_sample},
           {"warmup_as_sample", t.warmup_as_sample}};
}

inline void to_json(nlohmann::json& out, const repeat_settings& s) {
    out = {{"warmup", s.warmup},
           {"repetitions", s.repetitions},
           {"min_sample_seconds", s.min_sample_seconds},
           {"budget_seconds", s.budget_seconds}};
}

/// First line of a /proc file that starts with key, after its colon; empty where there is none
/// (not Linux, or no such line).
inline std::string proc_field(const char* file, const std::string& key) {
    std::ifstream in(file);
    for (std::string line; std::getline(in, line);) {
        if (line.rfind(key, 0) != 0) continue;
        const auto colon = line.find(':');
        if (colon == std::string::npos) continue;
        const auto start = line.find_first_not_of(" \t", colon + 1);
        return start == std::string::npos ? std::string() : line.substr(start);
    }
    return {};
}

/// The 1-minute load average (empty where /proc/loadavg is missing): other work on a shared machine
/// moves every timing, so results record it before and after they are measured.
inline std::string load_average() {
    std::string load;
    std::ifstream("/proc/loadavg") >> load;
    return load;
}

/// The 1-, 5- and 15-minute load averages (empty where /proc/loadavg is missing).
inline std::vector<double> load_averages() {
    std::ifstream in("/proc/loadavg");
    std::vector<double> loads(3);
    for (double& load : loads)
        if (!(in >> load)) return {};
    return loads;
}

/// What a shell command prints, without the final newline; empty where it fails or prints nothing.
inline std::string command_output(const std::string& command) {
    std::string text;
    if (FILE* pipe = popen(command.c_str(), "r")) {
        std::array<char, 4096> buffer{};
        for (std::size_t read; (read = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0;)
            text.append(buffer.data(), read);
        if (pclose(pipe) != 0) text.clear();
    }
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
    return text;
}

/// The value after "key:" in lscpu's output; empty where there is none.
inline std::string lscpu_field(const std::string& lscpu, const std::string& key) {
    std::istringstream lines(lscpu);
    for (std::string line; std::getline(lines, line);) {
        if (line.rfind(key + ":", 0) != 0) continue;
        const auto start = line.find_first_not_of(" \t", key.size() + 1);
        return start == std::string::npos ? std::string() : line.substr(start);
    }
    return {};
}

/// What results cannot be read without: the CPU, its cores and hardware threads, and the load at
/// the time. lscpu is asked first (it knows cores from hardware threads); /proc/cpuinfo otherwise.
inline nlohmann::json machine_info() {
    const std::string lscpu = command_output("LC_ALL=C lscpu 2>/dev/null");
    const auto count = [&](const char* key) {
        const std::string value = lscpu_field(lscpu, key);
        return value.empty() ? 0 : std::atoi(value.c_str());
    };
    std::string cpu = lscpu_field(lscpu, "Model name");
    if (cpu.empty()) cpu = proc_field("/proc/cpuinfo", "model name");
    return {{"cpu", cpu},
            {"cores", count("Core(s) per socket") * count("Socket(s)")},
            {"sockets", count("Socket(s)")},
            {"threads_per_core", count("Thread(s) per core")},
            {"hardware_threads", std::thread::hardware_concurrency()},
            {"load_average_1min", load_average()},
            {"load_averages_1_5_15min", load_averages()}};
}

/// The commit checked out in a source tree and whether tracked files differ from it; the commit is
/// empty where git or the repository is missing. GIT_OPTIONAL_LOCKS=0 keeps `git status` from
/// rewriting the index, so measuring never changes the repository.
inline nlohmann::json source_info(const std::filesystem::path& source_dir) {
    const std::string git = "GIT_OPTIONAL_LOCKS=0 git -C '" + source_dir.string() + "' ";
    const std::string commit = command_output(git + "rev-parse HEAD 2>/dev/null");
    nlohmann::json info = {{"git_commit", commit}};
    if (!commit.empty())
        info["tracked_files_modified"] =
            !command_output(git + "status --porcelain --untracked-files=no 2>/dev/null").empty();
    return info;
}

/// Now, as an ISO 8601 UTC time.
inline std::string utc_now() {
    const std::time_t now = std::time(nullptr);
    char text[32];
    std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    return text;
}

/// Writes the JSON through a temporary file and a rename, so an interrupted run never leaves a
/// half-written result where a complete one is expected.
inline void write_json(const std::filesystem::path& path, const nlohmann::json& result) {
    if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
    std::filesystem::path temporary = path;
    temporary += ".tmp";
    {
        std::ofstream out(temporary);
        out << result.dump(2) << '\n';
        if (!out) throw std::runtime_error("could not write " + temporary.string());
    }
    std::filesystem::rename(temporary, path);
}

} // namespace gbrl::bench
