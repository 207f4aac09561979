#pragma once
// Checkpoints of an on-policy run: the model files plus the trainer's state, in one folder, so a
// resumed run continues exactly as the uninterrupted run would have.

#include "gbrl/io/detail/bounded_parse.hpp"
#include "gbrl/io/model_file.hpp"
#include "gbrl/rl/actor_critic.hpp"
#include "gbrl/rl/trainers/on_policy_config.hpp"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <type_traits>
#include <vector>

namespace gbrl::detail {

using rl::actor_critic_settings;
using rl::separate_actor_critic;
using rl::shared_actor_critic;

template <class E> void save_models(const shared_actor_critic<E>& model, const std::filesystem::path& folder) {
    save(model.ensemble(), folder / "model.cbor", file_format::cbor);
}
template <class E> void save_models(const separate_actor_critic<E>& model, const std::filesystem::path& folder) {
    save(model.policy_ensemble(), folder / "policy.cbor", file_format::cbor);
    save(model.value_ensemble(), folder / "value.cbor", file_format::cbor);
}
template <class E>
shared_actor_critic<E> load_models(std::type_identity<shared_actor_critic<E>>, const std::filesystem::path& folder,
                                   const actor_critic_settings& settings) {
    return {settings, load<E>(folder / "model.cbor")};
}
template <class E>
separate_actor_critic<E> load_models(std::type_identity<separate_actor_critic<E>>, const std::filesystem::path& folder,
                                     const actor_critic_settings& settings) {
    return {settings, load<E>(folder / "policy.cbor"), load<E>(folder / "value.cbor")};
}

} // namespace gbrl::detail

namespace gbrl::rl {

/// Writes folder/{model.cbor | policy.cbor, value.cbor} and folder/trainer.cbor: the trainer's state
/// and config with a checksum, and the models' tree counts, so that loading rejects a damaged state
/// and a folder whose files come from different moments (a crash between two renames). Each file
/// is written to a temporary name and renamed.
template <class Trainer> void save_checkpoint(const Trainer& trainer, const std::filesystem::path& folder) {
    std::error_code failure;
    std::filesystem::create_directories(folder, failure);
    detail::require<model_file_error>(!failure, "cannot create checkpoint folder ", folder.string(), ": ",
                                      failure.message());
    detail::save_models(trainer.model(), folder);
    const nlohmann::json body = {
        {"config", trainer.config()}, {"state", trainer.state_json()}, {"trees", trainer.model().n_trees()}};
    const nlohmann::json document = {{"checksum", detail::checksum_of(body)}, {"body", body}};
    const std::vector<std::uint8_t> bytes = nlohmann::json::to_cbor(document);
    const auto temporary = folder / "trainer.cbor.tmp";
    {
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
        detail::require<model_file_error>(out.good(), "cannot write ", temporary.string());
    }
    std::filesystem::rename(temporary, folder / "trainer.cbor", failure);
    detail::require<model_file_error>(!failure, "cannot rename ", temporary.string(), ": ", failure.message());
}

/// A trainer restored from a checkpoint folder. config must match the checkpoint's (total_steps may
/// differ); every failure is a gbrl::model_file_error naming the file.
template <class Trainer, class Settings, class Dist, class Loss, class Env>
Trainer load_checkpoint(const std::filesystem::path& folder, const on_policy_config& config, const Settings& settings,
                        const Dist& dist, const Loss& loss, const Env& prototype) {
    const auto path = folder / "trainer.cbor";
    try {
        std::ifstream in(path, std::ios::binary);
        detail::require<model_file_error>(in.good(), "cannot open checkpoint ", path.string());
        const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        const nlohmann::json document =
            detail::parse_bounded(bytes, detail::encoding::cbor, detail::concat("checkpoint ", path.string()));
        const nlohmann::json& body = document.at("body");
        detail::require<model_file_error>(document.at("checksum").get<std::string>() == detail::checksum_of(body),
                                          "checkpoint ", path.string(), ": checksum mismatch; the file is damaged");
        auto saved = body.at("config").get<on_policy_config>();
        saved.total_steps = config.total_steps;
        detail::require<model_file_error>(nlohmann::json(saved) == nlohmann::json(config), "checkpoint ", path.string(),
                                          ": its settings differ from this run's (only total_steps may change on "
                                          "resume)");
        using model_type = std::decay_t<decltype(std::declval<const Trainer&>().model())>;
        Trainer trainer(config, detail::load_models(std::type_identity<model_type>{}, folder, settings), dist, loss,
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
        trainer.restore_state(body.at("state"));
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
