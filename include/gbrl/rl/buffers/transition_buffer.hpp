#pragma once
// The transitions a trainer keeps between collection and training: a rollout (PPO, A2C) or a FIFO
// replay buffer (AWR). Rows are step-major (row = step * n_envs + env), oldest first, so GAE runs
// over them as over one long rollout.
//
// `outputs` holds every row's ensemble outputs under the model as it is now: rows enter with the
// predictions made to act on them, and the trainer writes back its prediction cache after each
// training phase, so values are never re-predicted (a one-tree cache update equals a full predict
// bit for bit). Truncated episodes keep their final observation, so their bootstrap value can be
// taken from the current critic when advantages are computed.

#include "gbrl/core/error.hpp"
#include "gbrl/data/matrix.hpp"
#include "gbrl/io/detail/json_reading.hpp"

#include <algorithm>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace gbrl::rl {

class transition_buffer {
  public:
    transition_buffer() = default;
    transition_buffer(int n_envs, index_t n_numeric, index_t n_categorical, index_t n_outputs, index_t action_dim)
        : observations(0, n_numeric), codes(0, n_categorical), outputs(0, n_outputs), actions(0, action_dim),
          final_observations(0, n_numeric), final_codes(0, n_categorical), n_envs_(n_envs) {}

    [[nodiscard]] index_t size() const { return observations.rows(); }
    [[nodiscard]] int n_envs() const { return n_envs_; }

    /// Room for `rows` transitions, the contents unspecified (a collection writes every row).
    void resize(index_t rows) {
        observations.resize(rows, observations.cols());
        codes.resize(rows, codes.cols());
        outputs.resize(rows, outputs.cols());
        actions.resize(rows, actions.cols());
        for (auto* column : {&log_probs, &values, &rewards}) column->resize(static_cast<std::size_t>(rows));
        starts.resize(static_cast<std::size_t>(rows));
        clear_finals();
    }

    /// Remembers the final observation of a truncated episode whose last transition is `row`.
    void add_final(index_t row, const auto& numeric, const auto& categorical) {
        const index_t k = final_observations.rows();
        final_observations.conservativeResize(k + 1, final_observations.cols());
        final_codes.conservativeResize(k + 1, final_codes.cols());
        final_observations.row(k) = numeric;
        final_codes.row(k) = categorical;
        final_rows.push_back(row);
    }

    void clear() { resize(0); }

    /// Appends `recent` (whole vector steps), then drops the oldest steps beyond `capacity`
    /// transitions. Leaves `recent` with storage to reuse.
    void append(transition_buffer& recent, index_t capacity) {
        detail::require(recent.n_envs_ == n_envs_ && capacity % n_envs_ == 0 && recent.size() % n_envs_ == 0,
                        "transition_buffer: whole vector steps only");
        const index_t total = size() + recent.size();
        const index_t keep = std::min(total, capacity);
        const index_t drop = total - keep;
        const index_t old_rows = size();
        if (drop >= old_rows) { // nothing old survives (every rollout of PPO and A2C): take recent's storage
            swap(recent);
            drop_oldest(drop - old_rows);
            return;
        }
        drop_oldest(drop);
        const index_t kept = size();
        const index_t rows = recent.size();
        grow_by(rows);
        observations.bottomRows(rows) = recent.observations;
        codes.bottomRows(rows) = recent.codes;
        outputs.bottomRows(rows) = recent.outputs;
        actions.bottomRows(rows) = recent.actions;
        std::copy(recent.log_probs.begin(), recent.log_probs.end(), log_probs.begin() + kept);
        std::copy(recent.values.begin(), recent.values.end(), values.begin() + kept);
        std::copy(recent.rewards.begin(), recent.rewards.end(), rewards.begin() + kept);
        std::copy(recent.starts.begin(), recent.starts.end(), starts.begin() + kept);
        for (std::size_t k = 0; k < recent.final_rows.size(); ++k)
            add_final(recent.final_rows[k] + kept, recent.final_observations.row(static_cast<index_t>(k)),
                      recent.final_codes.row(static_cast<index_t>(k)));
    }

    /// Everything, as JSON numbers (floats and doubles both exact).
    [[nodiscard]] nlohmann::json to_json() const {
        nlohmann::json out;
        out["n_envs"] = n_envs_;
        out["rows"] = size();
        out["observations"] = flat(observations);
        out["codes"] = flat(codes);
        out["outputs"] = flat(outputs);
        out["actions"] = flat(actions);
        out["log_probs"] = log_probs;
        out["values"] = values;
        out["rewards"] = rewards;
        out["starts"] = starts;
        out["final_rows"] = final_rows;
        out["final_observations"] = flat(final_observations);
        out["final_codes"] = flat(final_codes);
        return out;
    }

    /// Restores what to_json() saved into a buffer of this one's shapes; every number is read exactly
    /// and checked (model_file_error naming the field).
    void restore(const nlohmann::json& saved, index_t capacity) {
        using detail::read_value;
        const auto envs = read_value<int>(saved.at("n_envs"), "buffer.n_envs");
        detail::require<model_file_error>(envs == n_envs_, "the buffer was saved for ", envs,
                                          " environments, this run has ", n_envs_);
        const auto rows = read_value<long long>(saved.at("rows"), "buffer.rows");
        detail::require<model_file_error>(rows >= 0 && rows <= capacity && rows % n_envs_ == 0, "the buffer holds ",
                                          rows, " transitions, not whole steps of ", n_envs_, " within its capacity ",
                                          capacity);
        resize(static_cast<index_t>(rows));
        read_into(saved, "observations", observations);
        read_into(saved, "codes", codes);
        read_into(saved, "outputs", outputs);
        read_into(saved, "actions", actions);
        read_column(saved, "log_probs", log_probs);
        read_column(saved, "values", values);
        read_column(saved, "rewards", rewards);
        starts = read_value<std::vector<std::uint8_t>>(saved.at("starts"), "buffer.starts");
        detail::require<model_file_error>(starts.size() == static_cast<std::size_t>(rows),
                                          "buffer.starts has the wrong length");
        for (const std::uint8_t start : starts)
            detail::require<model_file_error>(start <= 1, "buffer.starts holds ", int{start}, ", not 0 or 1");
        final_rows = read_value<std::vector<index_t>>(saved.at("final_rows"), "buffer.final_rows");
        for (const index_t row : final_rows)
            detail::require<model_file_error>(row >= 0 && row < rows, "buffer.final_rows names row ", row, " of ",
                                              rows);
        final_observations.resize(static_cast<index_t>(final_rows.size()), final_observations.cols());
        final_codes.resize(static_cast<index_t>(final_rows.size()), final_codes.cols());
        read_into(saved, "final_observations", final_observations);
        read_into(saved, "final_codes", final_codes);
    }

    row_matrix observations;
    code_matrix codes;
    row_matrix outputs; ///< every row's ensemble outputs under the current model
    row_matrix actions;
    std::vector<double> log_probs; ///< at collection
    std::vector<double> values;    ///< at collection (PPO's value clipping compares with them)
    std::vector<double> rewards;   ///< after reward normalisation, without bootstrap
    std::vector<std::uint8_t> starts;
    row_matrix final_observations; ///< of truncated episodes, one row per final_rows entry
    code_matrix final_codes;
    std::vector<index_t> final_rows;

  private:
    void clear_finals() {
        final_observations.resize(0, final_observations.cols());
        final_codes.resize(0, final_codes.cols());
        final_rows.clear();
    }

    void swap(transition_buffer& other) {
        observations.swap(other.observations);
        codes.swap(other.codes);
        outputs.swap(other.outputs);
        actions.swap(other.actions);
        log_probs.swap(other.log_probs);
        values.swap(other.values);
        rewards.swap(other.rewards);
        starts.swap(other.starts);
        final_observations.swap(other.final_observations);
        final_codes.swap(other.final_codes);
        final_rows.swap(other.final_rows);
    }

    void grow_by(index_t rows) {
        const index_t n = size() + rows;
        observations.conservativeResize(n, observations.cols());
        codes.conservativeResize(n, codes.cols());
        outputs.conservativeResize(n, outputs.cols());
        actions.conservativeResize(n, actions.cols());
        for (auto* column : {&log_probs, &values, &rewards}) column->resize(static_cast<std::size_t>(n));
        starts.resize(static_cast<std::size_t>(n));
    }

    void drop_oldest(index_t rows) {
        if (rows <= 0) return;
        const index_t keep = size() - rows;
        const auto shift = [&](auto& m) {
            m.topRows(keep) = m.bottomRows(keep).eval(), m.conservativeResize(keep, m.cols());
        };
        shift(observations);
        shift(codes);
        shift(outputs);
        shift(actions);
        for (auto* column : {&log_probs, &values, &rewards}) column->erase(column->begin(), column->begin() + rows);
        starts.erase(starts.begin(), starts.begin() + rows);
        // Finals of dropped rows go with them; the others move up with their rows.
        std::size_t kept = 0;
        for (std::size_t k = 0; k < final_rows.size(); ++k) {
            if (final_rows[k] < rows) continue;
            final_observations.row(static_cast<index_t>(kept)) = final_observations.row(static_cast<index_t>(k));
            final_codes.row(static_cast<index_t>(kept)) = final_codes.row(static_cast<index_t>(k));
            final_rows[kept++] = final_rows[k] - rows;
        }
        final_rows.resize(kept);
        final_observations.conservativeResize(static_cast<index_t>(kept), final_observations.cols());
        final_codes.conservativeResize(static_cast<index_t>(kept), final_codes.cols());
    }

    template <class Matrix> static std::vector<typename Matrix::Scalar> flat(const Matrix& m) {
        return std::vector<typename Matrix::Scalar>(m.data(), m.data() + m.size());
    }
    template <class Matrix> static void read_into(const nlohmann::json& saved, const char* name, Matrix& m) {
        const auto values =
            detail::read_value<std::vector<typename Matrix::Scalar>>(saved.at(name), std::string("buffer.") + name);
        detail::require<model_file_error>(static_cast<index_t>(values.size()) == m.size(), "buffer.", name, " has ",
                                          values.size(), " values, expected ", m.size());
        std::copy(values.begin(), values.end(), m.data());
    }
    static void read_column(const nlohmann::json& saved, const char* name, std::vector<double>& column) {
        const std::size_t n = column.size();
        column = detail::read_value<std::vector<double>>(saved.at(name), std::string("buffer.") + name);
        detail::require<model_file_error>(column.size() == n, "buffer.", name, " has ", column.size(),
                                          " values, expected ", n);
    }

    int n_envs_ = 1;
};

} // namespace gbrl::rl
