#pragma once
// The run folder's records: a CSV log with one row per progress report, and an SVG learning curve
// (mean return of the last 100 episodes against environment steps) drawn without any plotting library.

#include "gbrl/core/error.hpp"
#include "gbrl/io/durable_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace gbrl::rl {

/// One progress report.
struct progress_record {
    long long steps = 0;
    double seconds = 0;
    double steps_per_second = 0;
    double mean_return = 0; ///< last 100 episodes; NaN before the first episode ends
    double mean_length = 0;
    long long episodes = 0;
    long long trees = 0;
    double policy_loss = 0;
    double value_loss = 0;
    double entropy_loss = 0;
    double approx_kl = 0;
    double clip_fraction = 0;
};

inline constexpr const char* k_progress_csv_header =
    "steps,seconds,steps_per_second,mean_return,mean_length,episodes,trees,policy_loss,value_loss,entropy_loss,"
    "approx_kl,clip_fraction";

inline std::string to_csv_row(const progress_record& r) {
    char line[512];
    std::snprintf(line, sizeof line, "%lld,%.3f,%.1f,%.6g,%.6g,%lld,%lld,%.6g,%.6g,%.6g,%.6g,%.6g", r.steps, r.seconds,
                  r.steps_per_second, r.mean_return, r.mean_length, r.episodes, r.trees, r.policy_loss, r.value_loss,
                  r.entropy_loss, r.approx_kl, r.clip_fraction);
    return line;
}

/// Cuts a progress log back to the rows of a restored checkpoint: keeps the header and the complete
/// rows whose steps are at most `steps`, and rewrites the file durably. A run killed after its last
/// checkpoint logged rows (perhaps half of one) that its resumption will log again.
inline void trim_progress_csv(const std::filesystem::path& path, long long steps) {
    std::string kept = std::string(k_progress_csv_header) + "\n";
    if (std::filesystem::exists(path)) {
        std::ifstream in(path);
        std::string line;
        const auto fields = std::count(std::string_view(k_progress_csv_header).begin(),
                                       std::string_view(k_progress_csv_header).end(), ',');
        while (std::getline(in, line)) {
            if (line == k_progress_csv_header || std::count(line.begin(), line.end(), ',') != fields) continue;
            char* end = nullptr;
            const long long row_steps = std::strtoll(line.c_str(), &end, 10);
            if (end != line.c_str() && *end == ',' && row_steps <= steps && in.good()) kept += line + "\n";
        }
    }
    write_file_durably(path, kept);
}

/// Writes an SVG line chart of mean return against steps.
inline void write_learning_curve_svg(const std::filesystem::path& path, const std::vector<progress_record>& records,
                                     const std::string& title) {
    std::vector<std::pair<double, double>> points;
    for (const auto& r : records)
        if (std::isfinite(r.mean_return)) points.emplace_back(static_cast<double>(r.steps), r.mean_return);
    constexpr double k_width = 720, k_height = 420, k_left = 70, k_right = 20, k_top = 40, k_bottom = 50;
    double x_max = 1, y_min = 0, y_max = 1;
    if (!points.empty()) {
        x_max = std::max(1.0, points.back().first);
        y_min = points.front().second;
        y_max = y_min;
        for (const auto& [x, y] : points) y_min = std::min(y_min, y), y_max = std::max(y_max, y);
        if (y_max - y_min < 1e-9) y_min -= 1, y_max += 1;
        const double pad = 0.05 * (y_max - y_min);
        y_min -= pad;
        y_max += pad;
    }
    const auto sx = [&](double x) { return k_left + (k_width - k_left - k_right) * x / x_max; };
    const auto sy = [&](double y) {
        return k_height - k_bottom - (k_height - k_top - k_bottom) * (y - y_min) / (y_max - y_min);
    };

    std::ostringstream out;
    out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << k_width << "\" height=\"" << k_height
        << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    out << "<text x=\"" << k_width / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">" << title
        << "</text>\n";
    for (int k = 0; k <= 5; ++k) {
        const double x = x_max * k / 5, y = y_min + (y_max - y_min) * k / 5;
        out << "<line x1=\"" << sx(x) << "\" y1=\"" << sy(y_min) << "\" x2=\"" << sx(x) << "\" y2=\"" << sy(y_max)
            << "\" stroke=\"#ddd\"/>\n<text x=\"" << sx(x) << "\" y=\"" << k_height - k_bottom + 18
            << "\" text-anchor=\"middle\">" << static_cast<long long>(x) << "</text>\n";
        out << "<line x1=\"" << sx(0) << "\" y1=\"" << sy(y) << "\" x2=\"" << sx(x_max) << "\" y2=\"" << sy(y)
            << "\" stroke=\"#ddd\"/>\n<text x=\"" << k_left - 6 << "\" y=\"" << sy(y) + 4 << "\" text-anchor=\"end\">"
            << std::round(y * 10) / 10 << "</text>\n";
    }
    out << "<text x=\"" << (k_left + k_width - k_right) / 2 << "\" y=\"" << k_height - 12
        << "\" text-anchor=\"middle\">environment steps</text>\n";
    out << "<text transform=\"translate(16," << (k_top + k_height - k_bottom) / 2
        << ") rotate(-90)\" text-anchor=\"middle\">mean return (last 100 episodes)</text>\n";
    out << "<polyline fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"2\" points=\"";
    for (const auto& [x, y] : points) out << sx(x) << ',' << sy(y) << ' ';
    out << "\"/>\n</svg>\n";
    write_file_durably(path, out.str()); // a kill never leaves half a picture
}

} // namespace gbrl::rl
