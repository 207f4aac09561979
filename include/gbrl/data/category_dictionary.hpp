#pragma once
// Interning of categorical strings into integer codes, one code space per categorical feature.
// Codes are dense (0, 1, 2, ... in order of first appearance), so trees compare integers and a saved
// model stores each feature's strings in code order.

#include "gbrl/core/error.hpp"
#include "gbrl/data/matrix.hpp"
#include "gbrl/data/string_matrix.hpp"

#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

namespace gbrl {

/// What encode() does with a string the dictionary does not know.
enum class unseen_category {
    add,    ///< training: give it the next code
    unseen, ///< prediction: code k_unseen_category, which takes the "not equal" branch of every split
    reject, ///< strict use: throw value_error
};

/// Per-feature string <-> code tables.
class category_dictionary {
  public:
    category_dictionary() = default;
    explicit category_dictionary(int n_features) : features_(static_cast<std::size_t>(n_features)) {}

    [[nodiscard]] int n_features() const { return static_cast<int>(features_.size()); }
    /// Number of distinct categories seen so far for a feature.
    [[nodiscard]] std::int32_t size(int feature) const {
        return static_cast<std::int32_t>(table_of(feature).names.size());
    }
    /// The string behind a code.
    [[nodiscard]] const std::string& name(int feature, std::int32_t code) const {
        const auto& names = table_of(feature).names;
        detail::require(code >= 0 && code < static_cast<std::int32_t>(names.size()), "category code ", code,
                        " is not in the dictionary of categorical feature ", feature);
        return names[static_cast<std::size_t>(code)];
    }
    /// All strings of a feature in code order.
    [[nodiscard]] const std::vector<std::string>& names(int feature) const { return table_of(feature).names; }

    /// The code of one string.
    std::int32_t encode(int feature, const std::string& value, unseen_category policy) {
        auto& table = table_of(feature);
        if (const auto found = table.codes.find(value); found != table.codes.end()) return found->second;
        switch (policy) {
        case unseen_category::add: {
            const auto code = static_cast<std::int32_t>(table.names.size());
            table.codes.emplace(value, code);
            table.names.push_back(value);
            return code;
        }
        case unseen_category::unseen:
            return k_unseen_category;
        case unseen_category::reject:
            break;
        }
        throw value_error(detail::concat("unknown category \"", value, "\" in categorical feature ", feature));
    }
    /// Lookup only (never adds): k_unseen_category when absent.
    [[nodiscard]] std::int32_t find(int feature, const std::string& value) const {
        const auto& table = table_of(feature);
        const auto found = table.codes.find(value);
        return found == table.codes.end() ? k_unseen_category : found->second;
    }

    /// Codes of a whole table; its columns are the categorical features in order.
    code_matrix encode(const string_matrix& values, unseen_category policy) {
        detail::require<shape_error>(values.cols() == n_features(), "categorical input has ", values.cols(),
                                     " columns, the model has ", n_features(), " categorical features");
        code_matrix codes(values.rows(), values.cols());
        for (index_t i = 0; i < values.rows(); ++i)
            for (index_t c = 0; c < values.cols(); ++c) codes(i, c) = encode(static_cast<int>(c), values(i, c), policy);
        return codes;
    }
    /// Codes of a whole table without changing the dictionary (unseen strings get k_unseen_category).
    [[nodiscard]] code_matrix lookup(const string_matrix& values) const {
        detail::require<shape_error>(values.cols() == n_features(), "categorical input has ", values.cols(),
                                     " columns, the model has ", n_features(), " categorical features");
        code_matrix codes(values.rows(), values.cols());
        for (index_t i = 0; i < values.rows(); ++i)
            for (index_t c = 0; c < values.cols(); ++c) codes(i, c) = find(static_cast<int>(c), values(i, c));
        return codes;
    }

    /// Rebuilds a dictionary from its strings in code order (as saved); duplicates are an error.
    static category_dictionary from_names(const std::vector<std::vector<std::string>>& names) {
        // Feature indices are int and codes int32 (k_unseen_category is -1), so larger tables cannot be
        // addressed; a model file's tables are checked here before any is built.
        detail::require(names.size() <= static_cast<std::size_t>(std::numeric_limits<int>::max()), names.size(),
                        " categorical features are more than a dictionary holds");
        for (std::size_t f = 0; f < names.size(); ++f)
            detail::require(names[f].size() < static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()),
                            "categorical feature ", f, " has ", names[f].size(),
                            " categories, more than 32-bit codes hold");
        category_dictionary dictionary(static_cast<int>(names.size()));
        for (std::size_t f = 0; f < names.size(); ++f)
            for (const auto& name : names[f]) {
                const auto before = dictionary.size(static_cast<int>(f));
                dictionary.encode(static_cast<int>(f), name, unseen_category::add);
                detail::require(dictionary.size(static_cast<int>(f)) == before + 1, "category \"", name,
                                "\" appears twice in the dictionary of categorical feature ", f);
            }
        return dictionary;
    }

  private:
    struct feature_table;
    [[nodiscard]] const feature_table& table_of(int feature) const {
        detail::require(feature >= 0 && feature < n_features(), "categorical feature ", feature,
                        " is not in the dictionary of ", n_features(), " features");
        return features_[static_cast<std::size_t>(feature)];
    }
    feature_table& table_of(int feature) {
        return const_cast<feature_table&>(static_cast<const category_dictionary&>(*this).table_of(feature));
    }

    struct feature_table {
        std::unordered_map<std::string, std::int32_t> codes;
        std::vector<std::string> names;
    };
    std::vector<feature_table> features_;
};

} // namespace gbrl
