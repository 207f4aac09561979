#pragma once
// The CUDA backend: declarations only. This header is host-only and compiles without a CUDA toolkit;
// the definitions are in the static library gbrl::cuda (cuda/*.cu), built when CMake finds nvcc.
// Using the backend without linking gbrl::cuda fails at build time with a message naming the
// target to link (the library adds the compile definition GBRL_HAS_CUDA_LIBRARY to its users).
//
// What runs on the device (see docs/cuda.md):
// - predict: the ensemble's trees are mirrored on the device in a compact layout (8 bytes per
//   condition, the leaf values, two 4-byte offsets per tree), grown geometrically and brought up to
//   date with the newly appended trees only; prediction is tiled over (sample block x tree block)
//   with the sums in registers.
// - growth of oblivious and greedy trees (quantile or uniform thresholds, l2 or cosine,
//   mean_gradient leaves, at most 16 outputs): the numeric binning, per-level histograms with the
//   sibling by subtraction, the split scans (prefix scans for numeric features, one-vs-rest for
//   categorical ones), the best-split reductions (one per level, or one per node), the partition
//   and the leaf values all run on the device, with one transfer back per tree. Categorical
//   candidates are chosen and binned on the host (they rank categories through a map per feature)
//   and only their bins go up.
// - prediction caches: a cache's observations and predictions are uploaded once, at its first use
//   on the device, and kept with it (backend_attachment); updates move only the new predictions
//   back, and steps on the cache's rows (the trainers' minibatches) only the row indices and the
//   gradients in (and, with categorical features, the rows' categorical bins).
// - other settings (more outputs, histograms over the device budget): the host learner, with every
//   histogram built on the device (the batch's bins are uploaded once per tree; each node's
//   histogram is one round trip).

#include "gbrl/backend/backend.hpp"
#include "gbrl/backend/cache_attachment.hpp"
#include "gbrl/core/error.hpp"
#include "gbrl/data/binned_matrix.hpp"
#include "gbrl/data/quantile.hpp"
#include "gbrl/data/uniform.hpp"
#include "gbrl/leaf/mean_gradient.hpp"
#include "gbrl/learners/greedy.hpp"
#include "gbrl/learners/oblivious.hpp"
#include "gbrl/learners/tree_learner.hpp"
#include "gbrl/learners/tree_settings.hpp"
#include "gbrl/split/cosine.hpp"
#include "gbrl/split/l2.hpp"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#if defined(GBRL_HAS_CUDA_LIBRARY)
#define GBRL_CUDA_LIBRARY_LINKED true
#else
#define GBRL_CUDA_LIBRARY_LINKED false
#endif

namespace gbrl {

/// A CUDA runtime call or kernel launch failed; the message names the call and CUDA's error.
class cuda_error : public error {
  public:
    using error::error;
};

namespace cuda_detail {

/// True only where gbrl::cuda is linked; dependent on T so that the check fires where a template
/// of the backend is used, not where this header is included.
template <class T> inline constexpr bool k_library_linked = GBRL_CUDA_LIBRARY_LINKED;
#undef GBRL_CUDA_LIBRARY_LINKED

#define GBRL_CUDA_LINK_MESSAGE                                                                                         \
    "gbrl's cuda backend is defined in the gbrl::cuda library: link it "                                               \
    "(target_link_libraries(<target> PRIVATE gbrl::cuda)); it exists where CMake found a CUDA compiler "               \
    "and GBRL_ENABLE_CUDA is ON"

enum class criterion_kind : int { l2, cosine };
enum class generator_kind : int { quantile, uniform };

/// Everything the device needs to grow one tree from a batch.
struct growth_request {
    /// The observations: a batch in host memory (rows x n_numeric, row stride numeric_stride), or,
    /// where from_cache is set, rows of a prediction cache's observations, which stay on the device.
    const float* numeric = nullptr;
    index_t numeric_stride = 0;
    const cache_rows* from_cache = nullptr;
    index_t rows = 0;
    index_t n_numeric = 0;
    const float* split_gradients = nullptr; ///< rows x n_outputs, row-major (the criterion's G')
    const float* raw_gradients = nullptr;   ///< rows x n_outputs, row stride raw_stride (G)
    index_t raw_stride = 0;
    index_t n_outputs = 0;
    criterion_kind criterion = criterion_kind::cosine;
    generator_kind generator = generator_kind::quantile;
    int n_bins = 256;
    int max_depth = 4;
    index_t min_data_in_leaf = 0;
    /// Categorical features (after the numeric ones in the feature index space), binned on the
    /// host as bin_categorical bins them: their bins (n_categorical x rows, feature-major) and each
    /// feature's candidate codes (bin b >= 1 is categories[c][b - 1]).
    index_t n_categorical = 0;
    const std::uint16_t* categorical_bins = nullptr;
    const std::vector<std::vector<std::int32_t>>* categories = nullptr;
    const double* feature_weights = nullptr; ///< n_numeric + n_categorical weights
};

/// Time the device spent on the last grown tree, from device events (milliseconds).
struct growth_timing {
    double upload_ms = 0;   ///< copying the observations (a cache's: the rows' indices) to the device
    double binning_ms = 0;  ///< thresholds and bins
    double growth_ms = 0;   ///< the gradients' copy, histograms, scans, partitions, leaves
    double download_ms = 0; ///< the tree back to the host
};

struct context_impl;

/// Device memory of one ensemble (its mirrored trees, growth scratch, staging), owned through a
/// pointer to a type the library defines. Copies start empty: they mirror their trees afresh.
class context {
  public:
    context();
    ~context();
    context(const context&);
    context& operator=(const context&);
    context(context&&) noexcept;
    context& operator=(context&&) noexcept;

    /// predictions (rows x n_outputs, row-major, host) += trees [first, last), on the device. Trees
    /// of the forest not yet on the device are appended to the mirror first.
    void predict(const oblivious_forest& forest, const feature_view& features, index_t first, index_t last,
                 float* predictions);
    void predict(const greedy_forest& forest, const feature_view& features, index_t first, index_t last,
                 float* predictions);

    /// The same for a prediction cache's observations, kept on the device with the cache (uploaded,
    /// with its predictions, where the attachment is still empty).
    void predict_cached(const oblivious_forest& forest, backend_attachment& cache, const feature_view& observations,
                        index_t first, index_t last, float* predictions);
    void predict_cached(const greedy_forest& forest, backend_attachment& cache, const feature_view& observations,
                        index_t first, index_t last, float* predictions);

    /// One tree grown on the device (leaves: the mean raw gradient, unscaled).
    oblivious_tree grow_oblivious(const growth_request& request);
    greedy_tree grow_greedy(const growth_request& request);

    /// The numeric half of binning (thresholds and bins) computed on the device and copied back, for
    /// tests: it equals bin_numeric<Generator> of the same features.
    binned_matrix bin_numeric(const feature_view& features, generator_kind generator, int n_bins);

    /// Makes binned and split_gradients the batch that build_histogram reads from device memory
    /// (uploaded once here) until unbind().
    void bind_batch(const binned_matrix& binned, const row_matrix& split_gradients);
    void unbind_batch();
    /// out = histogram of the samples, built on the device (from the bound batch where binned is
    /// it, else from a fresh upload).
    void build_histogram(const binned_matrix& binned, const row_matrix& split_gradients,
                         std::span<const std::int32_t> samples, histogram& out);

    /// Bytes of device memory held for mirrored trees, and trees mirrored.
    [[nodiscard]] std::size_t tree_bytes() const;
    [[nodiscard]] index_t mirrored_trees() const;
    [[nodiscard]] growth_timing last_growth_timing() const;
    /// Device time of the last predict's kernels, without the transfers (milliseconds).
    [[nodiscard]] double last_predict_kernel_ms() const;

  private:
    std::unique_ptr<context_impl> impl_;
};

/// The context used by the backend's stateless entry points (one per thread).
context& thread_context();
/// The context whose bound batch the host learner's histograms read on this thread (set by
/// cuda::grow for the duration of one tree); returns the previous one.
context* exchange_bound_context(context* bound) noexcept;
/// Histogram through the bound context (or the thread's context where none is bound).
void bound_build_histogram(const binned_matrix& binned, const row_matrix& split_gradients,
                           std::span<const std::int32_t> samples, histogram& out);

/// Whether the histograms of a tree of these settings fit the device growth's memory budget (for
/// categorical features, at the most candidates the settings let one feature keep).
bool growth_fits_device(index_t n_numeric, index_t n_categorical, index_t n_outputs, const tree_settings& settings);

/// Whether a CUDA device can be used, and a line naming it (or saying why none can).
bool device_available() noexcept;
std::string device_description();

template <class Criterion>
constexpr bool device_criterion = std::is_same_v<Criterion, l2> || std::is_same_v<Criterion, cosine>;
template <class Criterion> constexpr criterion_kind kind_of_criterion() {
    return std::is_same_v<Criterion, l2> ? criterion_kind::l2 : criterion_kind::cosine;
}
template <class Generator>
constexpr bool device_generator = std::is_same_v<Generator, quantile> || std::is_same_v<Generator, uniform>;

} // namespace cuda_detail

/// Models backend: histograms and predictions on a CUDA device, through gbrl::cuda. An ensemble
/// with this backend keeps a state<forest_type> (its device mirror) and grows its trees wholly on
/// the device where the settings allow (see the top of this header).
struct cuda {
    static constexpr std::string_view name = "cuda";

    /// Per-ensemble device state: the mirror of its trees and growth scratch. Thread-safe.
    template <class Forest> class state {
        static_assert(cuda_detail::k_library_linked<Forest>, GBRL_CUDA_LINK_MESSAGE);

      public:
        state() = default;
        state(const state&) : state() {}
        state& operator=(const state&) {
            std::scoped_lock lock(mutex_);
            context_ = cuda_detail::context();
            return *this;
        }
        state(state&&) noexcept : state() {}
        state& operator=(state&& other) noexcept { return *this = static_cast<const state&>(other); }

        template <class F> decltype(auto) with(F&& f) {
            std::scoped_lock lock(mutex_);
            return f(context_);
        }

      private:
        std::mutex mutex_;
        cuda_detail::context context_;
    };

    // --- the backend concept: stateless entry points (the thread's context) ---

    template <class Binned>
    requires std::same_as<Binned, binned_matrix>
    static void build_histogram(const Binned& binned, const row_matrix& split_gradients,
                                std::span<const std::int32_t> samples, histogram& out, int /*n_threads*/) {
        static_assert(cuda_detail::k_library_linked<Binned>, GBRL_CUDA_LINK_MESSAGE);
        cuda_detail::thread_context().build_histogram(binned, split_gradients, samples, out);
    }

    /// Stateless: mirrors trees [first, last) on this thread's context, then predicts. Ensembles use
    /// the stateful overload below, which keeps their trees on the device.
    template <class Forest>
    static void predict(const Forest& forest, const feature_view& features, index_t first, index_t last,
                        float* predictions, int /*n_threads*/) {
        static_assert(cuda_detail::k_library_linked<Forest>, GBRL_CUDA_LINK_MESSAGE);
        cuda_detail::context scratch;
        scratch.predict(forest, features, first, last, predictions);
    }

    // --- the device seam of ensemble (backend.hpp: stateful backends) ---

    template <class Forest>
    static void predict(state<Forest>& device, const Forest& forest, const feature_view& features, index_t first,
                        index_t last, float* predictions, int /*n_threads*/) {
        device.with([&](cuda_detail::context& c) { c.predict(forest, features, first, last, predictions); });
    }
    /// A prediction cache's update: its observations stay on the device between calls.
    template <class Forest>
    static void predict_cached(state<Forest>& device, const Forest& forest, backend_attachment& cache,
                               const feature_view& observations, index_t first, index_t last, float* predictions,
                               int /*n_threads*/) {
        device.with(
            [&](cuda_detail::context& c) { c.predict_cached(forest, cache, observations, first, last, predictions); });
    }

    /// Grows a tree with the host learner, its histograms built on the device from bins uploaded once.
    template <class Learner, class Leaf, class Forest>
    static typename Learner::tree_type grow(state<Forest>& device, const growth_input& input) {
        return device.with([&](cuda_detail::context& c) {
            struct unbind {
                cuda_detail::context& c;
                cuda_detail::context* previous;
                ~unbind() {
                    c.unbind_batch();
                    cuda_detail::exchange_bound_context(previous);
                }
            } guard{c, cuda_detail::exchange_bound_context(&c)};
            c.bind_batch(input.binned, input.split_gradients);
            return Learner::template grow<cuda_bound, Leaf>(input);
        });
    }

    /// Whether a step of this ensemble type on these features grows its tree wholly on the device.
    template <class Learner, class Generator, class Leaf>
    static bool grows_on_device(const feature_view& features, const tree_settings& settings, index_t n_outputs) {
        if constexpr (cuda_detail::device_criterion<typename Learner::criterion> &&
                      cuda_detail::device_generator<Generator> && std::is_same_v<Leaf, mean_gradient>)
            return features.n_numeric() + features.n_categorical() > 0 &&
                   cuda_detail::growth_fits_device(features.n_numeric(), features.n_categorical(), n_outputs, settings);
        else
            return false;
    }

    /// The whole tree on the device (only where grows_on_device): leaves unscaled, like a learner's.
    /// Observations: a feature_view of a host batch, or cache_rows (rows of a cache, on the device).
    template <class Learner, class Generator, class Leaf, class Forest, class Observations>
    static typename Learner::tree_type grow_on_device(state<Forest>& device, const Observations& observations,
                                                      const row_matrix& split_gradients, const matrix_cref& gradients,
                                                      const tree_settings& settings,
                                                      std::span<const double> feature_weights) {
        cuda_detail::growth_request request;
        if constexpr (std::is_same_v<Observations, cache_rows>) {
            request.from_cache = &observations;
            request.rows = static_cast<index_t>(observations.rows.size());
            request.n_numeric = observations.observations.n_numeric();
        } else {
            request.numeric = observations.numeric_row(0);
            request.numeric_stride =
                observations.rows() > 1 ? observations.numeric_row(1) - observations.numeric_row(0) : 0;
            request.rows = observations.rows();
            request.n_numeric = observations.n_numeric();
        }
        // Categorical candidates are ranked by the split gradients through a map per feature: they
        // are chosen and binned on the host, as the CPU bins them, and only their bins go up.
        binned_matrix categorical;
        code_matrix gathered_codes;
        if constexpr (std::is_same_v<Observations, cache_rows>) {
            const index_t n_categorical = observations.observations.n_categorical();
            if (n_categorical > 0) {
                gathered_codes.resize(request.rows, n_categorical);
                for (index_t k = 0; k < request.rows; ++k)
                    for (index_t c = 0; c < n_categorical; ++c)
                        gathered_codes(k, c) =
                            observations.observations.code(observations.rows[static_cast<std::size_t>(k)], c);
                bin_categorical_on_host(
                    feature_view(nullptr, 0, gathered_codes.data(), n_categorical, request.rows, 0, n_categorical),
                    split_gradients, settings, categorical, request);
            }
        } else if (observations.n_categorical() > 0) {
            bin_categorical_on_host(observations, split_gradients, settings, categorical, request);
        }
        request.split_gradients = split_gradients.data();
        request.raw_gradients = gradients.data();
        request.raw_stride = gradients.outerStride();
        request.n_outputs = gradients.cols();
        request.criterion = cuda_detail::kind_of_criterion<typename Learner::criterion>();
        request.generator = std::is_same_v<Generator, uniform> ? cuda_detail::generator_kind::uniform
                                                               : cuda_detail::generator_kind::quantile;
        request.n_bins = settings.n_bins;
        request.max_depth = settings.max_depth;
        request.min_data_in_leaf = settings.min_data_in_leaf;
        request.feature_weights = feature_weights.data();
        try {
            return device.with([&](cuda_detail::context& c) {
                if constexpr (std::is_same_v<typename Learner::tree_type, oblivious_tree>)
                    return c.grow_oblivious(request);
                else
                    return c.grow_greedy(request);
            });
        } catch (...) {
            // A cache's device copy made by this step may not have finished its upload.
            if constexpr (std::is_same_v<Observations, cache_rows>) observations.attachment.data.reset();
            throw;
        }
    }

  private:
    /// The categorical half of a device step's binning, on the host (bin_categorical of the batch's
    /// codes): its bins and candidates go into the request, which points into binned.
    static void bin_categorical_on_host(const feature_view& codes, const row_matrix& split_gradients,
                                        const tree_settings& settings, binned_matrix& binned,
                                        cuda_detail::growth_request& request) {
        binned.rows = codes.rows();
        binned.n_categorical = codes.n_categorical();
        binned.bins.resize(static_cast<std::size_t>(binned.rows * binned.n_categorical));
        bin_categorical(binned, codes, split_gradients.data(), split_gradients.cols(),
                        settings.categorical_candidates(binned.n_categorical));
        request.n_categorical = binned.n_categorical;
        request.categorical_bins = binned.bins.data();
        request.categories = &binned.categories;
    }

    /// The backend the host learner grows with inside grow(): histograms from the bound batch.
    struct cuda_bound {
        static constexpr std::string_view name = "cuda";
        static void build_histogram(const binned_matrix& binned, const row_matrix& split_gradients,
                                    std::span<const std::int32_t> samples, histogram& out, int /*n_threads*/) {
            cuda_detail::bound_build_histogram(binned, split_gradients, samples, out);
        }
        /// Never called by a learner; present because the learner's backend parameter asks for it.
        template <class Forest>
        static void predict(const Forest& forest, const feature_view& features, index_t first, index_t last,
                            float* predictions, int n_threads) {
            cuda::predict(forest, features, first, last, predictions, n_threads);
        }
    };
};

static_assert(backend<cuda>);

} // namespace gbrl

#undef GBRL_CUDA_LINK_MESSAGE
