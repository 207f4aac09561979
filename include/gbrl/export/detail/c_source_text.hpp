#pragma once
// The source file of a C export: the model as static const arrays and the functions the header
// declares. The predict function adds the bias and then every tree's leaf row, tree after tree, one
// addition per output and tree: the order of the library's CPU predictors (backend/detail/
// vector_predict.hpp), which is what makes the float format bit-identical to them.

#include "gbrl/export/detail/c_model.hpp"
#include "gbrl/export/detail/c_text.hpp"

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

namespace gbrl::detail {

/// Outputs up to this many are summed in named locals (sum_0, sum_1, ...), which compilers keep in
/// registers even without unrolling; more go through a local array and a loop.
inline constexpr index_t k_c_named_sums = 8;

inline std::string c_unsigned(std::uint64_t value) { return std::to_string(value) + "u"; }

inline void write_c_tables(std::string& out, const c_model& m) {
    const c_tables& t = m.tables;
    if (!t.feature.empty()) {
        const std::uint32_t largest = *std::max_element(t.feature.begin(), t.feature.end());
        write_c_array(
            out, c_unsigned_type(largest), m.name("feature"), t.feature,
            [](std::uint32_t f) { return std::to_string(f); }, 16);
        if (m.n_numeric > 0) {
            if (m.fixed()) {
                std::vector<std::int32_t> thresholds(t.threshold.size(), 0);
                for (std::size_t k = 0; k < thresholds.size(); ++k)
                    if (t.feature[k] < m.n_numeric && !(t.greedy && t.next[k] < 0))
                        thresholds[k] = fixed_threshold(t.threshold[k], m.input_fraction_bits[t.feature[k]]);
                write_c_array(out, "int32_t", m.name("threshold"), thresholds, c_int32_literal);
            } else {
                write_c_array(out, "float", m.name("threshold"), t.threshold, c_float_literal, 6);
            }
        }
        if (m.n_categorical > 0)
            write_c_array(
                out, "int32_t", m.name("category"), t.category, [](std::int32_t c) { return std::to_string(c); }, 16);
    }
    if (!t.greedy && t.uniform_depth < 0)
        write_c_array(
            out, "uint8_t", m.name("depth"), t.depth, [](std::uint32_t d) { return std::to_string(d); }, 16);
    if (t.greedy && t.n_trees > 0) {
        const auto integer = [](std::int32_t v) { return std::to_string(v); };
        write_c_array(out, "int32_t", m.name("root"), t.root, integer, 12);
        write_c_array(out, "int32_t", m.name("next"), t.next, integer, 12);
    }
    if (!t.leaf_values.empty()) {
        if (m.fixed()) {
            std::vector<std::int32_t> leaves(t.leaf_values.size());
            for (std::size_t k = 0; k < leaves.size(); ++k)
                leaves[k] = fixed_leaf(t.leaf_values[k], m.output_fraction_bits);
            write_c_array(out, "int32_t", m.name("leaf"), leaves, c_int32_literal);
        } else {
            write_c_array(out, "float", m.name("leaf"), t.leaf_values, c_float_literal, 6);
        }
    }
}

/// "goes right" of condition slot k, written for the feature kinds the model has, so that no
/// comparison is always false (-Wtype-limits) and a numeric-only model pays no kind test.
inline void write_c_goes_right(std::string& out, const c_model& m) {
    if (m.tables.feature.empty()) return;
    out += "/* 1 when the sample goes right at condition slot k: numeric x > threshold, categorical\n"
           "   code == category. NaN compares false and goes left, as in the library. */\n";
    out += "static uint32_t " + m.name("goes_right") + "(const " + m.input_type() +
           "* numeric, const int32_t* codes, uint32_t k) {\n";
    const std::string f = m.name("feature") + "[k]";
    const std::string numeric = "(uint32_t)(numeric[" + f + "] > " + m.name("threshold") + "[k])";
    if (m.n_categorical == 0) {
        out += "    (void)codes;\n    return " + numeric + ";\n}\n\n";
    } else if (m.n_numeric == 0) {
        out += "    (void)numeric;\n    return (uint32_t)(codes[" + f + "] == " + m.name("category") + "[k]);\n}\n\n";
    } else {
        out += "    const uint32_t f = " + f + ";\n";
        out += "    return f < " + c_unsigned(static_cast<std::uint64_t>(m.n_numeric)) + " ? (uint32_t)(numeric[f] > " +
               m.name("threshold") + "[k])\n";
        out += "                : (uint32_t)(codes[f - " + c_unsigned(static_cast<std::uint64_t>(m.n_numeric)) +
               "] == " + m.name("category") + "[k]);\n}\n\n";
    }
}

/// The statements that add a leaf row `row` to the sums.
inline std::string c_add_row(const c_model& m, const char* indent) {
    std::string out;
    if (m.n_outputs() <= k_c_named_sums) {
        for (index_t d = 0; d < m.n_outputs(); ++d)
            out += std::string(indent) + "sum_" + std::to_string(d) + " += row[" + std::to_string(d) + "];\n";
    } else {
        out += std::string(indent) + "for (d = 0; d < " + c_unsigned(static_cast<std::uint64_t>(m.n_outputs())) +
               "; ++d) sum[d] += row[d];\n";
    }
    return out;
}

inline void write_c_oblivious_loop(std::string& out, const c_model& m) {
    const c_tables& t = m.tables;
    const std::string outputs = c_unsigned(static_cast<std::uint64_t>(m.n_outputs()));
    const std::string goes_right = m.name("goes_right");
    out += "    {\n";
    if (t.uniform_depth != 0) out += "        uint32_t k = 0; /* the tree's first condition slot */\n";
    out +=
        "        const " + std::string(m.value_type()) + "* leaf = " + m.name("leaf") + "; /* its first leaf row */\n";
    if (t.uniform_depth > 8) out += "        uint32_t level;\n";
    if (t.uniform_depth < 0) {
        out += "        for (t = 0; t < " + c_unsigned(static_cast<std::uint64_t>(t.n_trees)) + "; ++t) {\n";
        out += "            const uint32_t depth = " + m.name("depth") + "[t];\n";
        out += "            const " + std::string(m.value_type()) + "* row;\n";
        out += "            uint32_t index = 0, level;\n";
        out += "            for (level = 0; level < depth; ++level) index = (index << 1) | " + goes_right +
               "(numeric, codes, k + level);\n";
        out += "            row = leaf + index * " + outputs + ";\n";
        out += c_add_row(m, "            ");
        out += "            k += depth;\n";
        out += "            leaf += (uint32_t)" + std::to_string(m.n_outputs()) + " << depth;\n";
        out += "        }\n    }\n";
        return;
    }
    const int depth = t.uniform_depth;
    const std::uint64_t stride = (std::uint64_t{1} << depth) * static_cast<std::uint64_t>(m.n_outputs());
    out += "        for (t = 0; t < " + c_unsigned(static_cast<std::uint64_t>(t.n_trees)) + "; ++t) {\n";
    out += "            const " + std::string(m.value_type()) + "* row;\n";
    if (depth > 0) {
        out += "            uint32_t index = 0;\n";
        if (depth > 8) {
            out += "            for (level = 0; level < " + c_unsigned(static_cast<std::uint64_t>(depth)) +
                   "; ++level) index = (index << 1) | " + goes_right + "(numeric, codes, k + level);\n";
        } else {
            for (int level = 0; level < depth; ++level)
                out += "            index = (index << 1) | " + goes_right + "(numeric, codes, k + " +
                       c_unsigned(static_cast<std::uint64_t>(level)) + ");\n";
        }
        out += "            row = leaf + index * " + outputs + ";\n";
    } else {
        out += "            row = leaf;\n";
    }
    out += c_add_row(m, "            ");
    if (depth > 0) out += "            k += " + c_unsigned(static_cast<std::uint64_t>(depth)) + ";\n";
    out += "            leaf += " + c_unsigned(stride) + ";\n";
    out += "        }\n";
    out += "    }\n";
}

inline void write_c_greedy_loop(std::string& out, const c_model& m) {
    const std::string outputs = c_unsigned(static_cast<std::uint64_t>(m.n_outputs()));
    out += "    for (t = 0; t < " + c_unsigned(static_cast<std::uint64_t>(m.n_trees())) + "; ++t) {\n";
    out += "        const " + std::string(m.value_type()) + "* row;\n";
    out += "        int32_t node = " + m.name("root") + "[t];\n";
    out += "        int32_t next;\n";
    out += "        /* Inner nodes hold their left child's slot (> 0), leaves -(leaf row + 1). */\n";
    out += "        while ((next = " + m.name("next") + "[node]) > 0) node = next + (int32_t)" + m.name("goes_right") +
           "(numeric, codes, (uint32_t)node);\n";
    out += "        row = " + m.name("leaf") + " + (uint32_t)(-(next + 1)) * " + outputs + ";\n";
    out += c_add_row(m, "        ");
    out += "    }\n";
}

inline void write_c_predict(std::string& out, const c_model& m) {
    const index_t n_outputs = m.n_outputs();
    const auto bias = [&](index_t d) {
        const float b = m.bias[static_cast<std::size_t>(d)];
        return m.fixed() ? c_int64_literal(fixed_bias(b, m.output_fraction_bits)) : c_float_literal(b);
    };
    out += "void " + m.name("predict") + "(const " + m.input_type() + "* numeric, const int32_t* codes, " +
           m.sum_type() + "* out) {\n";
    out += "    /* The bias first, then the trees in order, one addition per output and tree. */\n";
    if (n_outputs <= k_c_named_sums) {
        for (index_t d = 0; d < n_outputs; ++d)
            out += "    " + std::string(m.sum_type()) + " sum_" + std::to_string(d) + " = " + bias(d) + ";\n";
    } else {
        out += "    " + std::string(m.sum_type()) + " sum[" + std::to_string(n_outputs) + "] = {";
        for (index_t d = 0; d < n_outputs; ++d) out += (d > 0 ? ", " : "") + bias(d);
        out += "};\n    uint32_t d;\n";
    }
    if (m.n_trees() > 0) out += "    uint32_t t;\n";
    out += "    (void)numeric; /* unused where the model has no such features */\n    (void)codes;\n";
    if (m.n_trees() > 0) {
        if (m.tables.greedy)
            write_c_greedy_loop(out, m);
        else
            write_c_oblivious_loop(out, m);
    }
    if (n_outputs <= k_c_named_sums) {
        for (index_t d = 0; d < n_outputs; ++d)
            out += "    out[" + std::to_string(d) + "] = sum_" + std::to_string(d) + ";\n";
    } else {
        out += "    for (d = 0; d < " + c_unsigned(static_cast<std::uint64_t>(n_outputs)) + "; ++d) out[d] = sum[d];\n";
    }
    out += "}\n\n";
}

/// <prefix>_to_fixed: library's to_fixed_input on the float's bits, with integer operations only.
inline void write_c_to_fixed(std::string& out, const c_model& m) {
    std::vector<int> bits = m.input_fraction_bits;
    write_c_array(
        out, "int8_t", m.name("input_fraction_bits"), bits, [](int s) { return std::to_string(s); }, 16);
    const std::string n = c_unsigned(static_cast<std::uint64_t>(m.n_numeric));
    out += "int32_t " + m.name("to_fixed") + "(int32_t feature, float x) {\n";
    out += R"(    union {
        float f;
        uint32_t u;
    } bits;
    uint32_t exponent;
    uint64_t mantissa, magnitude;
    int shift;
    bits.f = x;
    exponent = (bits.u >> 23) & 0xffu;
    mantissa = bits.u & 0x7fffffu;
    if (exponent == 0xffu && mantissa != 0u) return -INT32_MAX; /* NaN */
)";
    out += "    if (feature < 0 || (uint32_t)feature >= " + n + ") return 0;\n";
    out += R"(    if (exponent == 0xffu) {
        magnitude = (uint64_t)INT32_MAX; /* infinity */
    } else {
        /* |x| = mantissa * 2^(exponent - 150); q = |x| * 2^s rounded half up, then the sign. */
        if (exponent == 0u)
            exponent = 1u; /* subnormal: no implicit bit */
        else
            mantissa |= 0x800000u;
)";
    out += "        shift = (int)exponent - 150 + " + m.name("input_fraction_bits") + "[feature];\n";
    out += R"(        if (mantissa == 0u)
            magnitude = 0u;
        else if (shift >= 0)
            magnitude = shift > 38 ? (uint64_t)INT32_MAX : mantissa << shift;
        else if (shift < -40)
            magnitude = 0u;
        else
            magnitude = (mantissa + ((uint64_t)1 << (-shift - 1))) >> -shift;
        if (magnitude > (uint64_t)INT32_MAX) magnitude = (uint64_t)INT32_MAX;
    }
    return (bits.u >> 31) != 0u ? -(int32_t)magnitude : (int32_t)magnitude;
}

)";
}

inline void write_c_category_helpers(std::string& out, const c_model& m) {
    std::vector<std::string> names;
    std::vector<std::int32_t> begin{0};
    for (const auto& column : m.categories) {
        names.insert(names.end(), column.begin(), column.end());
        begin.push_back(static_cast<std::int32_t>(names.size()));
    }
    out += "/* Every categorical column's strings in code order, columns one after another (a null pointer ends\n"
           "   the table, which is never empty). */\n";
    out += "static const char* const " + m.name("category_names") + "[" + std::to_string(names.size() + 1) + "] = {";
    for (const std::string& name : names) out += "\n    \"" + c_escaped(name) + "\",";
    out += "\n    0\n};\n\n";
    write_c_array(
        out, "int32_t", m.name("category_begin"), begin, [](std::int32_t v) { return std::to_string(v); }, 12);
    const std::string columns = std::to_string(m.n_categorical);
    const std::string names_table = m.name("category_names");
    const std::string begin_table = m.name("category_begin");
    out += "int32_t " + m.name("category_count") + "(int32_t column) {\n";
    out += "    if (column < 0 || column >= " + columns + ") return 0;\n";
    out += "    return " + begin_table + "[column + 1] - " + begin_table + "[column];\n}\n\n";
    out += "const char* " + m.name("category_name") + "(int32_t column, int32_t code) {\n";
    out += "    if (code < 0 || code >= " + m.name("category_count") + "(column)) return 0;\n";
    out += "    return " + names_table + "[" + begin_table + "[column] + code];\n}\n\n";
    out += "int32_t " + m.name("category_code") + "(int32_t column, const char* name) {\n";
    out += "    const int32_t count = " + m.name("category_count") + "(column);\n";
    out += "    int32_t code;\n";
    out += "    if (name == 0) return -1;\n";
    out += "    for (code = 0; code < count; ++code) {\n";
    out += "        const char* a = " + names_table + "[" + begin_table + "[column] + code];\n";
    out += R"(        const char* b = name;
        while (*a != '\0' && *a == *b) {
            ++a;
            ++b;
        }
        if (*a == *b) return code;
    }
    return -1;
}

)";
}

inline std::string c_source_text(const c_model& m) {
    std::string out = "/* " + m.prefix + ".c: a gbrl model exported as standalone C99; see " + m.prefix +
                      ".h.\n   Generated by gbrl's C export: do not edit. */\n\n";
    out += "#include \"" + m.prefix + ".h\"\n\n";
    if (!m.fixed()) {
        out += R"(/* Bit-identical outputs need the additions below done as written, in float: a compiler that
   reassociates them (-ffast-math, -Ofast, -fassociative-math) changes the sums. There are no
   multiplications, so contraction into fused multiply-adds cannot; the pragma says so to compilers
   that honour it (GCC ignores it with a warning, and under -std=c99 does not contract anyway). */
#if defined(__FAST_MATH__)
#error "this file must not be compiled with -ffast-math: its float sums would no longer equal the library's"
#endif
#if !defined(__GNUC__) || defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif

)";
    }
    write_c_tables(out, m);
    write_c_goes_right(out, m);
    write_c_predict(out, m);
    if (m.fixed() && m.n_numeric > 0) write_c_to_fixed(out, m);
    if (m.n_categorical > 0) write_c_category_helpers(out, m);
    return out;
}

} // namespace gbrl::detail
