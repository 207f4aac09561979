#pragma once
// Strict reading of a model file's JSON: a missing field, a value of the wrong type, or a number its
// field cannot hold exactly is a model_file_error naming the field, never a default or a conversion.
//
// nlohmann's get<int>() converts whatever number it finds: 1.5 becomes 1, 2^32 + 7 becomes 7, true
// becomes 1, and a double out of the int's range is undefined behaviour. Every number a loader
// reads goes through exact_number() instead.

#include "gbrl/core/error.hpp"

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace gbrl::detail {

inline const nlohmann::json& field(const nlohmann::json& object, const char* name) {
    require<model_file_error>(object.is_object(), "model file: expected an object holding \"", name, "\"");
    const auto found = object.find(name);
    require<model_file_error>(found != object.end(), "model file: missing field \"", name, "\"");
    return *found;
}

/// The value as T if it holds exactly a T: an integer type takes only JSON integers inside its range
/// (no 1.5, no 2.0, no 2^32 + k for an int32, no -1 for an unsigned, no true); a floating-point type
/// takes numbers it represents exactly (a float field no 0.1, which only a double holds), and
/// infinities and NaN, which the field's own checks judge. Returns false otherwise.
template <class T> bool exact_number(const nlohmann::json& value, T& out) {
    static_assert(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>);
    if constexpr (std::is_integral_v<T>) {
        if (value.is_number_unsigned()) {
            const auto stored = value.get<std::uint64_t>();
            if (!std::in_range<T>(stored)) return false;
            out = static_cast<T>(stored);
            return true;
        }
        if (!value.is_number_integer()) return false;
        const auto stored = value.get<std::int64_t>();
        if (!std::in_range<T>(stored)) return false;
        out = static_cast<T>(stored);
        return true;
    } else {
        if (value.is_number_float()) {
            const double stored = value.get<double>();
            // Range first: converting a double outside the float's range is undefined behaviour.
            if (std::isfinite(stored) && (std::abs(stored) > double{std::numeric_limits<T>::max()} ||
                                          static_cast<double>(static_cast<T>(stored)) != stored))
                return false;
            out = static_cast<T>(stored);
            return true;
        }
        // An integer where a float is expected: exact when it survives the round trip. 2^63 and 2^64
        // bound the casts back, which would be undefined at the rounded-up end.
        if (value.is_number_unsigned()) {
            const auto stored = value.get<std::uint64_t>();
            const T converted = static_cast<T>(stored);
            if (!(converted < T(18446744073709551616.0)) || static_cast<std::uint64_t>(converted) != stored)
                return false;
            out = converted;
            return true;
        }
        if (!value.is_number_integer()) return false;
        const auto stored = value.get<std::int64_t>();
        const T converted = static_cast<T>(stored);
        if (!(converted < T(9223372036854775808.0)) || static_cast<std::int64_t>(converted) != stored) return false;
        out = converted;
        return true;
    }
}

/// What a field of type T must hold, for messages.
template <class T> std::string expected_number() {
    if constexpr (std::is_integral_v<T>)
        return concat("an integer in [", +std::numeric_limits<T>::min(), ", ", +std::numeric_limits<T>::max(), "]");
    else
        return sizeof(T) == 4 ? "a number a 32-bit float holds exactly" : "a number a double holds exactly";
}

/// A short rendering of a (possibly large) value for a message.
inline std::string shown_value(const nlohmann::json& value) {
    std::string text = value.is_structured() ? (value.is_array() ? "an array" : "an object") : value.dump();
    if (text.size() > 40) text = text.substr(0, 37) + "...";
    return text;
}

template <class T> struct is_vector : std::false_type {};
template <class T, class A> struct is_vector<std::vector<T, A>> : std::true_type {};

/// The value as T, checked strictly (numbers exactly, strings as strings, vectors element by element);
/// other types through nlohmann's conversion. name (and index, when not -1) say where it was.
template <class T> T read_value(const nlohmann::json& value, std::string_view name, std::int64_t index = -1) {
    // Messages are built only on failure: a forest has millions of numbers.
    const auto fail = [&](const auto&... expected) {
        const std::string where = index < 0 ? concat("\"", name, "\"") : concat("\"", name, "\"[", index, "]");
        return model_file_error(concat("field ", where, " holds ", shown_value(value), ", ", expected...));
    };
    if constexpr (std::is_same_v<T, bool>) {
        if (!value.is_boolean()) throw fail("not true or false");
        return value.get<bool>();
    } else if constexpr (std::is_arithmetic_v<T>) {
        T out{};
        if (!exact_number(value, out)) throw fail("which is not ", expected_number<T>());
        return out;
    } else if constexpr (std::is_same_v<T, std::string>) {
        if (!value.is_string()) throw fail("not a string");
        return value.get<std::string>();
    } else if constexpr (is_vector<T>::value) {
        if (!value.is_array()) throw fail("not an array");
        T out;
        out.reserve(value.size()); // the elements are already in memory, so this is bounded by the file
        std::int64_t k = 0;
        for (const nlohmann::json& element : value) {
            if constexpr (is_vector<typename T::value_type>::value)
                out.push_back(read_value<typename T::value_type>(element, concat(name, "[", k, "]")));
            else
                out.push_back(read_value<typename T::value_type>(element, name, k));
            ++k;
        }
        return out;
    } else {
        try {
            return value.get<T>();
        } catch (const nlohmann::json::exception& failure) {
            throw fail("which has the wrong type or value: ", failure.what());
        }
    }
}

/// The field converted to T by read_value; any failure names the field.
template <class T> T read_field(const nlohmann::json& object, const char* name) {
    const nlohmann::json& value = field(object, name);
    try {
        return read_value<T>(value, name);
    } catch (const model_file_error& failure) {
        throw model_file_error(concat("model file: ", failure.what()));
    }
}

/// Insists that object has exactly the named members: a missing one or one more is an error, so a
/// misspelt setting never falls back to its default.
inline void require_members(const nlohmann::json& object, const char* name,
                            std::initializer_list<const char*> members) {
    require<model_file_error>(object.is_object(), "model file: field \"", name, "\" is not an object");
    for (const char* member : members)
        require<model_file_error>(object.contains(member), "model file: field \"", name, "\" has no member \"", member,
                                  "\"");
    if (object.size() == members.size()) return;
    for (const auto& [key, value] : object.items()) {
        bool known = false;
        for (const char* member : members) known = known || key == member;
        require<model_file_error>(known, "model file: field \"", name, "\" has an unknown member \"", key, "\"");
    }
}

} // namespace gbrl::detail
