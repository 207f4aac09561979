#pragma once
// From an environment's observations to the rows the ensembles read: numeric columns into a float
// matrix, categorical columns into a code matrix whose codes are those of the category dictionary the
// encoder keeps (seeded with the declared vocabularies in order, so a closed column's code is copied,
// never looked up).

#include "gbrl/core/error.hpp"
#include "gbrl/data/category_dictionary.hpp"
#include "gbrl/data/matrix.hpp"
#include "gbrl/rl/envs/environment.hpp"

#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace gbrl {

/// The first column of `space` whose vocabulary `dictionary` does not start with, in code order (a
/// dictionary of another environment's model, say), or -1 when every column's does.
inline int column_not_starting_with_vocabulary(const category_dictionary& dictionary, const categorical_space& space) {
    for (std::size_t c = 0; c < space.columns.size(); ++c) {
        const auto column = static_cast<int>(c);
        const auto& vocabulary = space.columns[c].vocabulary;
        if (column >= dictionary.n_features() || dictionary.size(column) < static_cast<std::int32_t>(vocabulary.size()))
            return column;
        for (std::size_t k = 0; k < vocabulary.size(); ++k)
            if (dictionary.name(column, static_cast<std::int32_t>(k)) != vocabulary[k]) return column;
    }
    return -1;
}

/// Writes observations of one environment type into matrix rows and checks them on the way.
///
/// A closed column's code outside its vocabulary, or a numeric value that is NaN or infinite, throws
/// gbrl::value_error naming the environment, the column and the value. An open column's string is
/// interned: a new string gets the next code of its column (unseen_category::add, for training) or
/// k_unseen_category (unseen_category::unseen, for evaluation with a trained model).
template <environment Env> class observation_encoder {
    using traits = observation_traits<typename Env::observation_type>;

  public:
    static constexpr index_t k_numeric = traits::k_numeric;
    static constexpr index_t k_categorical = traits::k_codes + traits::k_open;

    explicit observation_encoder(const Env& prototype)
        : id_(environment_id(prototype)), space_(categorical_space_of(prototype)),
          dictionary_(static_cast<int>(space_.size())) {
        detail::require<shape_error>(prototype.observation_space().size() == k_numeric, id_,
                                     ": observation_space() has ", prototype.observation_space().size(),
                                     " components, the observation type ", k_numeric, " numeric columns");
        detail::require<shape_error>(space_.size() == k_categorical && space_.n_open() == traits::k_open, id_,
                                     ": categorical_space() declares ", space_.size(), " columns (", space_.n_open(),
                                     " open), the observation type has ", traits::k_codes, " coded and ",
                                     traits::k_open, " open ones");
        space_.validate(id_);
        for (std::size_t c = 0; c < space_.columns.size(); ++c) {
            for (const auto& name : space_.columns[c].vocabulary)
                dictionary_.encode(static_cast<int>(c), name, unseen_category::add);
            vocabulary_sizes_.push_back(static_cast<std::int32_t>(space_.columns[c].vocabulary.size()));
        }
    }

    [[nodiscard]] std::string_view id() const { return id_; }
    [[nodiscard]] const categorical_space& space() const { return space_; }
    /// Every categorical column's strings in code order: the declared vocabularies, then the strings
    /// open columns brought since.
    [[nodiscard]] const category_dictionary& categories() const { return dictionary_; }
    /// Puts back a dictionary saved from an encoder of the same environment (a checkpoint's).
    void restore_categories(const category_dictionary& saved) {
        detail::require(saved.n_features() == dictionary_.n_features(), id_, ": the saved dictionary has ",
                        saved.n_features(), " categorical columns, the environment ", dictionary_.n_features());
        const int mismatch = column_not_starting_with_vocabulary(saved, space_);
        detail::require(mismatch < 0, id_, ": the saved dictionary of column \"",
                        mismatch < 0 ? std::string() : space_.columns[static_cast<std::size_t>(mismatch)].name,
                        "\" does not start with the environment's vocabulary");
        dictionary_ = saved;
    }

    /// Writes observation into row `row` of numeric (k_numeric columns) and codes (k_categorical).
    void write(const typename Env::observation_type& observation, row_matrix& numeric, code_matrix& codes, index_t row,
               unseen_category unseen = unseen_category::add) {
        const auto& values = traits::numeric(observation);
        for (index_t j = 0; j < k_numeric; ++j) {
            const float value = values[static_cast<std::size_t>(j)];
            numeric(row, j) = value;
            if (!std::isfinite(value))
                throw value_error(detail::concat(id_, " (copy ", row, "): observation component ", j,
                                                 " is not finite (", value, ")"));
        }
        if constexpr (k_categorical > 0) {
            const auto coded = traits::codes(observation);
            for (index_t c = 0; c < traits::k_codes; ++c) {
                const std::int32_t code = coded[static_cast<std::size_t>(c)];
                if (code < 0 || code >= vocabulary_sizes_[static_cast<std::size_t>(c)]) [[unlikely]]
                    throw value_error(detail::concat(id_, " (copy ", row, "): categorical column \"",
                                                     space_.columns[static_cast<std::size_t>(c)].name, "\" got code ",
                                                     code, ", outside its vocabulary of ",
                                                     vocabulary_sizes_[static_cast<std::size_t>(c)], " values"));
                codes(row, c) = code;
            }
            const auto open = traits::open_values(observation);
            for (index_t k = 0; k < traits::k_open; ++k) {
                const auto c = static_cast<int>(traits::k_codes + k);
                codes(row, c) = unseen == unseen_category::add
                                    ? dictionary_.encode(c, open[static_cast<std::size_t>(k)], unseen_category::add)
                                    : dictionary_.find(c, open[static_cast<std::size_t>(k)]);
            }
        }
    }

  private:
    std::string id_;
    categorical_space space_;
    category_dictionary dictionary_;
    std::vector<std::int32_t> vocabulary_sizes_;
};

} // namespace gbrl
