#pragma once
// A model's file document as versions 1 and 2 wrote it, for tests of old files: version 2 stored the
// settings' n_threads, version 1 also had no growth statistics.

#include <gbrl/io/model_file.hpp>

#include <nlohmann/json.hpp>

namespace gbrl_test {

/// The model's document with version 2: n_threads stored in the settings, checksum resealed.
template <class Ensemble> nlohmann::json version_two_document(const Ensemble& model) {
    nlohmann::json old = gbrl::to_json_document(model);
    old["version"] = 2;
    old["model"]["settings"]["n_threads"] = model.settings().n_threads;
    old["checksum"] = gbrl::detail::checksum_of(old["model"]);
    return old;
}

/// The model's document with version 1: version 2's, without covers or gains, checksum resealed.
template <class Ensemble> nlohmann::json version_one_document(const Ensemble& model) {
    nlohmann::json old = version_two_document(model);
    old["version"] = 1;
    for (const char* field : {"covers", "gains", "leaf_covers", "level_gains"}) old["model"]["forest"].erase(field);
    old["checksum"] = gbrl::detail::checksum_of(old["model"]);
    return old;
}

} // namespace gbrl_test
