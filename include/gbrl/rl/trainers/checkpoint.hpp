#pragma once
// Checkpoints of an on-policy run: the model files plus the trainer's state, so a resumed run
// continues exactly as the uninterrupted run would have, with one commit point so that a run killed
// at any moment (or a full disk) leaves a checkpoint that resumes.
//
// A checkpoint folder holds manifest.json and one generation folder:
//
//   checkpoint/manifest.json            the commit point: generation, steps, trees, and the size and
//                                       FNV-1a 64 checksum of every part, itself checksummed
//   checkpoint/generation-000007/model.cbor     (shared) or policy.cbor and value.cbor (separate)
//   checkpoint/generation-000007/trainer.cbor   the trainer's state and config
//
// Saving writes the parts of generation N + 1 into a new folder, flushes them to the disk, then
// replaces manifest.json atomically (temporary file, fsync, rename, fsync of the folder), and only
// then removes generation N. Until the rename the old manifest and generation N are untouched, so a
// crash leaves either the old checkpoint or the new one, never a mix; loading verifies every part
// against the manifest and says which one is wrong. A folder in the layout of before the manifest
// (model.cbor and trainer.cbor directly inside) still loads.

#include "gbrl/io/detail/bounded_parse.hpp"
#include "gbrl/io/durable_file.hpp"
#include "gbrl/io/model_file.hpp"
#include "gbrl/rl/actor_critic.hpp"
#include "gbrl/rl/trainers/on_policy_config.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <new>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__unix__) || defined(__APPLE__)
#include <csignal>
#endif

namespace gbrl::rl {

inline constexpr const char* k_checkpoint_format = "gbrl-checkpoint";
inline constexpr int k_checkpoint_version = 1;

} // namespace gbrl::rl

namespace gbrl::detail {

using rl::actor_critic_settings;
using rl::separate_actor_critic;
using rl::shared_actor_critic;

/// One file of a checkpoint: its name in the generation folder and its bytes.
struct checkpoint_part {
    std::string name;
    std::vector<std::uint8_t> bytes;
};

template <class E> std::vector<std::uint8_t> model_bytes(const E& model) {
    return nlohmann::json::to_cbor(to_json_document(model));
}
template <class E> std::vector<checkpoint_part> model_parts(const shared_actor_critic<E>& model) {
    return {{"model.cbor", model_bytes(model.ensemble())}};
}
template <class E> std::vector<checkpoint_part> model_parts(const separate_actor_critic<E>& model) {
    return {{"policy.cbor", model_bytes(model.policy_ensemble())}, {"value.cbor", model_bytes(model.value_ensemble())}};
}

/// An ensemble from a part's bytes; failures name the file.
template <class E> E model_from_bytes(const std::vector<std::uint8_t>& bytes, const std::filesystem::path& path) {
    try {
        nlohmann::json document = parse_model_bytes(bytes);
        const document_release release(document); // freed leaves first: no allocation when memory ran out
        return from_json_document<E>(document);
    } catch (const model_file_error& failure) {
        throw model_file_error(concat(path.string(), ": ", failure.what()));
    } catch (const std::bad_alloc&) {
        throw model_file_error(concat(path.string(), ": out of memory while loading the model"));
    }
}

template <class E, class Read>
shared_actor_critic<E> models_from_parts(std::type_identity<shared_actor_critic<E>>, const Read& read,
                                         const actor_critic_settings& settings) {
    const auto [bytes, path] = read("model.cbor");
    return {settings, model_from_bytes<E>(bytes, path)};
}
template <class E, class Read>
separate_actor_critic<E> models_from_parts(std::type_identity<separate_actor_critic<E>>, const Read& read,
                                           const actor_critic_settings& settings) {
    const auto [policy, policy_path] = read("policy.cbor");
    const auto [value, value_path] = read("value.cbor");
    return {settings, model_from_bytes<E>(policy, policy_path), model_from_bytes<E>(value, value_path)};
}

inline std::string checksum_text(const std::vector<std::uint8_t>& bytes) {
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(fnv1a64(bytes)));
    return text;
}

inline std::string generation_folder_name(long long generation) {
    char name[32];
    std::snprintf(name, sizeof name, "generation-%06lld", generation);
    return name;
}

/// Test hook of the crash-consistency test (tests/gbrl_train/crash_consistency.cpp): with
/// GBRL_TEST_KILL_AT=<n>:<phase>, the process kills itself (SIGKILL, as kill -9 would) when its n-th
/// checkpoint save reaches that phase. Unset in normal use; costs one comparison per phase.
inline int next_checkpoint_save() {
    static int saves = 0;
    return ++saves;
}
inline void checkpoint_test_point(int save, const char* phase) {
#if defined(__unix__) || defined(__APPLE__)
    static const std::string wanted = [] {
        const char* value = std::getenv("GBRL_TEST_KILL_AT");
        return std::string(value != nullptr ? value : "");
    }();
    if (!wanted.empty() && wanted == std::to_string(save) + ":" + phase) std::raise(SIGKILL);
#else
    (void)save;
    (void)phase;
#endif
}

/// The parsed, verified manifest of a checkpoint folder.
struct checkpoint_manifest {
    long long generation = 0;
    std::filesystem::path folder; ///< the generation folder
    nlohmann::json parts;         ///< [{name, bytes, fnv1a64}]
};

inline std::filesystem::path manifest_path(const std::filesystem::path& folder) { return folder / "manifest.json"; }

inline checkpoint_manifest read_manifest(const std::filesystem::path& folder) {
    const auto path = manifest_path(folder);
    const std::vector<std::uint8_t> bytes = read_file_bytes(path);
    try {
        const nlohmann::json document = parse_bounded(bytes, encoding::json, concat("checkpoint ", path.string()));
        const nlohmann::json& body = document.at("body");
        require<model_file_error>(document.at("checksum").get<std::string>() == checksum_of(body), "checkpoint ",
                                  path.string(), ": checksum mismatch; the manifest is damaged");
        require<model_file_error>(body.at("format").get<std::string>() == rl::k_checkpoint_format &&
                                      body.at("version").get<int>() == rl::k_checkpoint_version,
                                  "checkpoint ", path.string(), ": not a gbrl checkpoint manifest of version ",
                                  rl::k_checkpoint_version);
        checkpoint_manifest manifest;
        manifest.generation = body.at("generation").get<long long>();
        require<model_file_error>(manifest.generation > 0, "checkpoint ", path.string(), ": generation ",
                                  manifest.generation);
        manifest.folder = folder / generation_folder_name(manifest.generation);
        manifest.parts = body.at("parts");
        require<model_file_error>(manifest.parts.is_array() && !manifest.parts.empty(), "checkpoint ", path.string(),
                                  ": no parts");
        return manifest;
    } catch (const nlohmann::json::exception& failure) {
        throw model_file_error(concat("checkpoint ", path.string(), " is damaged: ", failure.what()));
    }
}

/// The bytes of a part named in the manifest, checked against its recorded size and checksum.
inline std::pair<std::vector<std::uint8_t>, std::filesystem::path>
read_verified_part(const checkpoint_manifest& manifest, const std::string& name) {
    for (const nlohmann::json& part : manifest.parts) {
        if (part.at("name").get<std::string>() != name) continue;
        const auto path = manifest.folder / name;
        std::vector<std::uint8_t> bytes = read_file_bytes(path);
        require<model_file_error>(bytes.size() == part.at("bytes").get<std::size_t>() &&
                                      checksum_text(bytes) == part.at("fnv1a64").get<std::string>(),
                                  "checkpoint part ", path.string(), " (", bytes.size(),
                                  " bytes) does not match the manifest (", part.at("bytes").get<std::size_t>(),
                                  " bytes, checksum ", part.at("fnv1a64").get<std::string>(),
                                  "): it is damaged or comes from another checkpoint");
        return {std::move(bytes), path};
    }
    throw model_file_error(
        concat("checkpoint ", manifest_path(manifest.folder.parent_path()).string(), " lists no part named ", name));
}

/// Removes everything in the checkpoint folder but the manifest and the current generation: older
/// generations, folders of saves that never committed, temporary files, the files of the old layout.
inline void remove_stale_checkpoint_entries(const std::filesystem::path& folder, const std::string& current) {
    std::error_code ignored;
    for (const auto& entry : std::filesystem::directory_iterator(folder, ignored)) {
        const std::string name = entry.path().filename().string();
        if (name == "manifest.json" || name == current) continue;
        const bool ours = name.starts_with("generation-") || name.starts_with("manifest.json") ||
                          name == "model.cbor" || name == "policy.cbor" || name == "value.cbor" ||
                          name == "trainer.cbor" || name.ends_with(".tmp");
        if (ours) std::filesystem::remove_all(entry.path(), ignored);
    }
}

} // namespace gbrl::detail

namespace gbrl::rl {

/// Whether folder holds a committed checkpoint (a manifest, or the layout of before the manifest).
[[nodiscard]] inline bool has_checkpoint(const std::filesystem::path& folder) {
    return std::filesystem::exists(detail::manifest_path(folder)) || std::filesystem::exists(folder / "trainer.cbor");
}

/// The path of one part (model.cbor, policy.cbor, value.cbor, trainer.cbor) of the checkpoint in
/// folder, checked against the manifest: for tools that read a checkpoint's models.
[[nodiscard]] inline std::filesystem::path checkpoint_part_path(const std::filesystem::path& folder,
                                                                const std::string& name) {
    if (!std::filesystem::exists(detail::manifest_path(folder)) && std::filesystem::exists(folder / "trainer.cbor"))
        return folder / name; // the layout of before the manifest
    return detail::read_verified_part(detail::read_manifest(folder), name).second;
}

/// Writes the trainer's checkpoint into folder with one commit point (see the top of this file).
/// The trainer part holds the state and config with a checksum and the models' tree count.
template <class Trainer> void save_checkpoint(const Trainer& trainer, const std::filesystem::path& folder) {
    const int save = detail::next_checkpoint_save(); // the process's n-th save, for the test hook
    detail::checkpoint_test_point(save, "begin");
    std::error_code failure;
    std::filesystem::create_directories(folder, failure);
    detail::require<model_file_error>(!failure, "cannot create checkpoint folder ", folder.string(), ": ",
                                      failure.message());
    long long generation = 1;
    if (std::filesystem::exists(detail::manifest_path(folder))) {
        try {
            generation = detail::read_manifest(folder).generation + 1;
        } catch (const model_file_error&) {
            // A damaged manifest is replaced; generations only need to differ from the folders left.
            generation = 1;
        }
    }
    std::string name = detail::generation_folder_name(generation);
    while (std::filesystem::exists(folder / name)) name = detail::generation_folder_name(++generation);
    const auto generation_folder = folder / name;

    std::vector<detail::checkpoint_part> parts = detail::model_parts(trainer.model());
    const nlohmann::json body = {
        {"config", trainer.config()}, {"state", trainer.state_json()}, {"trees", trainer.model().n_trees()}};
    parts.push_back(
        {"trainer.cbor", nlohmann::json::to_cbor({{"checksum", detail::checksum_of(body)}, {"body", body}})});

    std::filesystem::create_directories(generation_folder, failure);
    detail::require<model_file_error>(!failure, "cannot create checkpoint folder ", generation_folder.string(), ": ",
                                      failure.message());
    nlohmann::json listed = nlohmann::json::array();
    try {
        for (const detail::checkpoint_part& part : parts) {
            detail::write_and_sync(generation_folder / part.name, part.bytes);
            listed.push_back(
                {{"name", part.name}, {"bytes", part.bytes.size()}, {"fnv1a64", detail::checksum_text(part.bytes)}});
            detail::checkpoint_test_point(save, "part");
        }
        detail::sync_directory(generation_folder);
        detail::sync_directory(folder);
    } catch (...) {
        std::filesystem::remove_all(generation_folder, failure);
        throw;
    }
    detail::checkpoint_test_point(save, "parts");

    // The commit point: the new manifest replaces the old one in one rename.
    const nlohmann::json manifest_body = {{"format", k_checkpoint_format},      {"version", k_checkpoint_version},
                                          {"generation", generation},           {"steps", trainer.steps()},
                                          {"trees", trainer.model().n_trees()}, {"parts", listed}};
    const std::string manifest =
        nlohmann::json({{"checksum", detail::checksum_of(manifest_body)}, {"body", manifest_body}}).dump(2) + "\n";
    try {
        replace_file_durably(detail::manifest_path(folder),
                             std::span(reinterpret_cast<const std::uint8_t*>(manifest.data()), manifest.size()),
                             [&] { detail::checkpoint_test_point(save, "manifest"); });
    } catch (...) {
        std::filesystem::remove_all(generation_folder, failure);
        throw;
    }
    detail::checkpoint_test_point(save, "committed");
    detail::remove_stale_checkpoint_entries(folder, name);
    detail::checkpoint_test_point(save, "cleaned");
}

/// A trainer restored from a checkpoint folder. config must match the checkpoint's (total_steps may
/// differ); every failure is a gbrl::model_file_error naming the file.
template <class Trainer, class Settings, class Dist, class Loss, class Env>
Trainer load_checkpoint(const std::filesystem::path& folder, const on_policy_config& config, const Settings& settings,
                        const Dist& dist, const Loss& loss, const Env& prototype) {
    const bool legacy =
        !std::filesystem::exists(detail::manifest_path(folder)) && std::filesystem::exists(folder / "trainer.cbor");
    detail::require<model_file_error>(legacy || std::filesystem::exists(detail::manifest_path(folder)),
                                      "no checkpoint in ", folder.string(), " (no manifest.json)");
    detail::checkpoint_manifest manifest;
    if (!legacy) manifest = detail::read_manifest(folder);
    const auto read = [&](const std::string& name) -> std::pair<std::vector<std::uint8_t>, std::filesystem::path> {
        if (legacy) return {read_file_bytes(folder / name), folder / name};
        return detail::read_verified_part(manifest, name);
    };
    // Not a structured binding: the lambda below uses path, and Clang before 16 cannot capture one.
    const auto trainer_part = read("trainer.cbor");
    const std::vector<std::uint8_t>& bytes = trainer_part.first;
    const std::filesystem::path& path = trainer_part.second;
    try {
        const nlohmann::json document =
            detail::parse_bounded(bytes, detail::encoding::cbor, detail::concat("checkpoint ", path.string()));
        const nlohmann::json& body = document.at("body");
        detail::require<model_file_error>(document.at("checksum").get<std::string>() == detail::checksum_of(body),
                                          "checkpoint ", path.string(), ": checksum mismatch; the file is damaged");
        auto saved = body.at("config").get<on_policy_config>();
        saved.total_steps = config.total_steps;
        saved.n_threads = config.n_threads; // results are the same for any thread count
        detail::require<model_file_error>(nlohmann::json(saved) == nlohmann::json(config), "checkpoint ", path.string(),
                                          ": its settings differ from this run's (only total_steps and n_threads may "
                                          "change on resume)");
        using model_type = std::decay_t<decltype(std::declval<const Trainer&>().model())>;
        Trainer trainer(config, detail::models_from_parts(std::type_identity<model_type>{}, read, settings), dist, loss,
                        prototype);
        const auto trees = [&] { // exactly an integer, not 1.5 read as 1
            try {
                return detail::read_value<index_t>(body.at("trees"), "trees");
            } catch (const model_file_error& failure) {
                throw model_file_error(detail::concat("checkpoint ", path.string(), ": ", failure.what()));
            }
        }();
        detail::require<model_file_error>(trainer.model().n_trees() == trees, "checkpoint ", folder.string(),
                                          ": the model files hold ", trainer.model().n_trees(),
                                          " trees but the trainer state was saved with ", trees);
        try {
            trainer.restore_state(body.at("state"));
        } catch (const error& failure) { // a damaged field, or one that does not fit this run
            throw model_file_error(detail::concat("checkpoint ", path.string(), ": trainer state: ", failure.what()));
        }
        return trainer;
    } catch (const model_file_error&) {
        throw;
    } catch (const nlohmann::json::exception& failure) {
        throw model_file_error(detail::concat("checkpoint ", path.string(), " is damaged: ", failure.what()));
    } catch (const std::exception& failure) {
        throw model_file_error(detail::concat("checkpoint ", path.string(), " cannot be restored: ", failure.what()));
    }
}

} // namespace gbrl::rl
