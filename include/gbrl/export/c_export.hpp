#pragma once
// Standalone C export of a trained ensemble: one C99 header and source pair with the trees as
// static const arrays and a predict function, needing nothing beyond <stdint.h> and allocating
// nothing. The float format equals the library's predict bit for bit; the fixed-point format runs on
// integers alone, with the comparison rule and error bound of export/fixed_point.hpp. docs/export.md
// describes both.
//
//   gbrl::c_export_settings settings;
//   settings.prefix = "cartpole_policy";
//   gbrl::write_c_export(gbrl::export_c(model, settings), "out/");  // out/cartpole_policy.{h,c}

#include "gbrl/core/error.hpp"
#include "gbrl/export/c_export_settings.hpp"
#include "gbrl/export/c_identifier.hpp"
#include "gbrl/export/detail/c_header_text.hpp"
#include "gbrl/export/detail/c_model.hpp"
#include "gbrl/export/detail/c_source_text.hpp"
#include "gbrl/export/detail/c_tables.hpp"
#include "gbrl/export/fixed_point.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

namespace gbrl {

namespace detail {

/// s_f of every numeric feature: the settings' (checked) or the automatic choice.
inline std::vector<int> input_fraction_bits_of(const c_tables& tables, index_t n_numeric,
                                               const fixed_point_settings& settings) {
    const auto n = static_cast<std::size_t>(n_numeric);
    if (!settings.input_fraction_bits.empty()) {
        require<shape_error>(settings.input_fraction_bits.size() == n, "C export: input_fraction_bits has ",
                             settings.input_fraction_bits.size(), " values, the model has ", n, " numeric features");
        for (std::size_t f = 0; f < n; ++f)
            require(settings.input_fraction_bits[f] >= k_min_fraction_bits &&
                        settings.input_fraction_bits[f] <= k_max_fraction_bits,
                    "C export: input_fraction_bits[", f, "] is ", settings.input_fraction_bits[f], ", outside [",
                    k_min_fraction_bits, ", ", k_max_fraction_bits, "]");
        return settings.input_fraction_bits;
    }
    std::vector<double> largest(n, -1); // -1: no split tests the feature
    for (std::size_t k = 0; k < tables.feature.size(); ++k) {
        const bool leaf_slot = tables.greedy && tables.next[k] < 0;
        if (leaf_slot || tables.feature[k] >= n) continue;
        largest[tables.feature[k]] = std::max(largest[tables.feature[k]], std::fabs(double{tables.threshold[k]}));
    }
    std::vector<int> bits(n);
    for (std::size_t f = 0; f < n; ++f)
        bits[f] = largest[f] < 0 ? k_unused_feature_fraction_bits : automatic_input_fraction_bits(largest[f]);
    return bits;
}

/// L: the settings' (checked) or the largest that fits.
inline int output_fraction_bits_of(const c_tables& tables, const std::vector<float>& bias,
                                   const fixed_point_settings& settings) {
    double max_leaf = 0;
    double max_bias = 0;
    for (const float v : tables.leaf_values) max_leaf = std::max(max_leaf, std::fabs(double{v}));
    for (const float b : bias) max_bias = std::max(max_bias, std::fabs(double{b}));
    if (!settings.output_fraction_bits) return automatic_output_fraction_bits(max_leaf, max_bias);
    const int bits = *settings.output_fraction_bits;
    require(bits <= k_max_output_fraction_bits && output_fraction_bits_fit(bits, max_leaf, max_bias),
            "C export: output_fraction_bits ", bits, " does not fit the model: its largest leaf ", max_leaf,
            " must stay within int32 and its largest bias ", max_bias, " within 2^62 once scaled by 2^", bits,
            " (the largest that fits is ", automatic_output_fraction_bits(max_leaf, max_bias), ")");
    return bits;
}

} // namespace detail

/// The header and source of a C export of `model`. Throws value_error for a prefix that is not a C
/// identifier (or starts with an underscore, or is a keyword) and for scales that do not fit, and
/// shape_error for a model too large for 32-bit indices.
/// \tparam Ensemble an ensemble<Learner, ...> of greedy or oblivious trees.
template <class Ensemble>
requires requires(const Ensemble& model) {
    model.forest();
    model.bias();
    model.categories();
    model.settings();
}
c_export_files export_c(const Ensemble& model, const c_export_settings& settings = {}) {
    validate_c_prefix(settings.prefix);
    detail::require(settings.format == c_number_format::float32 || settings.format == c_number_format::fixed_point,
                    "C export: unknown number format ", static_cast<int>(settings.format));
    detail::c_model m;
    m.prefix = settings.prefix;
    m.macro_prefix = detail::upper_case(settings.prefix);
    m.format = settings.format;
    m.learner = std::string(Ensemble::learner_type::name);
    m.n_numeric = model.settings().n_numeric;
    m.n_categorical = model.settings().n_categorical;
    for (index_t d = 0; d < model.bias().size(); ++d) m.bias.push_back(model.bias()[d]);
    for (int c = 0; c < m.n_categorical; ++c) m.categories.push_back(model.categories().names(c));
    m.tables = detail::tables_of(model.forest());
    if (m.fixed()) {
        m.input_fraction_bits = detail::input_fraction_bits_of(m.tables, m.n_numeric, settings.fixed_point);
        m.output_fraction_bits = detail::output_fraction_bits_of(m.tables, m.bias, settings.fixed_point);
    }
    c_export_files files;
    files.header_name = m.prefix + ".h";
    files.source_name = m.prefix + ".c";
    files.header = detail::c_header_text(m);
    files.source = detail::c_source_text(m);
    files.table_bytes = detail::c_table_bytes(m);
    files.input_fraction_bits = m.input_fraction_bits;
    files.output_fraction_bits = m.output_fraction_bits;
    return files;
}

/// Writes files.header_name and files.source_name into `directory` (created where missing). Throws
/// gbrl::error where a file cannot be written.
inline void write_c_export(const c_export_files& files, const std::filesystem::path& directory) {
    std::filesystem::create_directories(directory);
    for (const auto& [name, text] :
         {std::pair{&files.header_name, &files.header}, std::pair{&files.source_name, &files.source}}) {
        const std::filesystem::path path = directory / *name;
        std::ofstream out(path, std::ios::binary);
        out << *text;
        out.close();
        detail::require<error>(static_cast<bool>(out), "C export: could not write ", path.string());
    }
}

} // namespace gbrl
