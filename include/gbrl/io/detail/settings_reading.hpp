#pragma once
// Strict reading of a model file's ensemble settings: every member present, none unknown, every
// number exact (json_reading.hpp). nlohmann's generated from_json would convert 1.5 to 1 and map an
// unknown schedule name to the first one.

#include "gbrl/boosting/ensemble_settings.hpp"
#include "gbrl/io/detail/json_reading.hpp"

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace gbrl::detail {

inline schedule_kind read_schedule_kind(const nlohmann::json& schedule) {
    const auto kind = read_field<std::string>(schedule, "kind");
    if (kind == "constant") return schedule_kind::constant;
    if (kind == "linear") return schedule_kind::linear;
    throw model_file_error(concat("model file: unknown learning-rate schedule \"", kind, "\""));
}

inline lr_slice read_lr_slice(const nlohmann::json& slice) {
    require_members(slice, "learning_rates[]", {"begin", "end", "schedule"});
    const nlohmann::json& schedule = field(slice, "schedule");
    require_members(schedule, "schedule", {"kind", "init", "stop", "n_trees"});
    return {read_field<int>(slice, "begin"), read_field<int>(slice, "end"),
            lr_schedule{read_schedule_kind(schedule), read_field<double>(schedule, "init"),
                        read_field<double>(schedule, "stop"), read_field<long long>(schedule, "n_trees")}};
}

/// Model file versions up to this one store the settings' n_threads.
inline constexpr int k_last_version_with_threads = 2;

/// The settings as a model file stores them: all but n_threads, which belongs to the machine.
inline nlohmann::json stored_settings(const ensemble_settings& settings) {
    nlohmann::json object = settings;
    object.erase("n_threads");
    return object;
}

/// The settings stored in a model file of the given version, not yet validated; n_threads is what an
/// older file held (0 in version 3), for validate() to check before the loader drops it.
inline ensemble_settings read_settings(const nlohmann::json& object, int version) {
    const bool with_threads = version <= k_last_version_with_threads;
    if (with_threads)
        require_members(object, "settings",
                        {"n_outputs", "n_numeric", "n_categorical", "tree", "learning_rates", "feature_weights",
                         "n_threads", "seed"});
    else
        require_members(
            object, "settings",
            {"n_outputs", "n_numeric", "n_categorical", "tree", "learning_rates", "feature_weights", "seed"});
    const nlohmann::json& tree = field(object, "tree");
    require_members(tree, "tree", {"max_depth", "n_bins", "min_data_in_leaf", "max_categorical_candidates"});
    ensemble_settings settings;
    settings.n_outputs = read_field<int>(object, "n_outputs");
    settings.n_numeric = read_field<int>(object, "n_numeric");
    settings.n_categorical = read_field<int>(object, "n_categorical");
    settings.tree.max_depth = read_field<int>(tree, "max_depth");
    settings.tree.n_bins = read_field<int>(tree, "n_bins");
    settings.tree.min_data_in_leaf = read_field<index_t>(tree, "min_data_in_leaf");
    settings.tree.max_categorical_candidates = read_field<index_t>(tree, "max_categorical_candidates");
    const nlohmann::json& slices = field(object, "learning_rates");
    require<model_file_error>(slices.is_array(), "model file: field \"learning_rates\" is not an array");
    for (const nlohmann::json& slice : slices) settings.learning_rates.push_back(read_lr_slice(slice));
    settings.feature_weights = read_field<std::vector<double>>(object, "feature_weights");
    if (with_threads) settings.n_threads = read_field<int>(object, "n_threads");
    settings.seed = read_field<std::uint64_t>(object, "seed");
    // Written back, the settings must be what the file holds: a member of ensemble_settings that this
    // reader does not know would show here (and in every round-trip test) instead of being dropped.
    require<model_file_error>((with_threads ? nlohmann::json(settings) : stored_settings(settings)) == object,
                              "model file: the settings do not read back as stored");
    return settings;
}

} // namespace gbrl::detail
