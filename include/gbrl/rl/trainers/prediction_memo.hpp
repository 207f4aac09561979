#pragma once
// Predictions of observations already met while the ensemble has not changed.
//
// A rollout predicts every environment step's observations over the whole ensemble, and for a batch
// of 16 rows that predict streams every tree from memory (it is bound by memory bandwidth once the
// ensemble outgrows the caches). Categorical worlds repeat themselves: in a small grid the same view
// comes back again and again within a rollout, and its prediction is the same numbers. The memo
// keeps each distinct observation's outputs until the ensemble changes (the trainer clears it before
// every rollout) and predicts only observations it has not met, in one batch. A row's prediction does
// not depend on the other rows of its batch (each row sums the trees in order), so the outputs are
// the ones a full predict gives, bit for bit.

#include "gbrl/core/config.hpp"
#include "gbrl/data/matrix.hpp"

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <unordered_map>
#include <vector>

namespace gbrl::rl {

/// \tparam NumericN, CodesN the observation's numeric and categorical column counts.
template <index_t NumericN, index_t CodesN> class prediction_memo {
  public:
    /// The most observations kept; past it the memo starts afresh (memory stays bounded).
    static constexpr std::size_t k_capacity = std::size_t{1} << 16;

    void clear() {
        index_.clear();
        outputs_.resize(0, outputs_.cols());
        stored_ = 0;
    }

    /// Observations met since the last clear (hits) and predicted (misses), over the memo's life.
    [[nodiscard]] long long hits() const { return hits_; }
    [[nodiscard]] long long misses() const { return misses_; }

    /// The outputs of every row of (numeric, codes): remembered ones copied, the others predicted by
    /// predict(numeric_rows, code_rows) -> row_matrix in one call and remembered.
    template <class Predict>
    row_matrix predict(const row_matrix& numeric, const code_matrix& codes, Predict&& predict) {
        const index_t rows = numeric.rows();
        std::vector<index_t> slot(static_cast<std::size_t>(rows));
        std::vector<index_t> new_rows; // rows of this batch whose observation the memo lacks
        if (index_.size() + static_cast<std::size_t>(rows) > k_capacity) clear();
        for (index_t i = 0; i < rows; ++i) {
            const auto [entry, added] = index_.try_emplace(key_of(numeric, codes, i), stored_);
            if (added) {
                new_rows.push_back(i);
                ++stored_;
            }
            slot[static_cast<std::size_t>(i)] = entry->second;
        }
        hits_ += rows - static_cast<index_t>(new_rows.size());
        misses_ += static_cast<index_t>(new_rows.size());
        if (!new_rows.empty()) {
            row_matrix new_numeric(static_cast<index_t>(new_rows.size()), numeric.cols());
            code_matrix new_codes(static_cast<index_t>(new_rows.size()), codes.cols());
            for (std::size_t k = 0; k < new_rows.size(); ++k) {
                new_numeric.row(static_cast<index_t>(k)) = numeric.row(new_rows[k]);
                new_codes.row(static_cast<index_t>(k)) = codes.row(new_rows[k]);
            }
            const row_matrix predicted = predict(new_numeric, new_codes);
            const index_t first = outputs_.rows();
            outputs_.conservativeResize(first + predicted.rows(), predicted.cols());
            outputs_.bottomRows(predicted.rows()) = predicted;
        }
        row_matrix out(rows, outputs_.cols());
        for (index_t i = 0; i < rows; ++i) out.row(i) = outputs_.row(slot[static_cast<std::size_t>(i)]);
        return out;
    }

  private:
    using key_type = std::array<std::uint32_t, static_cast<std::size_t>(NumericN + CodesN)>;

    /// The row's numbers as words: floats by their bits (so -0 and 0, or two NaN payloads, are two
    /// observations: never a wrong hit), codes as they are.
    static key_type key_of(const row_matrix& numeric, const code_matrix& codes, index_t row) {
        key_type key{};
        for (index_t j = 0; j < NumericN; ++j)
            key[static_cast<std::size_t>(j)] = std::bit_cast<std::uint32_t>(numeric(row, j));
        for (index_t c = 0; c < CodesN; ++c)
            key[static_cast<std::size_t>(NumericN + c)] = static_cast<std::uint32_t>(codes(row, c));
        return key;
    }

    struct key_hash {
        std::size_t operator()(const key_type& key) const {
            // FNV-1a over the words, then a 64-bit finaliser (splitmix64's) for the low bits.
            std::uint64_t h = 1469598103934665603ULL;
            for (const std::uint32_t word : key) h = (h ^ word) * 1099511628211ULL;
            h ^= h >> 30;
            h *= 0xbf58476d1ce4e5b9ULL;
            h ^= h >> 27;
            h *= 0x94d049bb133111ebULL;
            h ^= h >> 31;
            return static_cast<std::size_t>(h);
        }
    };

    std::unordered_map<key_type, index_t, key_hash> index_;
    row_matrix outputs_;
    index_t stored_ = 0;
    long long hits_ = 0;
    long long misses_ = 0;
};

} // namespace gbrl::rl
