// gbrl::cuda: the context (device memory of one ensemble), the mirrored trees, and the host side of
// prediction (uploads, downloads); the kernels and their tiling are in predict_kernels.cuh.

#include "common.cuh"
#include "predict_kernels.cuh"

#include <cstring>

namespace gbrl::cuda_detail {

namespace {

using namespace predict_kernels;

void reset_if_stale(device_forest& mirror, index_t n_trees, bool greedy, index_t n_outputs, index_t n_numeric) {
    if (mirror.n_trees > n_trees || mirror.greedy != greedy || mirror.n_outputs != n_outputs ||
        mirror.n_numeric != n_numeric || mirror.n_trees == 0) {
        mirror.n_trees = 0;
        mirror.n_structure = 0;
        mirror.n_leaves = 0;
        mirror.greedy = greedy;
        mirror.n_outputs = n_outputs;
        mirror.n_numeric = n_numeric;
        const std::int32_t zero = 0;
        mirror.structure_begin.reserve(64);
        mirror.leaf_begin.reserve(64);
        GBRL_CUDA_CHECK(cudaMemcpy(mirror.structure_begin.data(), &zero, sizeof zero, cudaMemcpyHostToDevice));
        GBRL_CUDA_CHECK(cudaMemcpy(mirror.leaf_begin.data(), &zero, sizeof zero, cudaMemcpyHostToDevice));
    }
}

/// Appends the offsets and leaf values of trees [mirror.n_trees, n) to the mirror.
void append_offsets_and_leaves(device_forest& mirror, const std::vector<index_t>& structure_begin,
                               const std::vector<index_t>& leaf_begin, const std::vector<float>& leaf_values,
                               index_t n) {
    const auto m = static_cast<std::size_t>(mirror.n_trees);
    const auto count = static_cast<std::size_t>(n) - m;
    std::vector<std::int32_t> offsets(count);
    for (std::size_t k = 0; k < count; ++k) offsets[k] = to_int32(structure_begin[m + 1 + k], "a structure offset");
    mirror.structure_begin.reserve(m + 1 + count, true, m + 1);
    GBRL_CUDA_CHECK(cudaMemcpy(mirror.structure_begin.data() + m + 1, offsets.data(), count * sizeof(std::int32_t),
                               cudaMemcpyHostToDevice));
    for (std::size_t k = 0; k < count; ++k) offsets[k] = to_int32(leaf_begin[m + 1 + k], "a leaf offset");
    mirror.leaf_begin.reserve(m + 1 + count, true, m + 1);
    GBRL_CUDA_CHECK(cudaMemcpy(mirror.leaf_begin.data() + m + 1, offsets.data(), count * sizeof(std::int32_t),
                               cudaMemcpyHostToDevice));
    const auto leaves_from = static_cast<std::size_t>(leaf_begin[m]);
    const auto leaves_to = static_cast<std::size_t>(leaf_begin[static_cast<std::size_t>(n)]);
    mirror.leaves.reserve(leaves_to, true, mirror.n_leaves);
    GBRL_CUDA_CHECK(cudaMemcpy(mirror.leaves.data() + leaves_from, leaf_values.data() + leaves_from,
                               (leaves_to - leaves_from) * sizeof(float), cudaMemcpyHostToDevice));
    mirror.n_leaves = leaves_to;
    mirror.n_trees = n;
}

void sync(device_forest& mirror, const oblivious_forest& forest) {
    reset_if_stale(mirror, forest.n_trees(), false, forest.n_outputs(), forest.n_numeric());
    const index_t n = forest.n_trees();
    if (mirror.n_trees == n) return;
    const auto& begin = forest.level_begin();
    const auto from = static_cast<std::size_t>(begin[static_cast<std::size_t>(mirror.n_trees)]);
    const auto to = static_cast<std::size_t>(begin[static_cast<std::size_t>(n)]);
    std::vector<device_condition> conditions(to - from);
    for (std::size_t k = from; k < to; ++k) {
        const split_condition& c = forest.conditions()[k];
        float value = c.threshold;
        if (c.feature >= forest.n_numeric()) std::memcpy(&value, &c.category, sizeof value);
        conditions[k - from] = {c.feature, value};
    }
    mirror.conditions.reserve(to, true, mirror.n_structure);
    GBRL_CUDA_CHECK(cudaMemcpy(mirror.conditions.data() + from, conditions.data(),
                               conditions.size() * sizeof(device_condition), cudaMemcpyHostToDevice));
    mirror.n_structure = to;
    append_offsets_and_leaves(mirror, begin, forest.leaf_begin(), forest.leaf_values(), n);
}

void sync(device_forest& mirror, const greedy_forest& forest) {
    reset_if_stale(mirror, forest.n_trees(), true, forest.n_outputs(), forest.n_numeric());
    const index_t n = forest.n_trees();
    if (mirror.n_trees == n) return;
    const auto& begin = forest.node_begin();
    const auto from = static_cast<std::size_t>(begin[static_cast<std::size_t>(mirror.n_trees)]);
    const auto to = static_cast<std::size_t>(begin[static_cast<std::size_t>(n)]);
    std::vector<device_node> nodes(to - from);
    for (std::size_t k = from; k < to; ++k) {
        const greedy_node& node = forest.nodes()[k];
        if (node.is_leaf()) {
            nodes[k - from] = {-1 - node.leaf, 0, 0.0f};
        } else {
            float value = node.condition.threshold;
            if (node.condition.feature >= forest.n_numeric())
                std::memcpy(&value, &node.condition.category, sizeof value);
            nodes[k - from] = {node.condition.feature, node.left, value};
        }
    }
    mirror.nodes.reserve(to, true, mirror.n_structure);
    GBRL_CUDA_CHECK(cudaMemcpy(mirror.nodes.data() + from, nodes.data(), nodes.size() * sizeof(device_node),
                               cudaMemcpyHostToDevice));
    mirror.n_structure = to;
    append_offsets_and_leaves(mirror, begin, forest.leaf_begin(), forest.leaf_values(), n);
}

/// Checks the tree range and the batch's size and brings the mirror up to date; false where there is
/// nothing to predict.
template <class Forest>
bool begin_prediction(context_impl& c, const Forest& forest, const feature_view& features, index_t first,
                      index_t last) {
    detail::require<value_error>(first >= 0 && first <= last && last <= forest.n_trees(), "gbrl::cuda: tree range [",
                                 first, ", ", last, ") is not inside the ", forest.n_trees(), " trees");
    if (first == last || features.rows() == 0) return false;
    to_int32(features.rows() * std::max<index_t>({features.n_numeric(), features.n_categorical(), forest.n_outputs()}),
             "the batch size");
    sync(c.forest, forest);
    return true;
}

template <class Forest>
void predict_on_device(context_impl& c, const Forest& forest, const feature_view& features, index_t first, index_t last,
                       float* predictions) {
    constexpr bool greedy = std::is_same_v<Forest, greedy_forest>;
    if (!begin_prediction(c, forest, features, first, last)) return;
    const index_t rows = features.rows();
    const index_t n_numeric = features.n_numeric();
    const index_t n_categorical = features.n_categorical();
    const index_t n_outputs = forest.n_outputs();
    c.features.reserve(static_cast<std::size_t>(rows * n_numeric));
    c.codes.reserve(static_cast<std::size_t>(rows * n_categorical));
    c.predictions.reserve(static_cast<std::size_t>(rows * n_outputs));
    if (n_numeric > 0)
        upload_rows(c.features.data(), features.numeric_row(0), rows, n_numeric,
                    rows > 1 ? features.numeric_row(1) - features.numeric_row(0) : n_numeric, c.stream);
    if (n_categorical > 0)
        upload_rows(c.codes.data(), features.code_row(0), rows, n_categorical,
                    rows > 1 ? features.code_row(1) - features.code_row(0) : n_categorical, c.stream);
    GBRL_CUDA_CHECK(cudaMemcpyAsync(c.predictions.data(), predictions,
                                    static_cast<std::size_t>(rows * n_outputs) * sizeof(float), cudaMemcpyHostToDevice,
                                    c.stream));

    device_rows batch{c.features.data(), c.codes.data(), rows, n_numeric, n_categorical, c.predictions.data()};
    GBRL_CUDA_CHECK(cudaEventRecord(c.events[0], c.stream));
    predict_trees<greedy>(c.forest, batch, first, last, c.partials, c.stream);
    GBRL_CUDA_CHECK(cudaEventRecord(c.events[1], c.stream));
    GBRL_CUDA_CHECK(cudaMemcpyAsync(predictions, c.predictions.data(),
                                    static_cast<std::size_t>(rows * n_outputs) * sizeof(float), cudaMemcpyDeviceToHost,
                                    c.stream));
    GBRL_CUDA_CHECK(cudaStreamSynchronize(c.stream));
    GBRL_CUDA_CHECK(cudaEventElapsedTime(&c.predict_kernel_ms, c.events[0], c.events[1]));
}

/// A cache's update: its observations and predictions stay on the device; only the predictions
/// come back.
template <class Forest>
void predict_cached_on_device(context_impl& c, const Forest& forest, backend_attachment& cache,
                              const feature_view& observations, index_t first, index_t last, float* predictions) {
    constexpr bool greedy = std::is_same_v<Forest, greedy_forest>;
    if (!begin_prediction(c, forest, observations, first, last)) return;
    const index_t n_outputs = forest.n_outputs();
    try {
        cached_batch& batch = attached_batch(cache, observations, predictions, n_outputs, c.stream);
        const device_rows rows{batch.numeric.data(), batch.codes.data(),  batch.rows,
                               batch.n_numeric,      batch.n_categorical, batch.predictions.data()};
        GBRL_CUDA_CHECK(cudaEventRecord(c.events[0], c.stream));
        predict_trees<greedy>(c.forest, rows, first, last, c.partials, c.stream);
        GBRL_CUDA_CHECK(cudaEventRecord(c.events[1], c.stream));
        GBRL_CUDA_CHECK(cudaMemcpyAsync(predictions, batch.predictions.data(),
                                        static_cast<std::size_t>(batch.rows * n_outputs) * sizeof(float),
                                        cudaMemcpyDeviceToHost, c.stream));
        GBRL_CUDA_CHECK(cudaStreamSynchronize(c.stream));
        // The predictions are the cache's now: nothing after the copy may throw (update would not
        // count the trees it holds).
        if (cudaEventElapsedTime(&c.predict_kernel_ms, c.events[0], c.events[1]) != cudaSuccess)
            c.predict_kernel_ms = 0;
    } catch (...) {
        cache.data.reset(); // the device copy may be part-way through the update: make it afresh next time
        throw;
    }
}

thread_local context* bound_context = nullptr;

} // namespace

context_impl::context_impl() {
    GBRL_CUDA_CHECK(cudaStreamCreateWithFlags(&stream, cudaStreamNonBlocking));
    for (cudaEvent_t& event : events) GBRL_CUDA_CHECK(cudaEventCreate(&event));
}
context_impl::~context_impl() {
    for (cudaEvent_t event : events)
        if (event != nullptr) cudaEventDestroy(event);
    if (stream != nullptr) cudaStreamDestroy(stream);
}

// A context allocates nothing on the device until first used, so ensembles of the cuda backend can
// be made (and loaded) on machines without a GPU; the first device call then throws cuda_error.
context::context() = default;
context::~context() = default;
context::context(const context&) {}
context& context::operator=(const context& other) {
    if (this != &other) impl_.reset();
    return *this;
}
context::context(context&&) noexcept = default;
context& context::operator=(context&&) noexcept = default;

void context::predict(const oblivious_forest& forest, const feature_view& features, index_t first, index_t last,
                      float* predictions) {
    predict_on_device(ensure_impl(impl_), forest, features, first, last, predictions);
}
void context::predict(const greedy_forest& forest, const feature_view& features, index_t first, index_t last,
                      float* predictions) {
    predict_on_device(ensure_impl(impl_), forest, features, first, last, predictions);
}

void context::predict_cached(const oblivious_forest& forest, backend_attachment& cache,
                             const feature_view& observations, index_t first, index_t last, float* predictions) {
    predict_cached_on_device(ensure_impl(impl_), forest, cache, observations, first, last, predictions);
}
void context::predict_cached(const greedy_forest& forest, backend_attachment& cache, const feature_view& observations,
                             index_t first, index_t last, float* predictions) {
    predict_cached_on_device(ensure_impl(impl_), forest, cache, observations, first, last, predictions);
}

std::size_t context::tree_bytes() const { return impl_ ? impl_->forest.bytes() : 0; }
index_t context::mirrored_trees() const { return impl_ ? impl_->forest.n_trees : 0; }
growth_timing context::last_growth_timing() const { return impl_ ? impl_->timing : growth_timing{}; }
double context::last_predict_kernel_ms() const { return impl_ ? impl_->predict_kernel_ms : 0.0; }

context& thread_context() {
    thread_local context instance;
    return instance;
}

context* exchange_bound_context(context* bound) noexcept {
    context* previous = bound_context;
    bound_context = bound;
    return previous;
}

void bound_build_histogram(const binned_matrix& binned, const row_matrix& split_gradients,
                           std::span<const std::int32_t> samples, histogram& out) {
    (bound_context != nullptr ? *bound_context : thread_context())
        .build_histogram(binned, split_gradients, samples, out);
}

bool device_available() noexcept {
    int count = 0;
    return cudaGetDeviceCount(&count) == cudaSuccess && count > 0;
}

std::string device_description() {
    int count = 0;
    const cudaError_t status = cudaGetDeviceCount(&count);
    if (status != cudaSuccess)
        return detail::concat("no usable CUDA device (cudaGetDeviceCount: ", cudaGetErrorName(status), ", ",
                              cudaGetErrorString(status), ")");
    if (count == 0) return "no CUDA device";
    int device = 0;
    cudaDeviceProp properties{};
    check(cudaGetDevice(&device), "cudaGetDevice");
    check(cudaGetDeviceProperties(&properties, device), "cudaGetDeviceProperties");
    return detail::concat(properties.name, " (compute capability ", properties.major, ".", properties.minor, ", ",
                          properties.multiProcessorCount, " multiprocessors, ",
                          properties.totalGlobalMem / (1024 * 1024), " MiB)");
}

} // namespace gbrl::cuda_detail
