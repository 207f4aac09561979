#pragma once
// Strict reading of a model file's JSON: a missing field or a value of the wrong type is a
// model_file_error naming the field, never a default.

#include "gbrl/core/error.hpp"

#include <nlohmann/json.hpp>
#include <string>

namespace gbrl::detail {

inline const nlohmann::json& field(const nlohmann::json& object, const char* name) {
    require<model_file_error>(object.is_object(), "model file: expected an object holding \"", name, "\"");
    const auto found = object.find(name);
    require<model_file_error>(found != object.end(), "model file: missing field \"", name, "\"");
    return *found;
}

/// The field converted to T; any conversion failure names the field.
template <class T> T read_field(const nlohmann::json& object, const char* name) {
    const nlohmann::json& value = field(object, name);
    try {
        return value.get<T>();
    } catch (const nlohmann::json::exception& failure) {
        throw model_file_error(
            concat("model file: field \"", name, "\" has the wrong type or value: ", failure.what()));
    }
}

/// Reads a settings-like aggregate and insists that writing it back gives the same JSON, so a
/// missing, extra or mistyped member is an error instead of a silent default.
template <class T> T read_exact(const nlohmann::json& object, const char* name) {
    T value = read_field<T>(object, name);
    require<model_file_error>(nlohmann::json(value) == field(object, name), "model file: field \"", name,
                              "\" has missing, extra or malformed members");
    return value;
}

} // namespace gbrl::detail
