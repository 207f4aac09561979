#pragma once
// The training loop of GBRL (Algorithm 1 inside PPO, A2C or AWR): collect transitions from the
// vectorised environment into a transition buffer, compute GAE over the buffer with the current
// critic, then for each minibatch that the loss's update rule chooses compute per-sample gradients
// from cached predictions, add a tree (shared actor-critic) or two (separate), and update the cache
// with the new trees only.
//
// What differs between the algorithms is declared by types, never by names: the loss's per-sample
// terms (actor_critic_loss), its update rule (update_rules.hpp: how many steps to collect, how many
// transitions to keep, which minibatches to train on), and a distribution's own trainable
// parameters (parameterized_distribution, stepped here by Adam).

#include "gbrl/core/rng.hpp"
#include "gbrl/io/detail/json_reading.hpp"
#include "gbrl/rl/actor_critic.hpp"
#include "gbrl/rl/adam.hpp"
#include "gbrl/rl/buffers/gae.hpp"
#include "gbrl/rl/buffers/transition_buffer.hpp"
#include "gbrl/rl/distributions/distribution.hpp"
#include "gbrl/rl/envs/vector_env.hpp"
#include "gbrl/rl/losses/actor_critic_loss.hpp"
#include "gbrl/rl/trainers/learning_curve.hpp"
#include "gbrl/rl/trainers/on_policy_config.hpp"
#include "gbrl/rl/trainers/prediction_memo.hpp"
#include "gbrl/rl/trainers/reward_normalizer.hpp"
#include "gbrl/rl/trainers/time_breakdown.hpp"
#include "gbrl/rl/trainers/update_rules.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <functional>
#include <iterator>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>
#include <span>
#include <type_traits>
#include <variant>
#include <vector>

namespace gbrl::rl {

/// Deterministic evaluation: mean and standard deviation of episode returns under the mode action.
struct evaluation_result {
    double mean_return = 0;
    double std_return = 0;
    double mean_length = 0;
    int episodes = 0;
};

/// \tparam ActorCritic shared_actor_critic<...> or separate_actor_critic<...>.
/// \tparam Dist models distribution (categorical for discrete actions, diag_gaussian for boxes).
/// \tparam Loss models actor_critic_loss (ppo, a2c or awr); its update_rule says what it does with data.
/// \tparam Env models environment, normally time_limit<...> of a built-in environment.
template <class ActorCritic, distribution Dist, actor_critic_loss Loss, environment Env> class actor_critic_trainer {
  public:
    using progress_callback = std::function<void(const progress_record&)>;
    using rule_type = typename Loss::update_rule;

    actor_critic_trainer(const on_policy_config& config, ActorCritic model, Dist dist, Loss loss, const Env& prototype)
        : config_(config), model_(std::move(model)), dist_(std::move(dist)), loss_(loss),
          rule_(rule_type::from(config_)), envs_(config.n_envs, prototype), random_(config.seed),
          buffer_(empty_buffer()), recent_(empty_buffer()) {
        config_.validate();
        check_spaces();
        normalizer_.gamma = config_.gamma;
        observations_ = envs_.reset(config_.seed);
        codes_ = envs_.codes();
        episode_starts_.assign(static_cast<std::size_t>(config_.n_envs), 1);
    }

    [[nodiscard]] const ActorCritic& model() const { return model_; }
    [[nodiscard]] const Dist& distribution() const { return dist_; }
    [[nodiscard]] long long steps() const { return steps_; }
    [[nodiscard]] const std::vector<progress_record>& history() const { return history_; }
    [[nodiscard]] const on_policy_config& config() const { return config_; }
    /// The transitions the update rule keeps between phases (a replay buffer; empty for rules that
    /// train only on the collection just made), with their outputs under the current model.
    [[nodiscard]] const transition_buffer& transitions() const { return buffer_; }
    /// Wall seconds spent in train() so far (across resumes).
    [[nodiscard]] double seconds() const { return seconds_before_; }
    /// Where those seconds went (this process only: a resumed run starts from zero).
    [[nodiscard]] const time_breakdown& timing() const { return timing_; }
    /// Changes the step budget (a resumed run may be given a new one).
    void set_total_steps(long long total_steps) {
        detail::require(total_steps > 0, "total_steps must be > 0, got ", total_steps);
        config_.total_steps = total_steps;
    }

    /// Trains until config.total_steps environment steps (counting every copy), calling on_progress
    /// about every log_interval_seconds and once at the end, and after_rollout after every rollout's
    /// training (where a checkpoint may be taken).
    void train(const progress_callback& on_progress = {}, const std::function<void()>& after_rollout = {}) {
        train_until(config_.total_steps, on_progress, after_rollout);
    }

    /// The same, stopping after the first rollout that reaches target steps (at most total_steps). The
    /// schedules still run over total_steps, so a run stopped here and resumed equals one that never stopped.
    void train_until(long long target, const progress_callback& on_progress = {},
                     const std::function<void()>& after_rollout = {}) {
        target = std::min(target, config_.total_steps);
        const auto start = std::chrono::steady_clock::now();
        auto last_report = start;
        while (steps_ < target) {
            collect();
            buffer_.append(recent_, rule_.capacity());
            if (rule_.trains_after(steps_)) train_phase();
            // A rule that keeps no more than one collection has no use for these rows any more
            // (and a checkpoint need not carry them).
            if (!keeps_transitions()) buffer_.clear();
            const auto now = std::chrono::steady_clock::now();
            if (std::chrono::duration<double>(now - last_report).count() >= config_.log_interval_seconds ||
                steps_ >= target) {
                last_report = now;
                report(std::chrono::duration<double>(now - start).count() + seconds_before_, on_progress);
            }
            if (after_rollout) after_rollout();
        }
        seconds_before_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }

    /// Mean return over n episodes with the mode action, each episode in a fresh copy of the
    /// environment seeded with seed + k.
    evaluation_result evaluate(int episodes, std::uint64_t seed, const Env& prototype) const {
        detail::require(episodes > 0, "evaluation needs at least one episode, got ", episodes);
        std::vector<double> returns;
        double total_length = 0;
        std::vector<float> action(static_cast<std::size_t>(dist_.action_dim()));
        observation_encoder<Env> encoder(prototype);
        encoder.restore_categories(envs_.categories());
        for (int k = 0; k < episodes; ++k) {
            Env env = prototype;
            auto observation = env.reset(seed + static_cast<std::uint64_t>(k));
            double episode_return = 0;
            row_matrix x(1, vector_env<Env>::k_observation_size);
            code_matrix codes(1, vector_env<Env>::k_categorical_size);
            for (;;) {
                // Open columns' strings that training never met take the "not equal" side of every split.
                encoder.write(observation, x, codes, 0, unseen_category::unseen);
                const row_matrix raw = model_.predict_raw(x, codes);
                row_matrix mode(1, dist_.action_dim());
                dist_.mode(raw.row(0).data(), mode.data());
                mode = clipped(mode);
                std::copy(mode.data(), mode.data() + mode.size(), action.begin());
                const auto result = env.step(to_env_action(action));
                episode_return += result.reward;
                total_length += 1;
                observation = result.observation;
                if (result.terminated || result.truncated) break;
            }
            returns.push_back(episode_return);
        }
        evaluation_result out;
        out.episodes = episodes;
        out.mean_return = std::accumulate(returns.begin(), returns.end(), 0.0) / episodes;
        for (const double r : returns) out.std_return += (r - out.mean_return) * (r - out.mean_return);
        out.std_return = std::sqrt(out.std_return / episodes);
        out.mean_length = total_length / episodes;
        return out;
    }

    /// Everything besides the model that a resumed run needs to continue exactly as this one would:
    /// counters, the generator, the environments, the current observations, episode statistics, the
    /// reward normaliser, the kept transitions (a replay buffer), and a distribution's own parameters
    /// with their Adam state.
    [[nodiscard]] nlohmann::json state_json() const {
        nlohmann::json state;
        state["steps"] = steps_;
        state["episodes"] = episodes_;
        state["seconds"] = seconds_before_;
        state["rng"] = std::vector<std::uint64_t>(std::begin(random_.state()), std::end(random_.state()));
        state["envs"] = envs_.snapshot();
        state["observations"] = std::vector<float>(observations_.data(), observations_.data() + observations_.size());
        state["codes"] = std::vector<std::int32_t>(codes_.data(), codes_.data() + codes_.size());
        state["episode_starts"] = episode_starts_;
        state["recent_returns"] = std::vector<double>(recent_returns_.begin(), recent_returns_.end());
        state["recent_lengths"] = std::vector<double>(recent_lengths_.begin(), recent_lengths_.end());
        state["last_stats"] = {last_stats_.policy_loss, last_stats_.value_loss, last_stats_.entropy_loss,
                               last_stats_.approx_kl, last_stats_.clip_fraction};
        nlohmann::json records = nlohmann::json::array();
        for (const progress_record& r : history_)
            records.push_back({r.steps, r.seconds, r.steps_per_second, r.mean_return, r.mean_length, r.episodes,
                               r.trees, r.policy_loss, r.value_loss, r.entropy_loss, r.approx_kl, r.clip_fraction});
        state["history"] = records;
        state["normalizer"] = normalizer_;
        if (buffer_.size() > 0) state["buffer"] = buffer_.to_json();
        if constexpr (k_own_parameters) {
            state[std::string(Dist::parameters_name)] = dist_.parameters();
            state[std::string(Dist::parameters_name) + "_adam"] = parameters_adam_;
        }
        return state;
    }

    /// Restores what state_json() saved; the model is restored separately (see checkpoint.hpp). Every
    /// number is read exactly (a step count of 1.5 or a generator word of -1 is refused, not
    /// converted) and checked against this run's shapes; failures throw model_file_error.
    void restore_state(const nlohmann::json& state) {
        using detail::read_value;
        const auto count = [&](const char* name) {
            const auto value = read_value<long long>(state.at(name), name);
            detail::require<model_file_error>(value >= 0, "field \"", name, "\" is negative (", value, ")");
            return value;
        };
        steps_ = count("steps");
        episodes_ = count("episodes");
        seconds_before_ = read_value<double>(state.at("seconds"), "seconds");
        detail::require<model_file_error>(std::isfinite(seconds_before_) && seconds_before_ >= 0,
                                          "field \"seconds\" is not a finite time >= 0 (", seconds_before_, ")");
        const auto words = read_value<std::vector<std::uint64_t>>(state.at("rng"), "rng");
        detail::require<model_file_error>(words.size() == 4, "the generator state needs 4 words, got ", words.size());
        const std::uint64_t rng_words[4] = {words[0], words[1], words[2], words[3]};
        random_.set_state(rng_words);
        envs_.restore(state.at("envs"));
        const auto observations = read_value<std::vector<float>>(state.at("observations"), "observations");
        detail::require<model_file_error>(static_cast<index_t>(observations.size()) == observations_.size(),
                                          "observations have ", observations.size(), " values, this run has ",
                                          observations_.size());
        std::copy(observations.begin(), observations.end(), observations_.data());
        const auto codes = state.contains("codes") ? read_value<std::vector<std::int32_t>>(state.at("codes"), "codes")
                                                   : std::vector<std::int32_t>();
        detail::require<model_file_error>(static_cast<index_t>(codes.size()) == codes_.size(), "codes have ",
                                          codes.size(), " values, this run has ", codes_.size());
        std::copy(codes.begin(), codes.end(), codes_.data());
        if constexpr (k_open_columns) model_.extend_categories(envs_.categories());
        episode_starts_ = read_value<std::vector<std::uint8_t>>(state.at("episode_starts"), "episode_starts");
        detail::require<model_file_error>(episode_starts_.size() == static_cast<std::size_t>(config_.n_envs),
                                          "episode_starts has ", episode_starts_.size(), " values for ", config_.n_envs,
                                          " environments");
        for (const std::uint8_t start : episode_starts_)
            detail::require<model_file_error>(start <= 1, "episode_starts holds ", int{start}, ", not 0 or 1");
        const auto returns = read_value<std::vector<double>>(state.at("recent_returns"), "recent_returns");
        const auto lengths = read_value<std::vector<double>>(state.at("recent_lengths"), "recent_lengths");
        recent_returns_.assign(returns.begin(), returns.end());
        recent_lengths_.assign(lengths.begin(), lengths.end());
        const auto stats = read_value<std::vector<double>>(state.at("last_stats"), "last_stats");
        detail::require<model_file_error>(stats.size() == 5, "last_stats needs 5 values, got ", stats.size());
        last_stats_ = {stats[0], stats[1], stats[2], stats[3], stats[4]};
        history_.clear();
        for (const auto& r : state.at("history")) {
            const auto v = read_value<std::vector<double>>(r, "history[]");
            detail::require<model_file_error>(v.size() == 12, "a progress record needs 12 values, got ", v.size());
            const auto whole = [&](std::size_t k) { // counts stored as JSON integers, read exactly
                detail::require<model_file_error>(v[k] >= 0 && v[k] == std::floor(v[k]) && v[k] < 0x1p62,
                                                  "a progress record's count ", k, " is ", v[k]);
                return static_cast<long long>(v[k]);
            };
            history_.push_back({whole(0), v[1], v[2], v[3], v[4], whole(5), whole(6), v[7], v[8], v[9], v[10], v[11]});
        }
        normalizer_ = state.at("normalizer").get<reward_normalizer>(); // doubles only: converted exactly
        const running_moments& moments = normalizer_.returns;
        detail::require<model_file_error>(std::isfinite(moments.mean) && std::isfinite(moments.variance) &&
                                              moments.variance >= 0 && moments.count > 0 &&
                                              std::isfinite(moments.count),
                                          "the reward normaliser's moments are not finite, or not positive");
        detail::require<model_file_error>(normalizer_.discounted.empty() ||
                                              normalizer_.discounted.size() == static_cast<std::size_t>(config_.n_envs),
                                          "the reward normaliser has ", normalizer_.discounted.size(),
                                          " running returns for ", config_.n_envs, " environments");
        if (state.contains("buffer"))
            buffer_.restore(state.at("buffer"), rule_.capacity());
        else
            buffer_.clear();
        if constexpr (k_own_parameters) {
            const std::string name(Dist::parameters_name);
            const auto values = read_value<std::vector<double>>(state.at(name), name);
            detail::require<model_file_error>(values.size() == dist_.parameters().size(), name, " has ", values.size(),
                                              " values, the distribution ", dist_.parameters().size());
            dist_.parameters() = values;
            const nlohmann::json& saved_adam = state.at(name + "_adam");
            parameters_adam_ = saved_adam.get<adam_state>(); // doubles convert exactly; then:
            parameters_adam_.steps = read_value<long long>(saved_adam.at("steps"), name + "_adam.steps");
            detail::require<model_file_error>(parameters_adam_.steps >= 0, name, "_adam.steps is negative");
            for (const auto* moment : {&parameters_adam_.first_moment, &parameters_adam_.second_moment})
                detail::require<model_file_error>(moment->empty() || moment->size() == values.size(), name,
                                                  "_adam has ", moment->size(), " moments for ", values.size(),
                                                  " parameters");
        }
    }

  private:
    using action_type = typename Env::action_type;
    static constexpr bool k_own_parameters = parameterized_distribution<Dist>;
    static constexpr bool k_box_actions = !has_discrete_actions<Env>;
    static constexpr bool k_open_columns = observation_traits<typename Env::observation_type>::k_open > 0;
    /// Observations with categorical columns repeat (a grid world's views), so a rollout remembers the
    /// predictions of those it met (prediction_memo: the same numbers, predicted once); numeric-only
    /// observations almost never repeat, and compile without it.
    static constexpr bool k_memoize = vector_env<Env>::k_categorical_size > 0;

    /// The model, the distribution and the environment must agree on every size before training.
    void check_spaces() const {
        const std::string id(envs_.id());
        detail::require<shape_error>(dist_.n_params() == model_.n_policy_outputs(), "the distribution needs ",
                                     dist_.n_params(), " policy outputs, the actor-critic has ",
                                     model_.n_policy_outputs());
        if constexpr (k_box_actions)
            detail::require<shape_error>(envs_.action_space().size() == dist_.action_dim(), id, " has ",
                                         envs_.action_space().size(), "-dimensional actions, the ", Dist::name,
                                         " policy ", dist_.action_dim());
        else
            detail::require<shape_error>(envs_.action_space().n == dist_.n_params(), id, " has ",
                                         envs_.action_space().n, " actions, the ", Dist::name, " policy ",
                                         dist_.n_params());
        const actor_critic_settings& settings = model_.settings();
        detail::require<shape_error>(settings.n_numeric == vector_env<Env>::k_observation_size &&
                                         settings.n_categorical == vector_env<Env>::k_categorical_size,
                                     id, " observations have ", vector_env<Env>::k_observation_size, " numeric and ",
                                     vector_env<Env>::k_categorical_size,
                                     " categorical columns, the actor-critic was made for ", settings.n_numeric,
                                     " and ", settings.n_categorical);
        const categorical_space& space = envs_.categorical_space();
        const int mismatch = column_not_starting_with_vocabulary(model_.categories(), space);
        detail::require(mismatch < 0, id, ": the actor-critic's categories of column \"",
                        mismatch < 0 ? std::string() : space.columns[static_cast<std::size_t>(mismatch)].name,
                        "\" are not the environment's vocabulary (a model made for another environment?)");
    }

    action_type to_env_action(const std::vector<float>& action) const {
        if constexpr (!k_box_actions) {
            return static_cast<int>(action[0]);
        } else {
            action_type out{};
            for (std::size_t k = 0; k < out.size(); ++k) out[k] = action[k];
            return out;
        }
    }

    [[nodiscard]] transition_buffer empty_buffer() const {
        return {config_.n_envs, vector_env<Env>::k_observation_size, vector_env<Env>::k_categorical_size,
                model_.n_policy_outputs() + 1, dist_.action_dim()};
    }
    [[nodiscard]] index_t recent_rows() const {
        return static_cast<index_t>(config_.n_envs) * rule_.steps_per_collection();
    }
    /// Whether the update rule keeps transitions from one phase to the next (a replay buffer).
    [[nodiscard]] bool keeps_transitions() const { return rule_.capacity() > recent_rows(); }

    /// The update rule's number of vector steps into recent_, with the predictions they acted on.
    void collect() {
        if constexpr (k_memoize) memo_.clear(); // the ensemble has grown since the last collection
        const index_t n_envs = config_.n_envs;
        const int p = model_.n_policy_outputs();
        const int action_dim = dist_.action_dim();
        recent_.resize(recent_rows());
        row_matrix actions(n_envs, action_dim);
        std::vector<double> step_rewards(static_cast<std::size_t>(n_envs));
        std::vector<std::uint8_t> done(static_cast<std::size_t>(n_envs));

        for (int t = 0; t < rule_.steps_per_collection(); ++t) {
            const row_matrix raw = predict_timed(observations_, codes_);
            if constexpr (vector_env<Env>::k_categorical_size > 0)
                recent_.codes.middleRows(t * n_envs, n_envs) = codes_;
            for (index_t e = 0; e < n_envs; ++e) {
                const index_t i = t * n_envs + e;
                const auto s = static_cast<std::size_t>(i);
                dist_.sample(raw.row(e).data(), random_, actions.row(e).data());
                recent_.observations.row(i) = observations_.row(e);
                recent_.outputs.row(i) = raw.row(e);
                recent_.actions.row(i) = actions.row(e);
                recent_.log_probs[s] = dist_.log_prob(raw.row(e).data(), actions.row(e).data());
                recent_.values[s] = raw(e, p);
                recent_.starts[s] = episode_starts_[static_cast<std::size_t>(e)];
            }
            const vector_step_result& result = step_timed(clipped(actions));
            steps_ += n_envs;
            for (index_t e = 0; e < n_envs; ++e) {
                step_rewards[static_cast<std::size_t>(e)] = result.rewards(e);
                done[static_cast<std::size_t>(e)] = result.done(e) ? 1 : 0;
            }
            if (config_.normalize_reward) normalizer_.normalize(step_rewards, done);
            for (index_t e = 0; e < n_envs; ++e) {
                const index_t i = t * n_envs + e;
                recent_.rewards[static_cast<std::size_t>(i)] = step_rewards[static_cast<std::size_t>(e)];
                episode_starts_[static_cast<std::size_t>(e)] = done[static_cast<std::size_t>(e)];
                // A truncated (not terminated) episode still had a future, valued when advantages are computed.
                if (result.truncated(e) && !result.terminated(e))
                    recent_.add_final(i, result.final_observations.row(e), result.final_codes.row(e));
            }
            for (const finished_episode& episode : result.finished) {
                recent_returns_.push_back(episode.episode_return);
                recent_lengths_.push_back(static_cast<double>(episode.length));
                if (recent_returns_.size() > 100) recent_returns_.pop_front(), recent_lengths_.pop_front();
                ++episodes_;
            }
            observations_ = result.observations;
            codes_ = result.codes;
        }
    }

    /// GAE over every kept transition with the current critic: the buffer's outputs are the current
    /// model's, a truncated episode's last reward gets gamma * V(final observation) as
    /// Stable-Baselines3 adds it (so that GAE may cut the episode there), and the observations after
    /// the newest step are valued now.
    void compute_targets() {
        const auto n = static_cast<std::size_t>(buffer_.size());
        const int p = model_.n_policy_outputs();
        targets_rewards_ = buffer_.rewards;
        current_values_.resize(n);
        for (std::size_t i = 0; i < n; ++i) current_values_[i] = buffer_.outputs(static_cast<index_t>(i), p);
        if (!buffer_.final_rows.empty()) {
            const row_matrix raw = predict_timed(buffer_.final_observations, buffer_.final_codes);
            for (std::size_t k = 0; k < buffer_.final_rows.size(); ++k)
                targets_rewards_[static_cast<std::size_t>(buffer_.final_rows[k])] +=
                    config_.gamma * raw(static_cast<index_t>(k), p);
        }
        const row_matrix last = predict_timed(observations_, codes_);
        std::vector<double> last_values(static_cast<std::size_t>(config_.n_envs));
        for (index_t e = 0; e < config_.n_envs; ++e) last_values[static_cast<std::size_t>(e)] = last(e, p);
        advantages_.resize(n);
        returns_.resize(n);
        compute_gae(targets_rewards_, current_values_, buffer_.starts, last_values, episode_starts_, config_.n_envs,
                    config_.gamma, config_.gae_lambda, advantages_, returns_);
    }

    /// Box actions are clipped to the action space before the environment sees them (as SB3 does);
    /// the unclipped sample is what the log-probability was computed for.
    row_matrix clipped(const row_matrix& actions) const {
        if constexpr (!k_box_actions) {
            return actions;
        } else {
            const box_space space = envs_.action_space();
            row_matrix out = actions;
            for (index_t i = 0; i < out.rows(); ++i)
                for (index_t k = 0; k < out.cols(); ++k)
                    out(i, k) = static_cast<float>(std::clamp<double>(out(i, k), space.low[static_cast<std::size_t>(k)],
                                                                      space.high[static_cast<std::size_t>(k)]));
            return out;
        }
    }

    /// One training phase: targets over the kept transitions, then a tree (or two) per minibatch of
    /// the update rule; the buffer keeps the updated predictions.
    void train_phase() {
        compute_targets();
        auto cache = model_.adopt_cache(buffer_.observations, buffer_.codes, buffer_.outputs);
        loss_statistics sum{};
        int n_batches = 0;
        rule_.for_each_minibatch(buffer_.size(), random_, minibatch_rows_, [&](std::span<const std::int32_t> rows) {
            const loss_statistics stats = train_minibatch(cache, rows);
            sum.policy_loss += stats.policy_loss;
            sum.value_loss += stats.value_loss;
            sum.entropy_loss += stats.entropy_loss;
            sum.approx_kl += stats.approx_kl;
            sum.clip_fraction += stats.clip_fraction;
            ++n_batches;
        });
        const double scale = 1.0 / n_batches;
        last_stats_ = {sum.policy_loss * scale, sum.value_loss * scale, sum.entropy_loss * scale, sum.approx_kl * scale,
                       sum.clip_fraction * scale};
        if (keeps_transitions()) buffer_.outputs = model_.outputs(cache);
    }

    /// Every predict of the trainer goes through here: open columns' new strings reach the model's
    /// dictionaries first, then the memo (or the model) predicts.
    row_matrix predict_timed(const row_matrix& numeric, const code_matrix& codes) {
        const phase_clock clock(timing_.predict);
        if constexpr (k_open_columns) model_.extend_categories(envs_.categories());
        if constexpr (k_memoize) {
            if (!config_.memoize_predictions) {
                timing_.predicted_rows += numeric.rows();
                return model_.predict_raw(numeric, codes);
            }
            const long long misses_before = memo_.misses();
            const long long hits_before = memo_.hits();
            row_matrix out =
                memo_.predict(numeric, codes, [&](const row_matrix& new_numeric, const code_matrix& new_codes) {
                    return model_.predict_raw(new_numeric, new_codes);
                });
            timing_.predicted_rows += memo_.misses() - misses_before;
            timing_.reused_rows += memo_.hits() - hits_before;
            return out;
        } else {
            timing_.predicted_rows += numeric.rows();
            return model_.predict_raw(numeric, codes);
        }
    }
    const vector_step_result& step_timed(const row_matrix& actions) {
        const phase_clock clock(timing_.environment);
        try {
            return envs_.step(actions);
        } catch (const value_error& failure) {
            // The environment names its copy and the column; the trainer adds when, so that the
            // observation can be reproduced (the same seed reaches the same step).
            throw value_error(detail::concat(failure.what(), ", in the vector step after training step ", steps_, " (",
                                             envs_.size(), " copies a step, seed ", config_.seed, ")"));
        }
    }

    loss_statistics train_minibatch(typename ActorCritic::cache_type& cache, std::span<const std::int32_t> rows) {
        std::optional<phase_clock> clock(std::in_place, timing_.gradients);
        const auto n = rows.size();
        const actor_critic_outputs outputs = model_.gather(cache, rows);
        row_matrix actions(static_cast<index_t>(n), buffer_.actions.cols());
        std::vector<double> old_log_probs(n), old_values(n), advantages(n), returns(n);
        for (std::size_t k = 0; k < n; ++k) {
            const auto i = static_cast<std::size_t>(rows[k]);
            actions.row(static_cast<index_t>(k)) = buffer_.actions.row(rows[k]);
            old_log_probs[k] = buffer_.log_probs[i];
            old_values[k] = buffer_.values[i];
            advantages[k] = advantages_[i];
            returns[k] = returns_[i];
        }
        if (config_.normalize_advantage && n > 1) normalize(advantages);
        const loss_batch batch{outputs.policy, outputs.value, actions, old_log_probs, old_values, advantages, returns};
        loss_gradients gradients = compute_loss_gradients(loss_, dist_, batch);
        clock.emplace(timing_.fit);
        // The observations are the cache's rows: a device backend has them on the device already.
        model_.step(cache, rows, std::move(gradients.policy), std::move(gradients.value));
        clock.emplace(timing_.cache);
        model_.update(cache);
        clock.reset();
        if constexpr (k_own_parameters) {
            const double progress =
                std::min(1.0, static_cast<double>(steps_) / static_cast<double>(config_.total_steps));
            const double lr = config_.log_std_lr + (config_.log_std_lr_final - config_.log_std_lr) * progress;
            adam{}.step(dist_.parameters(), gradients.distribution_parameters, lr, parameters_adam_);
        }
        return gradients.statistics;
    }

    /// (A - mean) / (std + 1e-8) with the n - 1 standard deviation, as SB3 (torch.std) does.
    static void normalize(std::vector<double>& values) {
        const double mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
        double squares = 0;
        for (const double v : values) squares += (v - mean) * (v - mean);
        const double deviation = std::sqrt(squares / static_cast<double>(values.size() - 1));
        for (double& v : values) v = (v - mean) / (deviation + 1e-8);
    }

    void report(double seconds, const progress_callback& on_progress) {
        progress_record record;
        record.steps = steps_;
        record.seconds = seconds;
        record.steps_per_second = seconds > 0 ? static_cast<double>(steps_) / seconds : 0;
        const auto mean = [](const std::deque<double>& values) {
            return values.empty()
                       ? std::nan("")
                       : std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
        };
        record.mean_return = mean(recent_returns_);
        record.mean_length = mean(recent_lengths_);
        record.episodes = episodes_;
        record.trees = model_.n_trees();
        record.policy_loss = last_stats_.policy_loss;
        record.value_loss = last_stats_.value_loss;
        record.entropy_loss = last_stats_.entropy_loss;
        record.approx_kl = last_stats_.approx_kl;
        record.clip_fraction = last_stats_.clip_fraction;
        history_.push_back(record);
        if (on_progress) on_progress(record);
    }

    on_policy_config config_;
    ActorCritic model_;
    Dist dist_;
    Loss loss_;
    rule_type rule_;
    vector_env<Env> envs_;
    rng random_;
    reward_normalizer normalizer_;
    adam_state parameters_adam_;
    row_matrix observations_;
    code_matrix codes_;
    std::vector<std::uint8_t> episode_starts_;
    long long steps_ = 0;
    long long episodes_ = 0;
    double seconds_before_ = 0;
    std::deque<double> recent_returns_;
    std::deque<double> recent_lengths_;
    loss_statistics last_stats_{};
    time_breakdown timing_;
    [[no_unique_address]] std::conditional_t<
        k_memoize, prediction_memo<vector_env<Env>::k_observation_size, vector_env<Env>::k_categorical_size>,
        std::monostate>
        memo_;
    std::vector<progress_record> history_;

    transition_buffer buffer_; ///< what the update rule keeps
    transition_buffer recent_; ///< the collection in progress
    std::vector<std::int32_t> minibatch_rows_;
    std::vector<double> targets_rewards_, current_values_, advantages_, returns_;
};

} // namespace gbrl::rl
