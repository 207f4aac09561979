// Bounded loading of checkpoints: a trainer state, model part or manifest nested too deep or with a
// duplicate key fails with a model_file_error naming the file, instead of overflowing the stack.

#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>
#include <gbrl/rl/actor_critic.hpp>
#include <gbrl/rl/distributions/categorical.hpp>
#include <gbrl/rl/envs/cartpole.hpp>
#include <gbrl/rl/envs/time_limit.hpp>
#include <gbrl/rl/losses/ppo.hpp>
#include <gbrl/rl/trainers/checkpoint.hpp>
#include <gbrl/rl/trainers/from_config.hpp>
#include <gbrl/rl/trainers/on_policy_trainer.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "support/temporary_folder.hpp"

namespace {

using Catch::Contains;
using bytes_t = std::vector<std::uint8_t>;
using ensemble_type = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;
using actor_critic = gbrl::rl::shared_actor_critic<ensemble_type>;
using cartpole_env = gbrl::time_limit<gbrl::cartpole>;
using trainer_type = gbrl::rl::on_policy_trainer<actor_critic, gbrl::rl::categorical, gbrl::rl::ppo, cartpole_env>;

bytes_t read_bytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const std::filesystem::path& path, const bytes_t& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

int depth_of(const nlohmann::json& value) {
    if (!value.is_structured()) return 0;
    int deepest = 0;
    for (const nlohmann::json& child : value) deepest = std::max(deepest, depth_of(child));
    return deepest + 1;
}

/// The file of that name anywhere under folder (the layout keeps parts in a generation folder).
std::filesystem::path find_part(const std::filesystem::path& folder, const std::string& name) {
    for (const auto& entry : std::filesystem::recursive_directory_iterator(folder))
        if (entry.path().filename() == name) return entry.path();
    FAIL("no " << name << " under " << folder);
    return {};
}

gbrl::rl::on_policy_config small_config() {
    gbrl::rl::on_policy_config config;
    config.n_envs = 2;
    config.n_steps = 32;
    config.batch_size = 32;
    config.total_steps = 128;
    config.seed = 4;
    return config;
}

std::string restore_failure(const std::filesystem::path& folder) {
    const auto config = small_config();
    try {
        (void)gbrl::rl::load_checkpoint<trainer_type>(folder, config, gbrl::rl::actor_critic_settings_of(config, 4, 2),
                                                      gbrl::rl::categorical(2), gbrl::rl::ppo_of(config),
                                                      cartpole_env{});
    } catch (const gbrl::model_file_error& failure) {
        return failure.what();
    } catch (const std::exception& failure) {
        FAIL("not a model_file_error: " << failure.what());
    }
    FAIL("the checkpoint loaded");
    return {};
}

/// CBOR {"body": [[[...]]]} nested 100 K levels deep.
bytes_t deep_cbor() {
    bytes_t bytes{0xA1, 0x64, 'b', 'o', 'd', 'y'};
    bytes.insert(bytes.end(), 100 * 1024, 0x81);
    bytes.push_back(0xF6);
    return bytes;
}

} // namespace

TEST_CASE("checkpoint files nested too deep or with duplicate keys fail with model_file_error naming the file",
          "[io][checkpoint][bounded]") {
    const auto config = small_config();
    const auto settings = gbrl::rl::actor_critic_settings_of(config, 4, 2);
    trainer_type trainer(config, actor_critic(settings), gbrl::rl::categorical(2), gbrl::rl::ppo_of(config),
                         cartpole_env{});
    trainer.train();
    const auto root = gbrl_test::unique_temp_path("gbrl-bounded-checkpoint-test");
    std::filesystem::remove_all(root);
    const auto saved = root / "saved";
    gbrl::rl::save_checkpoint(trainer, saved);

    // The real files are far inside the nesting limit.
    const bytes_t trainer_bytes = read_bytes(find_part(saved, "trainer.cbor"));
    const bytes_t model_bytes = read_bytes(find_part(saved, "model.cbor"));
    const int trainer_depth = depth_of(nlohmann::json::from_cbor(trainer_bytes));
    INFO("trainer.cbor is " << trainer_depth << " levels deep");
    CHECK(trainer_depth <= 8);
    CHECK(depth_of(nlohmann::json::from_cbor(model_bytes)) == 6);
    if (std::filesystem::exists(saved / "manifest.json")) {
        const bytes_t manifest = read_bytes(saved / "manifest.json");
        CHECK(depth_of(nlohmann::json::parse(manifest.begin(), manifest.end())) <= 8);
        // A manifest nested 1 MB deep: its checksum (to_cbor) recursed once per level.
        std::string deep = "{\"checksum\": \"0\", \"body\": " + std::string(1 << 20, '[') + std::string(1 << 20, ']');
        write_bytes(saved / "manifest.json", bytes_t(deep.begin(), deep.end()));
        CHECK_THAT(restore_failure(saved), Contains("manifest.json") && Contains("nested deeper than 64 levels"));
        write_bytes(saved / "manifest.json", manifest);
    }

    // The parts on their own, as in the layout without a manifest, so that each is parsed as it is.
    const auto plain = root / "plain";
    std::filesystem::create_directories(plain);
    const auto restore_with = [&](const bytes_t& trainer_part, const bytes_t& model_part) {
        write_bytes(plain / "trainer.cbor", trainer_part);
        write_bytes(plain / "model.cbor", model_part);
        return restore_failure(plain);
    };
    write_bytes(plain / "trainer.cbor", trainer_bytes);
    write_bytes(plain / "model.cbor", model_bytes);
    const auto restored = gbrl::rl::load_checkpoint<trainer_type>(plain, config, settings, gbrl::rl::categorical(2),
                                                                  gbrl::rl::ppo_of(config), cartpole_env{});
    CHECK(restored.steps() == trainer.steps());

    CHECK_THAT(restore_with(deep_cbor(), model_bytes), Contains("trainer.cbor") && Contains("nested deeper than 64"));
    CHECK_THAT(restore_with(trainer_bytes, deep_cbor()), Contains("model.cbor") && Contains("nested deeper than 64"));

    // A duplicate key: "trees" twice in the body (a second key of its length renamed in the bytes).
    nlohmann::json document = nlohmann::json::from_cbor(trainer_bytes);
    document["body"]["treez"] = document["body"]["trees"];
    bytes_t duplicated = nlohmann::json::to_cbor(document);
    const std::string twin = "treez";
    const auto at = std::search(duplicated.begin(), duplicated.end(), twin.begin(), twin.end());
    REQUIRE(at != duplicated.end());
    *(at + 4) = 's';
    CHECK_THAT(restore_with(duplicated, model_bytes), Contains("trainer.cbor") && Contains("duplicate key \"trees\""));

    // A tree count no int64 holds exactly.
    document = nlohmann::json::from_cbor(trainer_bytes);
    document["body"]["trees"] = 1.5;
    document["checksum"] = gbrl::detail::checksum_of(document["body"]);
    CHECK_THAT(restore_with(nlohmann::json::to_cbor(document), model_bytes),
               Contains("trainer.cbor") && Contains("\"trees\""));

    // The trainer state's numbers are read exactly and checked, not converted (1.5 steps as 1).
    const std::vector<std::pair<std::string, std::function<void(nlohmann::json&)>>> bad_states{
        {"\"steps\"", [](nlohmann::json& state) { state["steps"] = 1.5; }},
        {"\"steps\" is negative", [](nlohmann::json& state) { state["steps"] = -4096; }},
        {"\"episodes\"", [](nlohmann::json& state) { state["episodes"] = "many"; }},
        {"\"seconds\"", [](nlohmann::json& state) { state["seconds"] = -1.0; }},
        {"\"rng\"[2]", [](nlohmann::json& state) { state["rng"][2] = -1; }},
        {"4 words", [](nlohmann::json& state) { state["rng"].erase(3); }},
        {"\"observations\"[0]", [](nlohmann::json& state) { state["observations"][0] = 1e300; }},
        {"episode_starts holds 2", [](nlohmann::json& state) { state["episode_starts"][0] = 2; }},
        {"count 0 is 2.5", [](nlohmann::json& state) { state["history"][0][0] = 2.5; }},
        {"last_stats needs 5", [](nlohmann::json& state) { state["last_stats"].erase(0); }},
        {"\"envs.lengths\"[0]", [](nlohmann::json& state) { state["envs"]["lengths"][0] = 1.5; }},
        {"episode length -3", [](nlohmann::json& state) { state["envs"]["lengths"][0] = -3; }},
        {"\"envs.started\"", [](nlohmann::json& state) { state["envs"]["started"] = 1; }},
        {"\"envs.observations\"[1]", [](nlohmann::json& state) { state["envs"]["observations"][1] = 0.1; }},
        {"normaliser's moments", [](nlohmann::json& state) { state["normalizer"]["returns"]["variance"] = -1.0; }},
        // Each copy's environment state, read by its load_state (time_limit, then CartPole).
        {"\"envs.env_states\"[1]: CartPole-v1: saved time-limit state: field \"elapsed_steps\" holds 1.5",
         [](nlohmann::json& state) { state["envs"]["env_states"][1]["elapsed_steps"] = 1.5; }},
        {"saved time-limit state: missing field \"phase\"",
         [](nlohmann::json& state) { state["envs"]["env_states"][0].erase("phase"); }},
        {"CartPole-v1: saved state: field \"state\"[2] is not finite",
         [](nlohmann::json& state) {
             state["envs"]["env_states"][0]["env"]["state"][2] = std::numeric_limits<double>::quiet_NaN();
         }},
        {"CartPole-v1: saved state: field \"state\" holds an array of 3 numbers, not 4",
         [](nlohmann::json& state) { state["envs"]["env_states"][1]["env"]["state"].erase(0); }},
        {"CartPole-v1: saved state: field \"state\" holds \"upright\", not 4 numbers",
         [](nlohmann::json& state) { state["envs"]["env_states"][1]["env"]["state"] = "upright"; }},
        {"CartPole-v1: saved state: field \"rng\"[3] holds -1",
         [](nlohmann::json& state) { state["envs"]["env_states"][0]["env"]["rng"][3] = -1; }},
        {"CartPole-v1: saved state: field \"version\" holds 1.5",
         [](nlohmann::json& state) { state["envs"]["env_states"][0]["env"]["version"] = 1.5; }},
        {"\"envs.version\" holds 2.5", [](nlohmann::json& state) { state["envs"]["version"] = 2.5; }},
        // A checkpoint of before portable environment state: its environments as raw bytes.
        {"predates portable environment state",
         [](nlohmann::json& state) {
             state["envs"].erase("version");
             state["envs"]["env_bytes"] = state["envs"]["env_states"].size();
             state["envs"].erase("env_states");
         }},
    };
    for (const auto& [expected, change] : bad_states) {
        INFO(expected);
        document = nlohmann::json::from_cbor(trainer_bytes);
        REQUIRE(document["body"]["state"]["history"].size() > 0);
        change(document["body"]["state"]);
        document["checksum"] = gbrl::detail::checksum_of(document["body"]);
        CHECK_THAT(restore_with(nlohmann::json::to_cbor(document), model_bytes),
                   Contains("trainer.cbor") && Contains("trainer state") && Contains(expected));
    }
    std::filesystem::remove_all(root);
}
