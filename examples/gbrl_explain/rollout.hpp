#pragma once
// Episodes of a trained policy in its environment, acting on its mode (the most likely action, or a
// Gaussian's mean clipped to the action box) as gbrl_train's evaluation does, keeping the observations
// it visited: the states whose predictions gbrl_explain explains.

#include <gbrl/gbrl.hpp>
#include <gbrl/rl/envs/environment.hpp>
#include <gbrl/rl/envs/observation_encoder.hpp>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

namespace gbrl_explain {

/// The visited observations and what the explanation needs to name them.
struct rollout_data {
    gbrl::row_matrix numeric;
    gbrl::code_matrix codes;
    std::vector<double> returns;            ///< per episode
    std::vector<std::string> feature_names; ///< numeric columns, then categorical
    std::vector<std::string> action_names;  ///< per policy output
};

/// Runs `episodes` episodes from seeds seed, seed + 1, ... keeping at most max_samples observations,
/// spread evenly over all that were visited. The policy is outputs [0, n_policy_outputs) of model.
template <gbrl::environment Env, class Ensemble>
rollout_data roll_out(const Env& prototype, const Ensemble& model, int episodes, gbrl::index_t max_samples,
                      std::uint64_t seed) {
    constexpr gbrl::index_t n_numeric = gbrl::observation_size<Env>;
    constexpr gbrl::index_t n_categorical = gbrl::categorical_size<Env>;
    gbrl::observation_encoder<Env> encoder(prototype);
    encoder.restore_categories(model.categories());
    std::vector<float> all_numeric;
    std::vector<std::int32_t> all_codes;
    rollout_data out;
    out.feature_names = gbrl::observation_names_of(prototype);
    for (const auto& column : gbrl::categorical_space_of(prototype).columns) out.feature_names.push_back(column.name);
    out.action_names = gbrl::action_names_of(prototype);
    const auto n_actions = static_cast<gbrl::index_t>(out.action_names.size());
    gbrl::detail::require(model.n_outputs() >= n_actions, "the model has ", model.n_outputs(), " outputs but ",
                          prototype.id(), " has ", n_actions, " actions");
    gbrl::row_matrix x(1, n_numeric);
    gbrl::code_matrix c(1, n_categorical);
    for (int k = 0; k < episodes; ++k) {
        Env env = prototype;
        auto observation = env.reset(seed + static_cast<std::uint64_t>(k));
        double episode_return = 0;
        for (;;) {
            encoder.write(observation, x, c, 0, gbrl::unseen_category::unseen);
            all_numeric.insert(all_numeric.end(), x.data(), x.data() + n_numeric);
            all_codes.insert(all_codes.end(), c.data(), c.data() + n_categorical);
            const gbrl::row_matrix raw = model.predict(x, c);
            typename Env::action_type action{};
            if constexpr (gbrl::has_discrete_actions<Env>) {
                const float* logits = raw.row(0).data();
                action = static_cast<int>(std::max_element(logits, logits + n_actions) - logits);
            } else {
                const gbrl::box_space box = prototype.action_space();
                for (std::size_t d = 0; d < action.size(); ++d)
                    action[d] = static_cast<float>(
                        std::clamp<double>(raw(0, static_cast<gbrl::index_t>(d)), box.low[d], box.high[d]));
            }
            const auto result = env.step(action);
            episode_return += result.reward;
            observation = result.observation;
            if (result.terminated || result.truncated) break;
        }
        out.returns.push_back(episode_return);
    }
    const auto visited = static_cast<gbrl::index_t>(all_numeric.size() / std::max<gbrl::index_t>(n_numeric, 1));
    const gbrl::index_t total = n_numeric > 0 ? visited : static_cast<gbrl::index_t>(all_codes.size() / n_categorical);
    const gbrl::index_t kept = std::min(total, max_samples);
    out.numeric.resize(kept, n_numeric);
    out.codes.resize(kept, n_categorical);
    for (gbrl::index_t i = 0; i < kept; ++i) {
        const gbrl::index_t from = i * total / kept; // evenly spread, first observation included
        std::copy_n(all_numeric.data() + from * n_numeric, n_numeric, out.numeric.row(i).data());
        std::copy_n(all_codes.data() + from * n_categorical, n_categorical, out.codes.row(i).data());
    }
    return out;
}

} // namespace gbrl_explain
