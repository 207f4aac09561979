#pragma once
// Observations with numeric and categorical columns, and the space that declares the categorical ones.
//
// A numeric-only environment returns std::array<float, N> as before. An environment with categorical
// columns returns a mixed_observation: its numeric part, and one integer code per categorical column,
// an index into the vocabulary that the environment declares up front in categorical_space(). Steps
// hand out codes, so no string is hashed per step; the strings are there for display, explanations
// and model files (the trainer seeds each ensemble's category dictionary with them in code order, so
// environment codes and ensemble codes are the same numbers).
//
// A column may be declared open: its vocabulary is only what is known up front, and the environment
// reports such a column's values as strings (open_values), which the vectorised environment interns
// into a growing dictionary (see vector_env). Open columns come after the closed ones.

#include "gbrl/core/config.hpp"
#include "gbrl/core/error.hpp"

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace gbrl {

/// One categorical column: its name (for messages, drawings and explanations) and its vocabulary.
struct categorical_column {
    std::string name;
    /// Code k means vocabulary[k]. Strings must be distinct.
    std::vector<std::string> vocabulary;
    /// Values outside the vocabulary may appear (reported as strings, interned while training).
    bool open = false;
};

/// The categorical columns of an environment's observations, closed ones first, then open ones.
struct categorical_space {
    std::vector<categorical_column> columns;

    [[nodiscard]] index_t size() const { return static_cast<index_t>(columns.size()); }
    [[nodiscard]] index_t n_open() const {
        index_t n = 0;
        for (const auto& column : columns) n += column.open ? 1 : 0;
        return n;
    }

    /// Throws value_error unless column names are given, vocabularies hold distinct strings and the
    /// open columns come last; `who` names the environment in the message.
    void validate(std::string_view who) const {
        bool seen_open = false;
        for (std::size_t c = 0; c < columns.size(); ++c) {
            const auto& column = columns[c];
            detail::require(!column.name.empty(), who, ": categorical column ", c, " has no name");
            detail::require(column.open || !column.vocabulary.empty(), who, ": categorical column \"", column.name,
                            "\" is closed but has an empty vocabulary");
            detail::require(!seen_open || column.open, who, ": categorical column \"", column.name,
                            "\" is closed but comes after an open column (open columns go last)");
            seen_open = seen_open || column.open;
            std::vector<std::string_view> sorted(column.vocabulary.begin(), column.vocabulary.end());
            std::sort(sorted.begin(), sorted.end());
            const auto repeat = std::adjacent_find(sorted.begin(), sorted.end());
            detail::require(repeat == sorted.end(), who, ": categorical column \"", column.name, "\" lists \"",
                            repeat == sorted.end() ? std::string_view() : *repeat, "\" twice");
        }
    }
};

/// An observation with NumericN numeric columns, CodesN closed categorical columns (codes into their
/// vocabularies) and OpenN open categorical columns (strings).
template <std::size_t NumericN, std::size_t CodesN, std::size_t OpenN = 0> struct mixed_observation {
    static constexpr std::size_t k_numeric = NumericN;
    static constexpr std::size_t k_codes = CodesN;
    static constexpr std::size_t k_open = OpenN;

    std::array<float, NumericN> numeric{};
    std::array<std::int32_t, CodesN> codes{};
    std::array<std::string, OpenN> open_values{};

    friend bool operator==(const mixed_observation&, const mixed_observation&) = default;
};

namespace detail {

template <class T> struct is_float_array : std::false_type {};
template <std::size_t N> struct is_float_array<std::array<float, N>> : std::true_type {};

template <class T> struct is_mixed_observation : std::false_type {};
template <std::size_t N, std::size_t C, std::size_t O>
struct is_mixed_observation<mixed_observation<N, C, O>> : std::true_type {};

} // namespace detail

/// Observation types: a fixed number of floats, or a mixed_observation.
template <class T>
concept observation = detail::is_float_array<T>::value || detail::is_mixed_observation<T>::value;

/// The column counts of an observation type, and where its parts are.
template <class Observation> struct observation_traits;

template <std::size_t N> struct observation_traits<std::array<float, N>> {
    static constexpr index_t k_numeric = static_cast<index_t>(N);
    static constexpr index_t k_codes = 0;
    static constexpr index_t k_open = 0;
    static const std::array<float, N>& numeric(const std::array<float, N>& o) { return o; }
    static std::span<const std::int32_t> codes(const std::array<float, N>&) { return {}; }
    static std::span<const std::string> open_values(const std::array<float, N>&) { return {}; }
};

template <std::size_t N, std::size_t C, std::size_t O> struct observation_traits<mixed_observation<N, C, O>> {
    using type = mixed_observation<N, C, O>;
    static constexpr index_t k_numeric = static_cast<index_t>(N);
    static constexpr index_t k_codes = static_cast<index_t>(C);
    static constexpr index_t k_open = static_cast<index_t>(O);
    static const std::array<float, N>& numeric(const type& o) { return o.numeric; }
    static std::span<const std::int32_t> codes(const type& o) { return o.codes; }
    static std::span<const std::string> open_values(const type& o) { return o.open_values; }
};

/// True for observation types with categorical columns.
template <observation O>
inline constexpr bool has_categorical_columns = observation_traits<O>::k_codes + observation_traits<O>::k_open > 0;

} // namespace gbrl
