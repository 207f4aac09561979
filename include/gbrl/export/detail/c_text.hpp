#pragma once
// Pieces of C99 source text: exact number literals, escaped strings and comments, and array
// definitions wrapped to a readable width.

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace gbrl::detail {

/// A float as a C99 hexadecimal literal ("-0x1.8p-3f"): exact by construction, so the compiler's
/// decimal conversion never enters the question of bit-identical outputs.
inline std::string c_float_literal(float value) {
    char text[48];
    std::snprintf(text, sizeof text, "%af", static_cast<double>(value));
    return text;
}

/// A double as a C99 hexadecimal literal (exact).
inline std::string c_double_literal(double value) {
    char text[48];
    std::snprintf(text, sizeof text, "%a", value);
    return text;
}

/// An int64 literal. INT64_MIN has no literal of its own in C (the minus applies to a positive
/// constant that does not fit), so it is written as an expression.
inline std::string c_int64_literal(std::int64_t value) {
    if (value == INT64_MIN) return "(-INT64_C(9223372036854775807) - 1)";
    return "INT64_C(" + std::to_string(value) + ")";
}

/// An int32 literal; INT32_MIN, like INT64_MIN, as an expression.
inline std::string c_int32_literal(std::int32_t value) {
    if (value == INT32_MIN) return "(-2147483647 - 1)";
    return std::to_string(value);
}

/// Bytes as the inside of a C string literal: printable ASCII stays, quotes, backslashes and '?'
/// (trigraphs: -std=c99 honours them) are escaped, everything else becomes a 3-digit octal escape,
/// which cannot swallow a following digit the way a hex escape would.
inline std::string c_escaped(std::string_view bytes) {
    std::string out;
    for (const char c : bytes) {
        const auto byte = static_cast<unsigned char>(c);
        if (c == '"' || c == '\\' || c == '?') {
            out += '\\';
            out += c;
        } else if (byte >= 0x20 && byte < 0x7f) {
            out += c;
        } else {
            char octal[8];
            std::snprintf(octal, sizeof octal, "\\%03o", static_cast<unsigned>(byte));
            out += octal;
        }
    }
    return out;
}

/// Text that is safe inside a /* */ comment: escaped as a string would be, and with every "*/"
/// broken up.
inline std::string c_comment_text(std::string_view text) {
    const std::string escaped = c_escaped(text);
    std::string out;
    for (std::size_t k = 0; k < escaped.size(); ++k) {
        out += escaped[k];
        if (escaped[k] == '*' && k + 1 < escaped.size() && escaped[k + 1] == '/') out += '\\';
    }
    return out;
}

/// "static const <type> <name>[n] = {...};" with `per_line` values a line. `literal` turns one value
/// into its C text.
template <class T, class Literal>
void write_c_array(std::string& out, std::string_view type, std::string_view name, const std::vector<T>& values,
                   Literal literal, int per_line = 8) {
    out += "static const ";
    out += type;
    out += ' ';
    out += name;
    out += '[';
    out += std::to_string(values.size());
    out += "] = {";
    for (std::size_t k = 0; k < values.size(); ++k) {
        out += k % static_cast<std::size_t>(per_line) == 0 ? "\n    " : " ";
        out += literal(values[k]);
        if (k + 1 < values.size()) out += ',';
    }
    out += "\n};\n\n";
}

/// The C name of the narrowest standard unsigned type that holds every value in [0, largest].
inline const char* c_unsigned_type(std::uint64_t largest) {
    if (largest <= 0xffu) return "uint8_t";
    if (largest <= 0xffffu) return "uint16_t";
    return "uint32_t";
}

} // namespace gbrl::detail
