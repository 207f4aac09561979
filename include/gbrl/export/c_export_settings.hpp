#pragma once
// What a C export writes: the symbol prefix, the number format, and the fixed-point scales.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace gbrl {

/// The arithmetic of an exported predict function.
enum class c_number_format {
    /// float inputs, thresholds, leaves and sums: the library's predict, bit for bit.
    float32,
    /// int32 inputs, thresholds and leaves, int64 sums: for processors without a floating-point unit
    /// (docs/export.md states the comparison rule and the error bound).
    fixed_point,
};

/// Scales of the fixed-point format; each default is chosen from the model (export/fixed_point.hpp).
struct fixed_point_settings {
    /// Per numeric feature f, s_f: the caller passes round(x * 2^s_f). Empty: for each feature the
    /// largest s in [k_min_fraction_bits, k_max_fraction_bits] that keeps every threshold on it within
    /// 2^30 / 2^s, so that saturated inputs lie beyond every threshold (16 for a feature no split tests).
    std::vector<int> input_fraction_bits;
    /// L: leaves are round(v * 2^L) in int32 and outputs are int64 sums in units of 2^-L. Unset: the
    /// largest L (at most 62) whose leaves fit int32 and whose bias fits 2^62.
    std::optional<int> output_fraction_bits;
};

struct c_export_settings {
    /// Start of every name the export defines (functions, tables, macros in upper case) and the file
    /// names: <prefix>.h and <prefix>.c. A C identifier not starting with an underscore.
    std::string prefix = "gbrl_model";
    c_number_format format = c_number_format::float32;
    fixed_point_settings fixed_point; ///< used by c_number_format::fixed_point only
};

/// The two files of an export, as text.
struct c_export_files {
    std::string header_name; ///< <prefix>.h
    std::string header;
    std::string source_name; ///< <prefix>.c; includes "<prefix>.h"
    std::string source;
    std::size_t table_bytes = 0; ///< bytes of the source's static tables
    /// The fixed-point scales chosen (empty and 0 for the float format): s_f per numeric feature, L.
    std::vector<int> input_fraction_bits;
    int output_fraction_bits = 0;
};

} // namespace gbrl
