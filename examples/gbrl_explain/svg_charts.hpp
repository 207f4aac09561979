#pragma once
// The two pictures gbrl_explain draws, as plain SVG text: stacked horizontal bars (mean |SHAP| of
// each feature, one segment per output) and a grid of heatmaps (MiniGrid's 7x7 view, one per output).

#include <gbrl/core/error.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace gbrl_explain {

/// Text safe inside SVG elements and attributes.
inline std::string svg_text(const std::string& text) {
    std::string out;
    for (const char c : text) {
        switch (c) {
        case '<':
            out += "&lt;";
            break;
        case '>':
            out += "&gt;";
            break;
        case '&':
            out += "&amp;";
            break;
        case '"':
            out += "&quot;";
            break;
        case '\n':
            out += ' ';
            break;
        default:
            out += c;
        }
    }
    return out;
}

inline std::string svg_number(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.4g", value);
    return text;
}

/// Distinct colours for up to ten series (then repeating).
inline const char* series_colour(std::size_t k) {
    static const char* colours[] = {"#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f",
                                    "#edc948", "#b07aa1", "#ff9da7", "#9c755f", "#bab0ac"};
    return colours[k % 10];
}

inline void write_svg(const std::filesystem::path& path, const std::string& svg) {
    std::ofstream out(path);
    gbrl::detail::require(out.good(), "cannot write ", path.string());
    out << svg;
}

/// Stacked horizontal bars: one bar per row (feature), one segment per series (output) of length
/// values[f][s], so a bar's length is the feature's summed mean |SHAP| over the outputs.
inline std::string stacked_bars_svg(const std::string& title, const std::vector<std::string>& rows,
                                    const std::vector<std::string>& series,
                                    const std::vector<std::vector<double>>& values, const std::string& axis) {
    const double bar = 16, gap = 6, left = 190, right = 30, top = 50;
    const double width = 760;
    const double bottom = top + (bar + gap) * static_cast<double>(rows.size());
    const double legend_rows = static_cast<double>((series.size() + 3) / 4);
    const double height = bottom + 50 + 18 * legend_rows;
    double largest = 0;
    for (const auto& row : values) {
        double total = 0;
        for (const double v : row) total += v;
        largest = std::max(largest, total);
    }
    if (largest <= 0) largest = 1;
    const auto length = [&](double v) { return (width - left - right) * v / largest; };
    std::ostringstream out;
    out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
        << "\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    out << "<text x=\"" << width / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">" << svg_text(title)
        << "</text>\n";
    for (int k = 0; k <= 4; ++k) {
        const double v = largest * k / 4;
        out << "<line x1=\"" << left + length(v) << "\" y1=\"" << top - 6 << "\" x2=\"" << left + length(v)
            << "\" y2=\"" << bottom << "\" stroke=\"#ddd\"/><text x=\"" << left + length(v) << "\" y=\"" << bottom + 14
            << "\" text-anchor=\"middle\">" << svg_number(v) << "</text>\n";
    }
    out << "<text x=\"" << (left + width - right) / 2 << "\" y=\"" << bottom + 30 << "\" text-anchor=\"middle\">"
        << svg_text(axis) << "</text>\n";
    for (std::size_t f = 0; f < rows.size(); ++f) {
        const double y = top + (bar + gap) * static_cast<double>(f);
        out << "<text x=\"" << left - 6 << "\" y=\"" << y + bar - 4 << "\" text-anchor=\"end\">" << svg_text(rows[f])
            << "</text>\n";
        double x = left;
        for (std::size_t s = 0; s < series.size(); ++s) {
            out << "<rect x=\"" << x << "\" y=\"" << y << "\" width=\"" << length(values[f][s]) << "\" height=\"" << bar
                << "\" fill=\"" << series_colour(s) << "\"><title>"
                << svg_text(rows[f] + ", " + series[s] + ": " + svg_number(values[f][s])) << "</title></rect>\n";
            x += length(values[f][s]);
        }
    }
    for (std::size_t s = 0; s < series.size(); ++s) {
        const double x = left + 140.0 * static_cast<double>(s % 4);
        const double y = bottom + 48 + 18.0 * static_cast<double>(s / 4);
        out << "<rect x=\"" << x << "\" y=\"" << y - 9 << "\" width=\"12\" height=\"10\" fill=\"" << series_colour(s)
            << "\"/><text x=\"" << x + 18 << "\" y=\"" << y << "\">" << svg_text(series[s]) << "</text>\n";
    }
    out << "</svg>\n";
    return out.str();
}

/// One heatmap per series over a width x height grid: cells[s][x][y] (x the column, y the row), with
/// an optional marked cell (the agent) and a caption line under each map.
inline std::string heatmaps_svg(const std::string& title, const std::vector<std::string>& series,
                                const std::vector<std::vector<std::vector<double>>>& cells, int mark_x, int mark_y,
                                const std::vector<std::string>& captions) {
    const int n_x = static_cast<int>(cells.at(0).size()), n_y = static_cast<int>(cells.at(0).at(0).size());
    const double cell = 22, pad = 24, map_w = cell * n_x, map_h = cell * n_y;
    const int per_row = std::min<int>(4, static_cast<int>(series.size()));
    const int map_rows = (static_cast<int>(series.size()) + per_row - 1) / per_row;
    const double width = pad + per_row * (map_w + pad), height = 50 + map_rows * (map_h + 60);
    double largest = 0;
    for (const auto& map : cells)
        for (const auto& column : map)
            for (const double v : column) largest = std::max(largest, v);
    if (largest <= 0) largest = 1;
    std::ostringstream out;
    out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
        << "\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    out << "<text x=\"" << width / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">" << svg_text(title)
        << "</text>\n";
    for (std::size_t s = 0; s < series.size(); ++s) {
        const double x0 = pad + static_cast<double>(static_cast<int>(s) % per_row) * (map_w + pad);
        const double y0 = 50 + static_cast<double>(static_cast<int>(s) / per_row) * (map_h + 60);
        out << "<text x=\"" << x0 + map_w / 2 << "\" y=\"" << y0 - 6 << "\" text-anchor=\"middle\">"
            << svg_text(series[s]) << "</text>\n";
        for (int x = 0; x < n_x; ++x)
            for (int y = 0; y < n_y; ++y) {
                const double v = cells[s][static_cast<std::size_t>(x)][static_cast<std::size_t>(y)] / largest;
                const int shade = 255 - static_cast<int>(std::clamp(v, 0.0, 1.0) * 200);
                out << "<rect x=\"" << x0 + cell * x << "\" y=\"" << y0 + cell * y << "\" width=\"" << cell
                    << "\" height=\"" << cell << "\" fill=\"rgb(" << shade << "," << shade << ",255)\" stroke=\"#888\""
                    << " stroke-width=\"0.5\"><title>" << svg_text(series[s]) << " (" << x << ", " << y
                    << "): " << svg_number(cells[s][static_cast<std::size_t>(x)][static_cast<std::size_t>(y)])
                    << "</title></rect>\n";
            }
        if (mark_x >= 0)
            out << "<text x=\"" << x0 + cell * (mark_x + 0.5) << "\" y=\"" << y0 + cell * (mark_y + 0.72)
                << "\" text-anchor=\"middle\" font-size=\"14\">&#9650;</text>\n";
        if (s < captions.size())
            out << "<text x=\"" << x0 + map_w / 2 << "\" y=\"" << y0 + map_h + 16 << "\" text-anchor=\"middle\""
                << " font-size=\"10\">" << svg_text(captions[s]) << "</text>\n";
    }
    out << "<text x=\"" << pad << "\" y=\"" << height - 8 << "\" font-size=\"10\">darker: larger mean |SHAP| (largest "
        << svg_number(largest) << "); &#9650; the agent, facing up</text>\n</svg>\n";
    return out.str();
}

} // namespace gbrl_explain
