#pragma once
// The categorical hot paths of the paper's MiniGrid domain, on synthetic data of
// its shape: 51 categorical features (49 view cells, whose codes are skewed so that "wall" and
// "empty" dominate, each cell with 5 to 20 categories; the direction, 4; the mission, 12), no
// numeric feature. PPO's shapes: a rollout of 4096 rows (16 environments x 256 steps), one
// oblivious cosine tree of depth 4 per minibatch of 512 rows, n_bins 250, and the reference's
// categorical candidate limit (tree_settings::max_categorical_candidates 0, which is
// n_categorical * n_bins = 12,750, more than the pairs present, so every pair seen is a candidate).
// Where a case has a numeric counterpart (51 standard normal numeric features, same rows, outputs
// and trees) it is timed round-robin with it, so the categorical cost shows as a ratio in one
// process.
//
//   categorical/fit/step/...           ensemble::step(X, codes, G) on 512 rows, D 1, 3, 7, 8
//   categorical/fit/numeric_step/...   the same on 512 rows of 51 numeric features
//   categorical/fit/part/<part>/...    what a D 8 step is made of, each part timed alone on the same batch:
//       checks          feature_view::validate, the gradients' finiteness check, cosine::prepare
//       candidates      detail::categorical_candidates (the std::map per feature)
//       binning         bin_numeric (no numeric column) and bin_categorical (candidates included)
//       histogram_root  cpu::build_histogram of the root (512 samples, 51 features)
//       scan_root       add_node_to_level<cosine> of the root and best_level_split (one level of one node)
//       grow            oblivious<cosine>::grow on the batch's bins (histograms, scans, partitions, leaves)
//   categorical/fit/what_if/flat_binning/...  not the library: the binning part with flat arrays indexed by
//                                      (feature, code) instead of std::map and binary search (checked to
//                                      give the library's candidates and bins), the gain of that change
//   categorical/fit/phases/...         a copy of oblivious::grow with a clock around each phase (the
//                                      copy is checked to grow the library's tree)
//   categorical/fit_cache/...          ensemble::step(cache, rows, G) on 512 rows of a 4096-row cache
//                                      (the trainer's path), against a step on the same rows gathered before
//   categorical/predict/...            ensemble::predict over K = 1k, 10k, 40k trees on N = 16 and 4096 rows,
//                                      categorical and numeric forests, D 3 and 8
//   categorical/predict_scalar/...     detail::predict_scalar on the same forests (the non-AVX-512 walk)
//   categorical/cache_update/...       ensemble::update(cache) after one new tree, 4096 rows
//
// The phase functions are [[gnu::noinline]], so that `valgrind --tool=callgrind` (run with --quick,
// one call each) counts their instructions separately: docs/benchmarks.md gives the command.
//
// The predict forests are random depth-4 trees (feature uniform over the 51, category uniform over
// the feature's codes, threshold standard normal, leaves uniform in [-0.01, 0.01]) appended to the
// forest directly, so that 40,000 trees take no training: the vectorised walk's work depends on the
// trees' depth, outputs and count, not on which conditions they hold.

#include "harness.hpp"
#include "session.hpp"
#include "synthetic_data.hpp"

#include <gbrl/gbrl.hpp>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace gbrl::bench {

inline constexpr index_t k_minigrid_features = 51; ///< 49 view cells, direction, mission
inline constexpr index_t k_minigrid_cells = 49;
inline constexpr index_t k_minigrid_rollout = 4096; ///< 16 environments x 256 steps
inline constexpr index_t k_minigrid_minibatch = 512;
inline constexpr index_t k_minigrid_step_rows = 16; ///< one environment step of 16 environments
inline constexpr int k_minigrid_bins = 250;
inline constexpr int k_minigrid_depth = 4;
inline constexpr std::uint64_t k_minigrid_seed = 20261221;

/// A MiniGrid-shaped rollout: codes (4096 x 51) with each column's number of categories, and 51
/// standard normal numeric columns of the same rows for the numeric counterparts.
struct minigrid_data {
    std::vector<std::int32_t> cardinality;
    code_matrix codes;
    row_matrix numeric;
    row_matrix no_numeric; ///< 4096 x 0: the numeric half of a categorical batch
};

/// Categories per column: a view cell 5 to 20 (uniform), the direction 4, the mission 12.
inline std::vector<std::int32_t> minigrid_cardinalities(rng& random) {
    std::vector<std::int32_t> cardinality(static_cast<std::size_t>(k_minigrid_features));
    for (index_t c = 0; c < k_minigrid_cells; ++c)
        cardinality[static_cast<std::size_t>(c)] = 5 + static_cast<std::int32_t>(random.below(16));
    cardinality[static_cast<std::size_t>(k_minigrid_cells)] = 4;
    cardinality[static_cast<std::size_t>(k_minigrid_cells + 1)] = 12;
    return cardinality;
}

/// A view cell is "wall" (code 0) with probability 0.55, "empty" (1) with 0.30, otherwise code 2 + k
/// with k geometric (ratio 0.75, cut at the cell's last code); direction and mission are uniform.
inline code_matrix minigrid_codes(index_t rows, const std::vector<std::int32_t>& cardinality, rng& random) {
    code_matrix codes(rows, k_minigrid_features);
    for (index_t i = 0; i < rows; ++i)
        for (index_t c = 0; c < k_minigrid_features; ++c) {
            const std::int32_t n = cardinality[static_cast<std::size_t>(c)];
            std::int32_t code = 0;
            if (c >= k_minigrid_cells) {
                code = static_cast<std::int32_t>(random.below(static_cast<std::uint64_t>(n)));
            } else if (const double u = random.uniform(); u < 0.55) {
                code = 0;
            } else if (u < 0.85) {
                code = 1;
            } else {
                code = 2;
                while (code + 1 < n && random.uniform() < 0.75) ++code;
            }
            codes(i, c) = code;
        }
    return codes;
}

inline minigrid_data make_minigrid_data() {
    rng random(k_minigrid_seed);
    minigrid_data data;
    data.cardinality = minigrid_cardinalities(random);
    data.codes = minigrid_codes(k_minigrid_rollout, data.cardinality, random);
    data.numeric = gaussian_matrix(k_minigrid_rollout, k_minigrid_features, random);
    data.no_numeric = row_matrix(k_minigrid_rollout, 0);
    return data;
}

/// Distinct (feature, code) pairs in rows [0, rows): the categorical candidates of such a batch.
inline index_t distinct_pairs(const code_matrix& codes, index_t rows) {
    index_t pairs = 0;
    for (index_t c = 0; c < codes.cols(); ++c) {
        std::vector<std::int32_t> column(static_cast<std::size_t>(rows));
        for (index_t i = 0; i < rows; ++i) column[static_cast<std::size_t>(i)] = codes(i, c);
        std::sort(column.begin(), column.end());
        pairs += std::unique(column.begin(), column.end()) - column.begin();
    }
    return pairs;
}

using minigrid_model = ensemble<oblivious<cosine>>;

inline ensemble_settings minigrid_settings(int outputs, bool categorical, int threads) {
    ensemble_settings settings;
    settings.n_outputs = outputs;
    settings.n_numeric = categorical ? 0 : static_cast<int>(k_minigrid_features);
    settings.n_categorical = categorical ? static_cast<int>(k_minigrid_features) : 0;
    settings.tree.max_depth = k_minigrid_depth;
    settings.tree.n_bins = k_minigrid_bins;
    settings.tree.max_categorical_candidates = 0; // the reference's: n_categorical * n_bins
    settings.n_threads = threads;
    return settings;
}

/// A fresh ensemble whose dictionary knows every code of the data (as when strings are encoded up front).
inline std::shared_ptr<minigrid_model> make_minigrid_model(const minigrid_data& data, int outputs, bool categorical,
                                                           int threads) {
    auto model = std::make_shared<minigrid_model>(minigrid_settings(outputs, categorical, threads));
    if (categorical)
        for (index_t c = 0; c < k_minigrid_features; ++c)
            for (std::int32_t k = 0; k < data.cardinality[static_cast<std::size_t>(c)]; ++k)
                (void)model->categories().encode(static_cast<int>(c), std::to_string(k), unseen_category::add);
    return model;
}

/// A row_matrix or code_matrix of the given rows of another.
template <class Matrix> Matrix gather_rows(const Matrix& from, std::span<const std::int32_t> rows) {
    Matrix out(static_cast<index_t>(rows.size()), from.cols());
    for (std::size_t k = 0; k < rows.size(); ++k) out.row(static_cast<index_t>(k)) = from.row(rows[k]);
    return out;
}

// The phases of a step, one function each, so that callgrind counts them apart.
namespace categorical_phase {

[[gnu::noinline]] inline void checks(const feature_view& view, const std::int32_t* sizes, const row_matrix& gradients,
                                     row_matrix& split_gradients) {
    view.validate(view.n_numeric(), view.n_categorical(), sizes, false, "step");
    detail::require_finite_matrix(gradients, view.rows(), gradients.cols(), "gradients");
    cosine::prepare(gradients, split_gradients);
}

[[gnu::noinline]] inline index_t candidates(const feature_view& view, const row_matrix& split_gradients,
                                            index_t max_candidates) {
    const auto kept =
        detail::categorical_candidates(view, split_gradients.data(), split_gradients.cols(), max_candidates);
    index_t n = 0;
    for (const auto& codes : kept) n += static_cast<index_t>(codes.size());
    return n;
}

[[gnu::noinline]] inline void binning(const feature_view& view, const row_matrix& split_gradients,
                                      index_t max_candidates, binned_matrix& out) {
    out = bin_numeric<quantile>(view, k_minigrid_bins, 1);
    bin_categorical(out, view, split_gradients.data(), split_gradients.cols(), max_candidates);
}

[[gnu::noinline]] inline void histogram_root(const binned_matrix& binned, const row_matrix& split_gradients,
                                             std::span<const std::int32_t> samples, histogram& out, int threads) {
    cpu::build_histogram(binned, split_gradients, samples, out, threads);
}

[[gnu::noinline]] inline split_choice scan_root(const histogram& root, const binned_matrix& binned,
                                                const split_constraints& constraints, std::vector<double>& level_score,
                                                std::vector<unsigned char>& invalid, std::vector<unsigned char>& useful,
                                                int threads) {
    std::fill(level_score.begin(), level_score.end(), 0.0);
    std::fill(invalid.begin(), invalid.end(), 0);
    std::fill(useful.begin(), useful.end(), 0);
    add_node_to_level<cosine>(root, binned, constraints, level_score, invalid, useful, threads);
    return best_level_split(binned, level_score, invalid, useful);
}

[[gnu::noinline]] inline oblivious_tree grow(const growth_input& input) {
    return oblivious<cosine>::grow<cpu, mean_gradient>(input);
}

[[gnu::noinline]] inline index_t step(minigrid_model& model, const row_matrix& no_numeric, const code_matrix& codes,
                                      const row_matrix& gradients) {
    return model.step(no_numeric, codes, gradients);
}

[[gnu::noinline]] inline index_t numeric_step(minigrid_model& model, const row_matrix& numeric,
                                              const row_matrix& gradients) {
    return model.step(numeric, gradients);
}

[[gnu::noinline]] inline index_t step_cache_rows(minigrid_model& model, const prediction_cache& cache,
                                                 std::span<const std::int32_t> rows, const row_matrix& gradients) {
    return model.step(cache, rows, gradients);
}

[[gnu::noinline]] inline float predict(const minigrid_model& model, const feature_view& view, index_t trees) {
    return model.predict(view, tree_range{0, trees})(0, 0);
}

[[gnu::noinline]] inline float predict_scalar(const minigrid_model& model, const feature_view& view, index_t trees,
                                              std::vector<float>& out) {
    std::fill(out.begin(), out.end(), 0.0f);
    detail::predict_scalar(model.forest(), view, 0, trees, out.data(), model.settings().n_threads);
    return out[0];
}

[[gnu::noinline]] inline void cache_update(const minigrid_model& model, prediction_cache& cache) {
    model.update(cache);
}

} // namespace categorical_phase

namespace what_if {

/// Not the library's: bin_categorical with flat arrays indexed by (feature, code) in place of the
/// per-feature std::map of detail::categorical_candidates and the binary search of each code among
/// the candidates, rows read in order. Valid where every pair present is kept (no ranking), as in
/// the MiniGrid shapes; run_categorical_fit_cases checks that it gives the library's bins. The sums
/// are those the library makes, in the same order; only candidate lists and bins are compared.
struct flat_scratch {
    std::vector<double> norms;
    std::vector<std::int32_t> largest;
    std::vector<std::int32_t> offset;
    std::vector<index_t> counts;
    std::vector<double> sums;
    std::vector<std::uint16_t> bin_of;
};

[[gnu::noinline]] inline void flat_bin_categorical(binned_matrix& binned, const feature_view& features,
                                                   const float* split_gradients, index_t n_outputs,
                                                   flat_scratch& scratch) {
    const index_t rows = features.rows();
    const index_t n_categorical = features.n_categorical();
    scratch.norms.resize(static_cast<std::size_t>(rows));
    for (index_t i = 0; i < rows; ++i) {
        double squared_norm = 0;
        for (index_t d = 0; d < n_outputs; ++d) {
            const double g = split_gradients[i * n_outputs + d];
            squared_norm += g * g;
        }
        scratch.norms[static_cast<std::size_t>(i)] = squared_norm;
    }
    scratch.largest.assign(static_cast<std::size_t>(n_categorical), 0);
    for (index_t i = 0; i < rows; ++i) {
        const std::int32_t* codes = features.code_row(i);
        for (index_t c = 0; c < n_categorical; ++c)
            scratch.largest[static_cast<std::size_t>(c)] =
                std::max(scratch.largest[static_cast<std::size_t>(c)], codes[c]);
    }
    scratch.offset.assign(static_cast<std::size_t>(n_categorical + 1), 0);
    for (index_t c = 0; c < n_categorical; ++c)
        scratch.offset[static_cast<std::size_t>(c + 1)] =
            scratch.offset[static_cast<std::size_t>(c)] + scratch.largest[static_cast<std::size_t>(c)] + 1;
    const auto cells = static_cast<std::size_t>(scratch.offset.back());
    scratch.counts.assign(cells, 0);
    scratch.sums.assign(cells, 0.0);
    for (index_t i = 0; i < rows; ++i) {
        const std::int32_t* codes = features.code_row(i);
        for (index_t c = 0; c < n_categorical; ++c) {
            const auto k = static_cast<std::size_t>(scratch.offset[static_cast<std::size_t>(c)] + codes[c]);
            scratch.sums[k] += scratch.norms[static_cast<std::size_t>(i)];
            scratch.counts[k] += 1;
        }
    }
    scratch.bin_of.assign(cells, 0);
    binned.categories.assign(static_cast<std::size_t>(n_categorical), {});
    for (index_t c = 0; c < n_categorical; ++c) {
        auto& kept = binned.categories[static_cast<std::size_t>(c)];
        const std::int32_t first = scratch.offset[static_cast<std::size_t>(c)];
        for (std::int32_t code = 0; code <= scratch.largest[static_cast<std::size_t>(c)]; ++code)
            if (scratch.counts[static_cast<std::size_t>(first + code)] > 0) {
                kept.push_back(code);
                scratch.bin_of[static_cast<std::size_t>(first + code)] = static_cast<std::uint16_t>(kept.size());
            }
    }
    for (index_t i = 0; i < rows; ++i) {
        const std::int32_t* codes = features.code_row(i);
        for (index_t c = 0; c < n_categorical; ++c)
            binned.bins[static_cast<std::size_t>((binned.n_numeric + c) * rows + i)] =
                scratch.bin_of[static_cast<std::size_t>(scratch.offset[static_cast<std::size_t>(c)] + codes[c])];
    }
    detail::set_bin_offsets(binned);
}

} // namespace what_if

/// Seconds spent in each phase of one oblivious growth (timed_oblivious_grow).
struct grow_phases {
    double histograms = 0;  ///< Backend::build_histogram of the smaller children and the root
    double subtraction = 0; ///< the larger children's histograms, parent minus smaller sibling
    double scan = 0;        ///< add_node_to_level over every non-empty node of every level
    double choose = 0;      ///< clearing the level's scores and best_level_split
    double partition = 0;   ///< node_partition::split of every node
    double leaves = 0;      ///< mean_gradient::leaf_values of every leaf
    double total = 0;
    int scanned_nodes = 0;
    int built_histograms = 0;
    index_t histogram_samples = 0;      ///< samples the histogram builds passed over
    index_t categorical_candidates = 0; ///< (node, candidate) pairs the scans scored
    index_t nonempty_candidates = 0;    ///< ... of which the candidate's bin holds samples of the node
};

/// oblivious<cosine>::grow<cpu, mean_gradient> (learners/oblivious.hpp), the same operations in the
/// same order, with a clock read around each phase.
inline oblivious_tree timed_oblivious_grow(const growth_input& input, grow_phases& t) {
    using clock = std::chrono::steady_clock;
    const auto since = [](clock::time_point start) {
        return std::chrono::duration<double>(clock::now() - start).count();
    };
    const auto start = clock::now();
    const binned_matrix& binned = input.binned;
    const index_t n_outputs = input.raw_gradients.cols();
    const auto total_bins = static_cast<std::size_t>(binned.total_bins());
    detail::node_partition partition(binned.rows);
    struct level_node {
        detail::sample_range range;
        pooled_histogram hist;
    };
    std::vector<level_node> level(1);
    level[0].range = {0, binned.rows};
    auto mark = clock::now();
    level[0].hist = pooled_histogram(binned.total_bins(), n_outputs);
    cpu::build_histogram(binned, input.split_gradients, partition.samples(level[0].range), *level[0].hist,
                         input.n_threads);
    t.histograms += since(mark);
    ++t.built_histograms;
    t.histogram_samples += binned.rows;
    double uncounted = 0; // seconds of the counting below, which the library does not do
    oblivious_tree tree;
    std::vector<double> level_score(total_bins);
    std::vector<unsigned char> invalid(total_bins);
    std::vector<unsigned char> useful(total_bins);
    for (int depth = 0; depth < input.max_depth; ++depth) {
        mark = clock::now();
        std::fill(level_score.begin(), level_score.end(), 0.0);
        std::fill(invalid.begin(), invalid.end(), 0);
        std::fill(useful.begin(), useful.end(), 0);
        t.choose += since(mark);
        mark = clock::now();
        for (const level_node& node : level)
            if (node.range.size() > 0) {
                add_node_to_level<cosine>(*node.hist, binned, input.constraints, level_score, invalid, useful,
                                          input.n_threads);
                ++t.scanned_nodes;
            }
        t.scan += since(mark);
        mark = clock::now();
        for (const level_node& node : level)
            if (node.range.size() > 0)
                for (index_t f = binned.n_numeric; f < binned.n_features(); ++f)
                    for (index_t b = binned.bin_offset[f] + 1; b < binned.bin_offset[f + 1]; ++b) {
                        ++t.categorical_candidates;
                        t.nonempty_candidates += node.hist->row(b)[0] > 0 ? 1 : 0;
                    }
        uncounted += since(mark);
        mark = clock::now();
        const split_choice choice = best_level_split(binned, level_score, invalid, useful);
        t.choose += since(mark);
        if (!choice.found()) break;
        tree.levels.push_back(condition_of(choice, binned));
        const bool last_level = depth + 1 == input.max_depth;
        std::vector<level_node> next(level.size() * 2);
        for (std::size_t k = 0; k < level.size(); ++k) {
            level_node& node = level[k];
            mark = clock::now();
            const index_t middle = partition.split(node.range, choice, binned);
            t.partition += since(mark);
            level_node& left = next[2 * k];
            level_node& right = next[2 * k + 1];
            left.range = {node.range.begin, middle};
            right.range = {middle, node.range.end};
            if (last_level || node.range.size() == 0) continue;
            level_node& smaller = left.range.size() <= right.range.size() ? left : right;
            level_node& larger = &smaller == &left ? right : left;
            if (smaller.range.size() > 0) {
                mark = clock::now();
                smaller.hist = pooled_histogram(binned.total_bins(), n_outputs);
                cpu::build_histogram(binned, input.split_gradients, partition.samples(smaller.range), *smaller.hist,
                                     input.n_threads);
                t.histograms += since(mark);
                ++t.built_histograms;
                t.histogram_samples += smaller.range.size();
                mark = clock::now();
                larger.hist = std::move(node.hist);
                larger.hist->assign_difference(*larger.hist, *smaller.hist);
                t.subtraction += since(mark);
            } else {
                larger.hist = std::move(node.hist);
            }
        }
        level = std::move(next);
    }
    mark = clock::now();
    tree.leaf_values.resize(level.size() * static_cast<std::size_t>(n_outputs));
    for (std::size_t k = 0; k < level.size(); ++k)
        mean_gradient::leaf_values(input.raw_gradients, partition.samples(level[k].range),
                                   tree.leaf_values.data() + k * static_cast<std::size_t>(n_outputs));
    t.leaves += since(mark);
    t.total += since(start) - uncounted;
    return tree;
}

/// "name  ratio x baseline" for the lines the cases print.
inline std::string ratio_text(double ratio, const char* of) {
    char text[96];
    std::snprintf(text, sizeof text, "  %.3f x %s", ratio, of);
    return text;
}

// ---------------------------------------------------------------------------------------------
// 1. A fit step on 512 rows, its parts, and its numeric counterpart.

inline void run_categorical_fit_cases(session& s, const minigrid_data& data, int threads) {
    const std::string tail = "/N" + std::to_string(k_minigrid_minibatch) + "/C51";
    const std::string t_tail = "/t" + std::to_string(threads);
    const std::vector<int> outputs_list = {1, 3, 7, 8};
    const std::vector<std::string> parts = {"checks", "candidates", "binning", "histogram_root", "scan_root", "grow"};
    constexpr int k_part_outputs = 8;
    const auto step_name = [&](int d) { return "categorical/fit/step" + tail + "/D" + std::to_string(d) + t_tail; };
    const auto numeric_name = [&](int d) {
        return "categorical/fit/numeric_step/N" + std::to_string(k_minigrid_minibatch) + "/F51/D" + std::to_string(d) +
               t_tail;
    };
    const auto part_name = [&](const std::string& part) {
        return "categorical/fit/part/" + part + tail + "/D" + std::to_string(k_part_outputs) + t_tail;
    };
    const std::string phases_name = "categorical/fit/phases" + tail + "/D8" + t_tail;

    struct named_case {
        std::string name;
        std::string kind;
        int outputs;
        timed_case call;
    };
    std::vector<named_case> cases;
    for (const int d : outputs_list) {
        if (s.selected(step_name(d))) cases.push_back({step_name(d), "step", d, {}});
        if (s.selected(numeric_name(d))) cases.push_back({numeric_name(d), "numeric_step", d, {}});
    }
    for (const std::string& part_kind : parts)
        if (s.selected(part_name(part_kind)))
            cases.push_back({part_name(part_kind), "part/" + part_kind, k_part_outputs, {}});
    const std::string flat_name = "categorical/fit/what_if/flat_binning" + tail + "/D8" + t_tail;
    if (s.selected(flat_name)) cases.push_back({flat_name, "what_if/flat_binning", k_part_outputs, {}});
    const bool with_phases = s.selected(phases_name);
    if (cases.empty() && !with_phases) return;
    if (s.listing()) {
        for (const auto& c : cases) s.list(c.name);
        if (with_phases) s.list(phases_name);
        return;
    }

    const index_t rows = k_minigrid_minibatch;
    rng random(k_minigrid_seed + 1);
    auto codes = std::make_shared<code_matrix>(data.codes.topRows(rows));
    auto numeric = std::make_shared<row_matrix>(data.numeric.topRows(rows));
    auto no_numeric = std::make_shared<row_matrix>(rows, 0);
    std::map<int, std::shared_ptr<row_matrix>> gradients;
    for (const int d : outputs_list) gradients[d] = std::make_shared<row_matrix>(gaussian_matrix(rows, d, random));

    // The parts, on one batch binned once (as the step bins it).
    struct part_state {
        explicit part_state(const feature_view& of) : view(of) {}
        feature_view view;
        std::vector<std::int32_t> sizes;
        std::shared_ptr<row_matrix> gradients;
        std::shared_ptr<const matrix_cref> raw; ///< what growth_input refers to
        row_matrix split_gradients;
        index_t max_candidates = 0;
        binned_matrix binned;
        binned_matrix binned_scratch;
        std::vector<std::int32_t> samples;
        histogram root;
        std::vector<double> level_score;
        std::vector<unsigned char> invalid;
        std::vector<unsigned char> useful;
        std::vector<double> weights;
        what_if::flat_scratch flat;
    };
    auto part = std::make_shared<part_state>(feature_view::of(*no_numeric, *codes));
    part->sizes = data.cardinality;
    part->gradients = gradients[k_part_outputs];
    part->raw = std::make_shared<const matrix_cref>(*part->gradients);
    cosine::prepare(*part->gradients, part->split_gradients);
    part->max_candidates =
        minigrid_settings(k_part_outputs, true, threads).tree.categorical_candidates(k_minigrid_features);
    categorical_phase::binning(part->view, part->split_gradients, part->max_candidates, part->binned);
    part->samples.resize(static_cast<std::size_t>(rows));
    std::iota(part->samples.begin(), part->samples.end(), 0);
    part->root.reset(part->binned.total_bins(), k_part_outputs);
    categorical_phase::histogram_root(part->binned, part->split_gradients, part->samples, part->root, threads);
    const auto total_bins = static_cast<std::size_t>(part->binned.total_bins());
    part->level_score.resize(total_bins);
    part->invalid.resize(total_bins);
    part->useful.resize(total_bins);
    part->weights.assign(static_cast<std::size_t>(k_minigrid_features), 1.0);
    const auto input_of = [](const part_state& p, int threads_) {
        return growth_input{p.binned,         p.split_gradients, *p.raw, split_constraints{0, p.weights},
                            k_minigrid_depth, threads_};
    };

    for (named_case& c : cases) {
        const int d = c.outputs;
        if (c.kind == "step") {
            auto model = make_minigrid_model(data, d, true, threads);
            auto g = gradients[d];
            c.call.call = [model, no_numeric, codes, g] { categorical_phase::step(*model, *no_numeric, *codes, *g); };
        } else if (c.kind == "numeric_step") {
            auto model = make_minigrid_model(data, d, false, threads);
            auto g = gradients[d];
            c.call.call = [model, numeric, g] { categorical_phase::numeric_step(*model, *numeric, *g); };
        } else if (c.kind == "part/checks") {
            c.call.call = [part] {
                categorical_phase::checks(part->view, part->sizes.data(), *part->gradients, part->split_gradients);
            };
        } else if (c.kind == "part/candidates") {
            c.call.call = [part] {
                keep(static_cast<float>(
                    categorical_phase::candidates(part->view, part->split_gradients, part->max_candidates)));
            };
        } else if (c.kind == "part/binning") {
            c.call.call = [part] {
                categorical_phase::binning(part->view, part->split_gradients, part->max_candidates,
                                           part->binned_scratch);
            };
        } else if (c.kind == "part/histogram_root") {
            c.call.call = [part, threads] {
                categorical_phase::histogram_root(part->binned, part->split_gradients, part->samples, part->root,
                                                  threads);
            };
        } else if (c.kind == "part/scan_root") {
            c.call.call = [part, threads] {
                const split_constraints constraints{0, part->weights};
                keep(static_cast<float>(categorical_phase::scan_root(part->root, part->binned, constraints,
                                                                     part->level_score, part->invalid, part->useful,
                                                                     threads)
                                            .gain));
            };
        } else if (c.kind == "what_if/flat_binning") {
            c.call.call = [part] {
                part->binned_scratch = bin_numeric<quantile>(part->view, k_minigrid_bins, 1);
                what_if::flat_bin_categorical(part->binned_scratch, part->view, part->split_gradients.data(),
                                              part->split_gradients.cols(), part->flat);
            };
        } else {
            c.call.call = [part, threads, input_of] {
                keep(categorical_phase::grow(input_of(*part, threads)).leaf_values[0]);
            };
        }
    }

    // The what-if binning must give the library's candidates and bins on this batch.
    bool flat_same = false;
    {
        binned_matrix flat = bin_numeric<quantile>(part->view, k_minigrid_bins, 1);
        what_if::flat_bin_categorical(flat, part->view, part->split_gradients.data(), part->split_gradients.cols(),
                                      part->flat);
        flat_same = flat.categories == part->binned.categories && flat.bins == part->binned.bins &&
                    flat.bin_offset == part->binned.bin_offset;
    }
    const index_t pairs = distinct_pairs(*codes, rows);
    s.section("categorical fit: N 512, 51 categorical features (" + std::to_string(pairs) +
              " (feature, code) pairs present, " + std::to_string(part->binned.total_bins()) +
              " histogram rows), oblivious cosine depth 4, " + std::to_string(threads) + " thread(s)");
    std::vector<timed_case> calls;
    for (const auto& c : cases) calls.push_back(c.call);
    const std::vector<timing> timings = measure_cases(calls, s.options().repeat);
    const auto median_of = [&](const std::string& name) {
        for (std::size_t k = 0; k < cases.size(); ++k)
            if (cases[k].name == name) return timings[k].median;
        return 0.0;
    };
    for (std::size_t k = 0; k < cases.size(); ++k) {
        const named_case& c = cases[k];
        nlohmann::json entry = {{"name", c.name},
                                {"case", "categorical_fit"},
                                {"library", "gbrl"},
                                {"kind", c.kind},
                                {"learner", "oblivious"},
                                {"criterion", "cosine"},
                                {"rows", rows},
                                {"features", k_minigrid_features},
                                {"feature_kind", c.kind == "numeric_step" ? "numeric" : "categorical"},
                                {"outputs", c.outputs},
                                {"depth", k_minigrid_depth},
                                {"bins", k_minigrid_bins},
                                {"pairs_present", pairs},
                                {"histogram_rows", part->binned.total_bins()},
                                {"threads", threads},
                                {"timing", timings[k]}};
        std::string line = timing_line(c.name, timings[k]);
        const double step_median = median_of(step_name(c.outputs));
        if (c.kind != "step" && step_median > 0) {
            entry["ratio_to_categorical_step"] = timings[k].median / step_median;
            line += ratio_text(timings[k].median / step_median, "the categorical step");
        }
        if (c.kind == "what_if/flat_binning") {
            entry["same_result_as_library"] = flat_same;
            if (const double binning = median_of(part_name("binning")); binning > 0) {
                entry["ratio_to_binning"] = timings[k].median / binning;
                line += ratio_text(timings[k].median / binning, "the library's binning");
            }
            if (!flat_same) line += "  NOT THE LIBRARY'S RESULT";
        }
        s.record(std::move(entry), line);
    }

    if (!with_phases) return;
    // The instrumented copy: as many growths as a measured round would make, on the same bins.
    const oblivious_tree reference = categorical_phase::grow(input_of(*part, threads));
    const int n_calls = s.options().quick ? 3 : 200;
    std::vector<grow_phases> samples(static_cast<std::size_t>(n_calls));
    bool same_tree = true;
    for (grow_phases& sample : samples) {
        const oblivious_tree tree = timed_oblivious_grow(input_of(*part, threads), sample);
        same_tree = same_tree && tree.levels == reference.levels && tree.leaf_values == reference.leaf_values;
    }
    const auto median = [&](double grow_phases::*field) {
        std::vector<double> values;
        for (const grow_phases& sample : samples) values.push_back(sample.*field);
        std::sort(values.begin(), values.end());
        return quantile_of_sorted(values, 0.5);
    };
    const double total = median(&grow_phases::total);
    nlohmann::json phases = nlohmann::json::object();
    std::string line = phases_name + ": grow " + format_seconds(total) + " =";
    for (const auto& [phase, field] :
         {std::pair{"histograms", &grow_phases::histograms}, std::pair{"subtraction", &grow_phases::subtraction},
          std::pair{"scan", &grow_phases::scan}, std::pair{"choose", &grow_phases::choose},
          std::pair{"partition", &grow_phases::partition}, std::pair{"leaves", &grow_phases::leaves}}) {
        const double m = median(field);
        phases[phase] = {{"median_s", m}, {"share_of_total", m / total}};
        char text[96];
        std::snprintf(text, sizeof text, " %s %s (%.0f%%)", phase, format_seconds(m).c_str(), 100 * m / total);
        line += text;
    }
    char counts[160];
    std::snprintf(counts, sizeof counts,
                  "; %d nodes scanned, %lld histogram samples, %lld of %lld candidates non-empty",
                  samples.front().scanned_nodes, static_cast<long long>(samples.front().histogram_samples),
                  static_cast<long long>(samples.front().nonempty_candidates),
                  static_cast<long long>(samples.front().categorical_candidates));
    line += counts;
    s.record({{"name", phases_name},
              {"case", "categorical_fit"},
              {"library", "gbrl"},
              {"kind", "phases"},
              {"rows", rows},
              {"outputs", k_part_outputs},
              {"threads", threads},
              {"calls", n_calls},
              {"same_tree_as_library", same_tree},
              {"scanned_nodes_per_tree", samples.front().scanned_nodes},
              {"histograms_built_per_tree", samples.front().built_histograms},
              {"histogram_samples_per_tree", samples.front().histogram_samples},
              {"categorical_candidates_scored_per_tree", samples.front().categorical_candidates},
              {"nonempty_candidates_per_tree", samples.front().nonempty_candidates},
              {"total_median_s", total},
              {"phases", phases}},
             line + (same_tree ? "" : "  THE COPY GREW ANOTHER TREE"));
}

// ---------------------------------------------------------------------------------------------
// 2. A fit step on rows of a prediction cache, and 3b. a cache update after one new tree.

/// A model with a cache of the rollout, minibatches of 512 rows of a shuffled rollout, and their gradients.
struct cache_state {
    std::shared_ptr<minigrid_model> model;
    prediction_cache cache;
    std::vector<std::vector<std::int32_t>> minibatches;
    std::vector<row_matrix> gradients;
    std::vector<code_matrix> gathered_codes;
    std::vector<row_matrix> gathered_numeric;
    row_matrix no_numeric;
    std::size_t next = 0;
};

inline std::shared_ptr<cache_state> make_cache_state(const minigrid_data& data, int outputs, bool categorical,
                                                     int threads, std::uint64_t seed) {
    auto state = std::make_shared<cache_state>();
    state->model = make_minigrid_model(data, outputs, categorical, threads);
    state->cache =
        categorical ? state->model->make_cache(data.no_numeric, data.codes) : state->model->make_cache(data.numeric);
    rng random(seed);
    std::vector<std::int32_t> order(static_cast<std::size_t>(k_minigrid_rollout));
    std::iota(order.begin(), order.end(), 0);
    shuffle(std::span(order), random);
    for (index_t b = 0; b < k_minigrid_rollout / k_minigrid_minibatch; ++b) {
        std::vector<std::int32_t> rows(order.begin() + b * k_minigrid_minibatch,
                                       order.begin() + (b + 1) * k_minigrid_minibatch);
        state->gathered_codes.push_back(gather_rows(data.codes, rows));
        state->gathered_numeric.push_back(gather_rows(data.numeric, rows));
        state->minibatches.push_back(std::move(rows));
        state->gradients.push_back(gaussian_matrix(k_minigrid_minibatch, outputs, random));
    }
    state->no_numeric = row_matrix(k_minigrid_minibatch, 0);
    return state;
}

inline void run_categorical_cache_cases(session& s, const minigrid_data& data, int threads) {
    constexpr int outputs = 8;
    const std::string t_tail = "/t" + std::to_string(threads);
    struct spec {
        std::string name;
        std::string kind;
        bool categorical;
    };
    const std::string r = "/R" + std::to_string(k_minigrid_rollout) + "/N" + std::to_string(k_minigrid_minibatch);
    const std::vector<spec> specs = {
        {"categorical/fit_cache/step_cache_rows" + r + "/C51/D8" + t_tail, "step_cache_rows", true},
        {"categorical/fit_cache/step_gathered/N512/C51/D8" + t_tail, "step_gathered", true},
        {"categorical/fit_cache/step_cache_rows" + r + "/F51/D8" + t_tail, "step_cache_rows", false},
        {"categorical/cache_update/R4096/C51/D8" + t_tail, "cache_update", true},
        {"categorical/cache_update/R4096/F51/D8" + t_tail, "cache_update", false},
    };
    std::vector<const spec*> chosen;
    for (const spec& c : specs)
        if (s.selected(c.name)) chosen.push_back(&c);
    if (chosen.empty()) return;
    if (s.listing()) {
        for (const spec* c : chosen) s.list(c->name);
        return;
    }
    s.section("categorical fit from cache rows and cache update: 4096-row cache, minibatches of 512, D 8, " +
              std::to_string(threads) + " thread(s)");
    std::vector<timed_case> cases;
    for (std::size_t k = 0; k < chosen.size(); ++k) {
        const spec& c = *chosen[k];
        auto state = make_cache_state(data, outputs, c.categorical, threads, k_minigrid_seed + 10 + k);
        if (c.kind == "step_cache_rows")
            cases.push_back({[state] {
                                 const std::size_t b = state->next++ % state->minibatches.size();
                                 categorical_phase::step_cache_rows(*state->model, state->cache, state->minibatches[b],
                                                                    state->gradients[b]);
                             },
                             {}});
        else if (c.kind == "step_gathered")
            cases.push_back({[state] {
                                 const std::size_t b = state->next++ % state->minibatches.size();
                                 categorical_phase::step(*state->model, state->no_numeric, state->gathered_codes[b],
                                                         state->gradients[b]);
                             },
                             {}});
        else
            cases.push_back({[state] { categorical_phase::cache_update(*state->model, state->cache); },
                             [state] {
                                 const std::size_t b = state->next++ % state->minibatches.size();
                                 categorical_phase::step_cache_rows(*state->model, state->cache, state->minibatches[b],
                                                                    state->gradients[b]);
                             }});
    }
    const std::vector<timing> timings = measure_cases(cases, s.options().repeat);
    const auto median_of = [&](const std::string& kind, bool categorical) {
        for (std::size_t k = 0; k < chosen.size(); ++k)
            if (chosen[k]->kind == kind && chosen[k]->categorical == categorical) return timings[k].median;
        return 0.0;
    };
    for (std::size_t k = 0; k < chosen.size(); ++k) {
        const spec& c = *chosen[k];
        nlohmann::json entry = {{"name", c.name},
                                {"case", "categorical_cache"},
                                {"library", "gbrl"},
                                {"kind", c.kind},
                                {"feature_kind", c.categorical ? "categorical" : "numeric"},
                                {"cache_rows", k_minigrid_rollout},
                                {"rows", c.kind == "cache_update" ? k_minigrid_rollout : k_minigrid_minibatch},
                                {"features", k_minigrid_features},
                                {"outputs", outputs},
                                {"depth", k_minigrid_depth},
                                {"threads", threads},
                                {"timing", timings[k]}};
        std::string line = timing_line(c.name, timings[k]);
        if (c.categorical && c.kind != "step_gathered") {
            const double numeric = median_of(c.kind, false);
            if (numeric > 0) {
                entry["ratio_to_numeric"] = timings[k].median / numeric;
                line += ratio_text(timings[k].median / numeric, "numeric F51");
            }
        }
        if (c.kind == "step_gathered" && median_of("step_cache_rows", true) > 0) {
            entry["ratio_to_step_cache_rows"] = timings[k].median / median_of("step_cache_rows", true);
            line += ratio_text(timings[k].median / median_of("step_cache_rows", true), "step_cache_rows C51");
        }
        s.record(std::move(entry), line);
    }
}

// ---------------------------------------------------------------------------------------------
// 3. Prediction with categorical equality tests, against numeric threshold tests.

/// An ensemble of `trees` random depth-4 trees over the 51 features (see the file's comment).
inline std::shared_ptr<const minigrid_model> random_minigrid_forest(const minigrid_data& data, int outputs,
                                                                    bool categorical, index_t trees, int threads,
                                                                    std::uint64_t seed) {
    const auto empty = make_minigrid_model(data, outputs, categorical, threads);
    oblivious_forest forest(outputs, categorical ? 0 : k_minigrid_features);
    rng random(seed);
    const std::size_t n_leaves = std::size_t{1} << k_minigrid_depth;
    oblivious_tree tree;
    tree.leaf_values.resize(n_leaves * static_cast<std::size_t>(outputs));
    for (index_t t = 0; t < trees; ++t) {
        tree.levels.clear();
        for (int l = 0; l < k_minigrid_depth; ++l) {
            split_condition condition;
            condition.feature =
                static_cast<std::int32_t>(random.below(static_cast<std::uint64_t>(k_minigrid_features)));
            if (categorical)
                condition.category = static_cast<std::int32_t>(random.below(
                    static_cast<std::uint64_t>(data.cardinality[static_cast<std::size_t>(condition.feature)])));
            else
                condition.threshold = static_cast<float>(rl::diag_gaussian::standard_normal(random));
            tree.levels.push_back(condition);
        }
        for (float& value : tree.leaf_values) value = static_cast<float>(0.02 * random.uniform() - 0.01);
        forest.append(tree);
    }
    return std::make_shared<const minigrid_model>(empty->settings(), empty->bias(), empty->categories(),
                                                  std::move(forest));
}

inline void run_categorical_predict_cases(session& s, const minigrid_data& data, int threads) {
    const bool quick = s.options().quick;
    const std::vector<index_t> tree_counts =
        quick ? std::vector<index_t>{1000} : std::vector<index_t>{1000, 10000, 40000};
    const std::vector<index_t> row_counts = {k_minigrid_step_rows, k_minigrid_rollout};
    const std::vector<int> outputs_list = {3, 8};
    const index_t scalar_trees = quick ? 1000 : 10000;
    const std::string t_tail = "/t" + std::to_string(threads);
    const auto name = [&](bool scalar, bool categorical, int d, index_t k, index_t n) {
        return std::string(scalar ? "categorical/predict_scalar/" : "categorical/predict/") +
               (categorical ? "C51" : "F51") + "/D" + std::to_string(d) + "/K" + std::to_string(k) + "/N" +
               std::to_string(n) + t_tail;
    };
    struct point {
        int outputs;
        index_t trees;
        index_t rows;
        bool scalar;
    };
    std::vector<point> points;
    for (const int d : outputs_list)
        for (const index_t k : tree_counts)
            for (const index_t n : row_counts) points.push_back({d, k, n, false});
    for (const int d : outputs_list)
        for (const index_t n : row_counts) points.push_back({d, scalar_trees, n, true});
    std::vector<point> chosen;
    for (const point& p : points)
        if (s.selected(name(p.scalar, true, p.outputs, p.trees, p.rows)) ||
            s.selected(name(p.scalar, false, p.outputs, p.trees, p.rows)))
            chosen.push_back(p);
    if (chosen.empty()) return;
    if (s.listing()) {
        for (const point& p : chosen) {
            s.list(name(p.scalar, true, p.outputs, p.trees, p.rows));
            s.list(name(p.scalar, false, p.outputs, p.trees, p.rows));
        }
        return;
    }
    s.section("categorical predict: random depth-4 trees (" + std::to_string(tree_counts.back()) +
              " per forest), categorical C51 against numeric F51, " + std::to_string(threads) + " thread(s)");
    std::map<std::pair<int, bool>, std::shared_ptr<const minigrid_model>> forests;
    for (const int d : outputs_list)
        for (const bool categorical : {true, false})
            forests[{d, categorical}] = random_minigrid_forest(data, d, categorical, tree_counts.back(), threads,
                                                               k_minigrid_seed + 100 + 2 * d + (categorical ? 1 : 0));
    auto numeric_16 = std::make_shared<row_matrix>(data.numeric.topRows(k_minigrid_step_rows));
    auto codes_16 = std::make_shared<code_matrix>(data.codes.topRows(k_minigrid_step_rows));
    auto no_numeric_16 = std::make_shared<row_matrix>(k_minigrid_step_rows, 0);
    const auto view_of = [&](bool categorical, index_t n) {
        if (n == k_minigrid_step_rows)
            return categorical ? feature_view::of(*no_numeric_16, *codes_16) : feature_view::of(*numeric_16);
        return categorical ? feature_view::of(data.no_numeric, data.codes) : feature_view::of(data.numeric);
    };
    for (const point& p : chosen) {
        std::vector<timed_case> cases;
        for (const bool categorical : {true, false}) {
            auto model = forests.at({p.outputs, categorical});
            const feature_view view = view_of(categorical, p.rows);
            const index_t k = p.trees;
            if (p.scalar) {
                auto out = std::make_shared<std::vector<float>>(static_cast<std::size_t>(p.rows * p.outputs));
                cases.push_back(
                    {[model, view, k, out] { keep(categorical_phase::predict_scalar(*model, view, k, *out)); }, {}});
            } else {
                cases.push_back({[model, view, k] { keep(categorical_phase::predict(*model, view, k)); }, {}});
            }
        }
        const std::vector<timing> timings = measure_cases(cases, s.options().repeat);
        for (const bool categorical : {true, false}) {
            const timing& t = timings[categorical ? 0 : 1];
            const std::string case_name = name(p.scalar, categorical, p.outputs, p.trees, p.rows);
            const double sample_trees = static_cast<double>(p.trees) * static_cast<double>(p.rows);
            nlohmann::json entry = {{"name", case_name},
                                    {"case", "categorical_predict"},
                                    {"library", "gbrl"},
                                    {"path", p.scalar ? "predict_scalar" : "ensemble::predict"},
                                    {"feature_kind", categorical ? "categorical" : "numeric"},
                                    {"features", k_minigrid_features},
                                    {"outputs", p.outputs},
                                    {"trees", p.trees},
                                    {"rows", p.rows},
                                    {"depth", k_minigrid_depth},
                                    {"threads", threads},
                                    {"ns_per_sample_tree", t.median * 1e9 / sample_trees},
                                    {"timing", t}};
            char text[64];
            std::snprintf(text, sizeof text, "  %.3f ns/sample-tree", t.median * 1e9 / sample_trees);
            std::string line = timing_line(case_name, t) + text;
            if (categorical) {
                entry["ratio_to_numeric"] = t.median / timings[1].median;
                line += ratio_text(t.median / timings[1].median, "numeric F51");
            }
            s.record(std::move(entry), line);
        }
    }
}

inline void run_categorical_cases(session& s) {
    const minigrid_data data = s.listing() ? minigrid_data{} : make_minigrid_data();
    for (const int threads : s.options().threads) {
        run_categorical_fit_cases(s, data, threads);
        run_categorical_cache_cases(s, data, threads);
        run_categorical_predict_cases(s, data, threads);
    }
}

} // namespace gbrl::bench
