#pragma once
// XGBoost through its C API, for the benchmarks that measure gbrl against it: owning handles, the
// hist settings under which its trees are the ones gbrl grows, training rounds from labels or from
// gradients, and prediction.
//
// With lambda = 0 and min_child_weight = 0, a unit hessian makes XGBoost's gain at a node
// G_L^2 / n_L + G_R^2 / n_R - G^2 / n, the reduction in squared error of fitting each side by its
// mean gradient, which is what gbrl's L2 score maximises (standardising the gradients, as gbrl's
// L2 does, shifts and scales every gradient alike and leaves the best split where it was); both
// leaves are -eta * mean gradient. XGBoost has no gradient interface for one tree with D > 1
// outputs, so this is the one task on which the two coincide: a single output, squared error.

#include <gbrl/core/config.hpp>
#include <gbrl/data/matrix.hpp>
#include <xgboost/c_api.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace gbrl::bench::xgb {

inline void check(int status, const char* call) {
    if (status != 0) throw std::runtime_error(std::string(call) + " failed: " + XGBGetLastError());
}

/// Owns one XGBoost handle, so that an exception thrown between two calls frees what was made.
/// \tparam Free a function object that frees the handle.
template <class Free> class handle {
  public:
    handle() = default;
    handle(const handle&) = delete;
    handle& operator=(const handle&) = delete;
    ~handle() {
        if (handle_ != nullptr) Free{}(handle_);
    }
    void** out() { return &handle_; }
    [[nodiscard]] void* get() const { return handle_; }

  private:
    void* handle_ = nullptr;
};

struct free_matrix {
    void operator()(DMatrixHandle matrix) const { XGDMatrixFree(matrix); }
};
struct free_booster {
    void operator()(BoosterHandle booster) const { XGBoosterFree(booster); }
};
using matrix = handle<free_matrix>;
using booster = handle<free_booster>;

/// "major.minor.patch" of the library linked.
inline std::string version() {
    int major = 0, minor = 0, patch = 0;
    XGBoostVersion(&major, &minor, &patch);
    return std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(patch);
}

/// A DMatrix of a row-major float table. NaN marks missing values; the data has none.
inline void make_matrix(const float* values, index_t rows, index_t cols, int n_threads, matrix& out) {
    check(XGDMatrixCreateFromMat_omp(values, static_cast<bst_ulong>(rows), static_cast<bst_ulong>(cols), std::nanf(""),
                                     out.out(), n_threads),
          "XGDMatrixCreateFromMat_omp");
}
inline void make_matrix(const row_matrix& features, int n_threads, matrix& out) {
    make_matrix(features.data(), features.rows(), features.cols(), n_threads, out);
}

/// Marks every column as categorical: its values are category codes 0, 1, 2, ...
inline void mark_categorical(const matrix& features, index_t cols) {
    std::vector<const char*> types(static_cast<std::size_t>(cols), "c");
    check(XGDMatrixSetStrFeatureInfo(features.get(), "feature_type", types.data(), static_cast<bst_ulong>(cols)),
          "XGDMatrixSetStrFeatureInfo");
}

inline void set_labels(const matrix& features, const row_matrix& labels) {
    check(XGDMatrixSetFloatInfo(features.get(), "label", labels.data(), static_cast<bst_ulong>(labels.rows())),
          "XGDMatrixSetFloatInfo");
}

/// The hist settings under which an XGBoost tree is the tree gbrl's greedy<l2> grows (see above).
struct hist_settings {
    int max_depth = 4;
    int max_bin = 256;
    double eta = 0.1;
    double base_score = 0.5;
    int n_threads = 1;
    /// gbrl's categorical split sends one category right and the rest left, which is XGBoost's
    /// one-hot split; a large max_cat_to_onehot makes XGBoost take that split for every feature.
    bool categorical = false;
};

inline std::string number_text(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.9g", value);
    return text;
}

/// A booster that trains on (and caches predictions for) `train`, with the hist settings.
inline void make_booster(const matrix& train, const hist_settings& settings, booster& out) {
    DMatrixHandle cached[] = {train.get()};
    check(XGBoosterCreate(cached, 1, out.out()), "XGBoosterCreate");
    const std::pair<std::string, std::string> parameters[] = {
        {"validate_parameters", "1"}, // a misspelt parameter becomes a warning, not a silent default
        {"objective", "reg:squarederror"},
        {"tree_method", "hist"},
        {"max_depth", std::to_string(settings.max_depth)},
        {"eta", number_text(settings.eta)},
        {"max_bin", std::to_string(settings.max_bin)},
        {"lambda", "0"},
        {"min_child_weight", "0"},
        {"base_score", number_text(settings.base_score)},
        {"nthread", std::to_string(settings.n_threads)},
    };
    for (const auto& [name, value] : parameters)
        check(XGBoosterSetParam(out.get(), name.c_str(), value.c_str()), "XGBoosterSetParam");
    if (settings.categorical) check(XGBoosterSetParam(out.get(), "max_cat_to_onehot", "65536"), "XGBoosterSetParam");
}

inline void set_threads(const booster& model, int n_threads) {
    check(XGBoosterSetParam(model.get(), "nthread", std::to_string(n_threads).c_str()), "XGBoosterSetParam");
}

/// One round of the booster's own objective on the matrix's labels.
inline void update_one_iter(const booster& model, int iteration, const matrix& train) {
    check(XGBoosterUpdateOneIter(model.get(), iteration, train.get()), "XGBoosterUpdateOneIter");
}

/// One round on given per-sample gradients and hessians (one of each per row of train).
inline void boost_one_iter(const booster& model, const matrix& train, std::span<float> gradients,
                           std::span<float> hessians) {
    check(XGBoosterBoostOneIter(model.get(), train.get(), gradients.data(), hessians.data(),
                                static_cast<bst_ulong>(gradients.size())),
          "XGBoosterBoostOneIter");
}

/// The number of values a prediction returned, from its shape.
inline std::size_t prediction_size(const bst_ulong* shape, bst_ulong dimensions) {
    bst_ulong size = 1;
    for (bst_ulong k = 0; k < dimensions; ++k) size *= shape[k];
    return static_cast<std::size_t>(size);
}

/// Predictions of every tree on a table, through a DMatrix made of it.
inline std::vector<float> predict(const booster& model, const row_matrix& features, int n_threads) {
    matrix table;
    make_matrix(features, n_threads, table);
    const char* config = R"({"type": 0, "training": false, "iteration_begin": 0, "iteration_end": 0,
                             "strict_shape": false})";
    const bst_ulong* shape = nullptr;
    bst_ulong dimensions = 0;
    const float* result = nullptr;
    check(XGBoosterPredictFromDMatrix(model.get(), table.get(), config, &shape, &dimensions, &result),
          "XGBoosterPredictFromDMatrix");
    const std::size_t size = prediction_size(shape, dimensions);
    if (size != static_cast<std::size_t>(features.rows()))
        throw std::runtime_error("XGBoost returned " + std::to_string(size) + " predictions for " +
                                 std::to_string(features.rows()) + " rows");
    return {result, result + size};
}

/// Predictions of the first `rounds` rounds' trees, in place from a row-major float table (no
/// DMatrix: the analogue of gbrl's predict on a matrix). The values live in the booster until its
/// next call.
inline std::span<const float> predict_in_place(const booster& model, const float* values, index_t rows, index_t cols,
                                               int rounds) {
    const std::string array = R"({"data": [)" + std::to_string(reinterpret_cast<std::uintptr_t>(values)) +
                              R"(, true], "shape": [)" + std::to_string(rows) + ", " + std::to_string(cols) +
                              R"(], "typestr": "<f4", "version": 3})";
    const std::string config = R"({"type": 0, "training": false, "iteration_begin": 0, "iteration_end": )" +
                               std::to_string(rounds) + R"(, "strict_shape": false, "missing": NaN, "cache_id": 0})";
    const bst_ulong* shape = nullptr;
    bst_ulong dimensions = 0;
    const float* result = nullptr;
    check(XGBoosterPredictFromDense(model.get(), array.c_str(), config.c_str(), nullptr, &shape, &dimensions, &result),
          "XGBoosterPredictFromDense");
    return {result, prediction_size(shape, dimensions)};
}

} // namespace gbrl::bench::xgb
