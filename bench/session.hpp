#pragma once
// One run of gbrl_bench: which cases it runs, the line each case prints, and the JSON document that
// collects them. The document is rewritten after every case, so an interrupted run keeps every case
// it finished.

#include "harness.hpp"

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace gbrl::bench {

/// Whether this build measures XGBoost too (bench/CMakeLists.txt defines GBRL_BENCH_WITH_XGBOOST where
/// it finds the library).
#if defined(GBRL_BENCH_WITH_XGBOOST)
inline constexpr bool k_with_xgboost = true;
#else
inline constexpr bool k_with_xgboost = false;
#endif

struct bench_options {
    std::vector<std::string> filters;  ///< a case runs when its name contains one of these (any, where none)
    std::vector<std::string> excludes; ///< ... and none of these
    repeat_settings repeat;
    std::vector<int> threads{1, 2};
    bool quick = false;     ///< the smallest sizes only, one repetition: a smoke test
    bool list_only = false; ///< print the names of the cases selected, run nothing
    long long ppo_steps = 1000000;
    std::filesystem::path out;
    std::filesystem::path self; ///< this program, which the PPO case runs again in a child process
};

/// Seconds in the unit that keeps three or four significant digits readable.
inline std::string format_seconds(double seconds) {
    char text[32];
    if (seconds < 1e-3)
        std::snprintf(text, sizeof text, "%.2f us", seconds * 1e6);
    else if (seconds < 1)
        std::snprintf(text, sizeof text, "%.3f ms", seconds * 1e3);
    else
        std::snprintf(text, sizeof text, "%.3f s", seconds);
    return text;
}

/// name, median, then min, max and interquartile range, then samples x calls per sample.
inline std::string timing_line(const std::string& name, const timing& t) {
    char text[320];
    std::snprintf(text, sizeof text, "%-54s %11s  (min %s, max %s, iqr %s; %zux%d%s)", name.c_str(),
                  format_seconds(t.median).c_str(), format_seconds(t.min).c_str(), format_seconds(t.max).c_str(),
                  format_seconds(t.iqr()).c_str(), t.seconds.size(), t.calls_per_sample,
                  t.warmup_as_sample ? ", warm-up only" : "");
    return text;
}

class session {
  public:
    session(bench_options options, nlohmann::json document)
        : options_(std::move(options)), document_(std::move(document)) {
        document_["cases"] = nlohmann::json::array();
        document_["complete"] = false;
    }

    [[nodiscard]] const bench_options& options() const { return options_; }
    [[nodiscard]] bool listing() const { return options_.list_only; }

    [[nodiscard]] bool selected(std::string_view name) const {
        for (const auto& excluded : options_.excludes)
            if (name.find(excluded) != std::string_view::npos) return false;
        if (options_.filters.empty()) return true;
        for (const auto& filter : options_.filters)
            if (name.find(filter) != std::string_view::npos) return true;
        return false;
    }
    [[nodiscard]] bool any_selected(std::span<const std::string> names) const {
        for (const auto& name : names)
            if (selected(name)) return true;
        return false;
    }

    /// In --list mode: a case that runs because it was selected, or only as the baseline of one that was.
    void list(const std::string& name, bool as_baseline = false) const {
        std::printf("%s%s\n", name.c_str(), as_baseline ? "  (baseline of a selected case)" : "");
    }

    /// A heading before a set of cases timed together.
    void section(const std::string& text) const {
        std::printf("# %s\n", text.c_str());
        std::fflush(stdout);
    }

    /// Prints a case's line and adds its entry to the document.
    void record(nlohmann::json entry, const std::string& line) {
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
        document_["cases"].push_back(std::move(entry));
        save();
    }

    /// Run-wide facts found while running (what was skipped and why, build times).
    void note(const std::string& key, nlohmann::json value) {
        document_["notes"][key] = std::move(value);
        save();
    }

    void finish() {
        document_["date_utc_end"] = utc_now();
        document_["load_averages_after"] = load_averages();
        document_["complete"] = true;
        save();
    }

  private:
    void save() const {
        if (!options_.list_only) write_json(options_.out, document_);
    }

    bench_options options_;
    nlohmann::json document_;
};

} // namespace gbrl::bench
