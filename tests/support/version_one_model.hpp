#pragma once
// A model's file document as version 1 wrote it (no growth statistics), for tests of old files.

#include <gbrl/io/model_file.hpp>

#include <nlohmann/json.hpp>

namespace gbrl_test {

/// The model's document with version 1 and without covers or gains, checksum resealed.
template <class Ensemble> nlohmann::json version_one_document(const Ensemble& model) {
    nlohmann::json old = gbrl::to_json_document(model);
    old["version"] = 1;
    for (const char* field : {"covers", "gains", "leaf_covers", "level_gains"}) old["model"]["forest"].erase(field);
    old["checksum"] = gbrl::detail::checksum_of(old["model"]);
    return old;
}

} // namespace gbrl_test
