// Must not compile: a vector environment of an environment without a portable JSON state cannot be
// checkpointed, and vector_env::snapshot() says so in a static_assert (the test passes only if the
// error holds its message). With GBRL_FAILTEST_VALID defined the environment has save_state() and
// load_state() and the same file must compile (the control).

#include <gbrl/rl/envs/environment.hpp>
#include <gbrl/rl/envs/spaces.hpp>
#include <gbrl/rl/envs/vector_env.hpp>

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string_view>

namespace {

struct counter_env {
    static constexpr std::string_view k_id = "Counter-v0";
    using observation_type = std::array<float, 1>;
    using action_type = int;

    [[nodiscard]] static gbrl::discrete_space action_space() { return {2}; }
    [[nodiscard]] static gbrl::box_space observation_space() { return {{0}, {100}, {1}}; }
    observation_type reset(std::uint64_t) { return reset(); }
    observation_type reset() {
        count_ = 0;
        return {0};
    }
    gbrl::step_result<observation_type> step(int action) {
        count_ += action;
        return {{static_cast<float>(count_)}, 1.0, count_ >= 100, false};
    }
#ifdef GBRL_FAILTEST_VALID
    [[nodiscard]] nlohmann::json save_state() const { return {{"count", count_}}; }
    void load_state(const nlohmann::json& saved) { count_ = saved.at("count").get<int>(); }
#endif

  private:
    int count_ = 0;
};

} // namespace

nlohmann::json snapshot_of_counters() {
    gbrl::vector_env<counter_env> envs(2);
    envs.reset(0);
    return envs.snapshot();
}
