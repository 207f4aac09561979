#pragma once
// Checking the symbol prefix of a C export: every name the export defines starts with it, so it must
// be an identifier that C99 lets a program define.

#include "gbrl/core/error.hpp"
#include "gbrl/export/detail/c_text.hpp"

#include <algorithm>
#include <iterator>
#include <string>
#include <string_view>

namespace gbrl {

/// Longest prefix accepted: with the longest suffix the export adds ("_category_code"), names stay
/// within 63 characters, the significant length C99 guarantees for internal identifiers (external
/// ones get only 31 there, but every current toolchain keeps far more).
inline constexpr std::size_t k_max_c_prefix_length = 48;

/// Throws value_error, naming the problem, unless `prefix` is a C identifier that is not a keyword
/// (C99's, and the C++ keywords a header included from C++ would clash with) and does not start
/// with an underscore (reserved at file scope, where the export's names live).
inline void validate_c_prefix(std::string_view prefix) {
    detail::require(!prefix.empty(), "C export: the symbol prefix is empty; it must be a C identifier");
    const std::string shown = detail::c_escaped(prefix);
    detail::require(prefix.size() <= k_max_c_prefix_length, "C export: the symbol prefix \"", shown, "\" has ",
                    prefix.size(), " characters, at most ", k_max_c_prefix_length, " are accepted");
    const auto is_letter = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; };
    const auto is_digit = [](char c) { return c >= '0' && c <= '9'; };
    detail::require(prefix.front() != '_' && is_letter(prefix.front()), "C export: the symbol prefix \"", shown,
                    "\" must start with a letter (names at file scope that start with an underscore are reserved to "
                    "the C implementation)");
    for (std::size_t k = 0; k < prefix.size(); ++k)
        detail::require(is_letter(prefix[k]) || is_digit(prefix[k]), "C export: the symbol prefix \"", shown,
                        "\" has the character '", detail::c_escaped(prefix.substr(k, 1)), "' at position ", k,
                        "; only letters, digits and underscores are allowed");
    static constexpr std::string_view keywords[] = {
        "auto",   "break",    "case",      "char",     "const",   "continue", "default",  "do",     "double",
        "else",   "enum",     "extern",    "float",    "for",     "goto",     "if",       "inline", "int",
        "long",   "register", "restrict",  "return",   "short",   "signed",   "sizeof",   "static", "struct",
        "switch", "typedef",  "union",     "unsigned", "void",    "volatile", "while",    "bool",   "class",
        "delete", "new",      "namespace", "operator", "private", "public",   "template", "this",   "virtual"};
    detail::require(std::find(std::begin(keywords), std::end(keywords), prefix) == std::end(keywords),
                    "C export: the symbol prefix \"", shown, "\" is a keyword of C or C++");
}

} // namespace gbrl
