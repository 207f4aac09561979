#pragma once
// The trainer whose checkpoints the checkpoint fuzzer loads, and one real checkpoint of it; shared
// with the seed program so that the seeds are checkpoints of exactly this trainer.

#include "fuzz_support.hpp"

#include <gbrl/rl/actor_critic.hpp>
#include <gbrl/rl/distributions/categorical.hpp>
#include <gbrl/rl/envs/cartpole.hpp>
#include <gbrl/rl/envs/time_limit.hpp>
#include <gbrl/rl/losses/ppo.hpp>
#include <gbrl/rl/trainers/checkpoint.hpp>
#include <gbrl/rl/trainers/from_config.hpp>
#include <gbrl/rl/trainers/on_policy_trainer.hpp>

namespace gbrl_fuzz {

using cartpole_env = gbrl::time_limit<gbrl::cartpole>;
using checkpoint_ensemble = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;
using actor_critic = gbrl::rl::shared_actor_critic<checkpoint_ensemble>;
using trainer_type = gbrl::rl::on_policy_trainer<actor_critic, gbrl::rl::categorical, gbrl::rl::ppo, cartpole_env>;

/// Small enough that constructing the trainer for each input stays cheap.
inline gbrl::rl::on_policy_config small_config() {
    gbrl::rl::on_policy_config c;
    c.n_envs = 2;
    c.n_steps = 32;
    c.batch_size = 32;
    c.total_steps = 128;
    c.seed = 7;
    return c;
}

/// The parts of one real checkpoint, kept in memory.
struct template_checkpoint {
    gbrl::rl::on_policy_config config = small_config();
    gbrl::rl::actor_critic_settings settings = gbrl::rl::actor_critic_settings_of(config, 4, 2);
    bytes_t manifest_file;         ///< manifest.json as saved
    nlohmann::json manifest;       ///< manifest.json parsed
    std::string generation_folder; ///< its generation folder's name
    bytes_t model;                 ///< model.cbor
    bytes_t trainer;               ///< trainer.cbor
};

/// Trains the small trainer for two rollouts, saves its checkpoint under scratch and reads it back.
inline template_checkpoint make_template_checkpoint(const std::filesystem::path& scratch) {
    template_checkpoint t;
    trainer_type trainer(t.config, actor_critic(t.settings), gbrl::rl::categorical(2), gbrl::rl::ppo_of(t.config),
                         cartpole_env{});
    trainer.train_until(128); // a state with trees, episodes and optimiser moments
    const auto folder = scratch / "template";
    gbrl::rl::save_checkpoint(trainer, folder);
    t.manifest_file = read_bytes(folder / "manifest.json");
    t.manifest = nlohmann::json::parse(t.manifest_file.begin(), t.manifest_file.end());
    t.generation_folder = gbrl::detail::generation_folder_name(t.manifest.at("body").at("generation").get<long long>());
    t.model = read_bytes(folder / t.generation_folder / "model.cbor");
    t.trainer = read_bytes(folder / t.generation_folder / "trainer.cbor");
    std::filesystem::remove_all(folder);
    return t;
}

inline const template_checkpoint& saved_checkpoint() {
    static const template_checkpoint saved = make_template_checkpoint(scratch_folder("checkpoint"));
    return saved;
}

} // namespace gbrl_fuzz
