#pragma once
// Categorical observations as they arrive from a user: strings, one row per sample.

#include "gbrl/core/config.hpp"
#include "gbrl/core/error.hpp"

#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

namespace gbrl {

/// A rows x cols table of strings in row-major order.
class string_matrix {
  public:
    string_matrix() = default;
    string_matrix(index_t rows, index_t cols) : rows_(rows), cols_(cols) {
        detail::require<shape_error>(rows >= 0 && cols >= 0, "string_matrix: negative shape ", rows, " x ", cols);
        values_.resize(static_cast<std::size_t>(rows * cols));
    }
    /// From a list of rows, each a list of strings; every row must have the same length.
    string_matrix(std::initializer_list<std::initializer_list<std::string>> rows) {
        rows_ = static_cast<index_t>(rows.size());
        cols_ = rows_ == 0 ? 0 : static_cast<index_t>(rows.begin()->size());
        for (const auto& row : rows) {
            detail::require<shape_error>(static_cast<index_t>(row.size()) == cols_, "string_matrix: row ",
                                         values_.size() / static_cast<std::size_t>(cols_ ? cols_ : 1), " has ",
                                         row.size(), " values, the first row has ", cols_);
            values_.insert(values_.end(), row.begin(), row.end());
        }
    }

    [[nodiscard]] index_t rows() const { return rows_; }
    [[nodiscard]] index_t cols() const { return cols_; }
    std::string& operator()(index_t row, index_t col) { return values_[static_cast<std::size_t>(row * cols_ + col)]; }
    const std::string& operator()(index_t row, index_t col) const {
        return values_[static_cast<std::size_t>(row * cols_ + col)];
    }

  private:
    index_t rows_ = 0;
    index_t cols_ = 0;
    std::vector<std::string> values_;
};

} // namespace gbrl
