#pragma once
// Everything the header and the source of a C export are written from: the model's shape, its
// tables, the category strings and, for the fixed-point format, the scales.

#include "gbrl/export/c_export_settings.hpp"
#include "gbrl/export/detail/c_tables.hpp"
#include "gbrl/export/fixed_point.hpp"

#include <cctype>
#include <string>
#include <vector>

namespace gbrl::detail {

struct c_model {
    std::string prefix;
    std::string macro_prefix; ///< the prefix in upper case
    c_number_format format = c_number_format::float32;
    std::string learner; ///< "greedy" or "oblivious"
    index_t n_numeric = 0;
    index_t n_categorical = 0;
    std::vector<float> bias;
    std::vector<std::vector<std::string>> categories; ///< per categorical column, strings in code order
    c_tables tables;
    // Fixed point only.
    std::vector<int> input_fraction_bits; ///< s_f per numeric feature
    int output_fraction_bits = 0;         ///< L

    [[nodiscard]] bool fixed() const { return format == c_number_format::fixed_point; }
    [[nodiscard]] index_t n_outputs() const { return tables.n_outputs; }
    [[nodiscard]] index_t n_trees() const { return tables.n_trees; }
    [[nodiscard]] const char* input_type() const { return fixed() ? "int32_t" : "float"; }
    [[nodiscard]] const char* value_type() const { return fixed() ? "int32_t" : "float"; }
    [[nodiscard]] const char* sum_type() const { return fixed() ? "int64_t" : "float"; }
    [[nodiscard]] std::string name(const char* suffix) const { return prefix + "_" + suffix; }
    [[nodiscard]] std::string macro(const char* suffix) const { return macro_prefix + "_" + suffix; }
};

inline std::string upper_case(std::string text) {
    for (char& c : text) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return text;
}

} // namespace gbrl::detail
