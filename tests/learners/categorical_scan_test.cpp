// The categorical (one-vs-rest) scans of best_node_split and add_node_to_level against a copy of the
// scans as they were before they skipped empty bins and scored a node's empty-bin term once
// (split_finder.hpp at b700f29: every categorical candidate through scan_feature's visit). Both the
// per-node results (level scores, invalid and useful marks, the greedy choice) and whole trees grown
// by copies of the learners on the old scans must be bit for bit the library's, on random inputs with
// many categorical features of random cardinalities, for both learners, both criteria, several
// min_data_in_leaf and 1 or 2 threads.

#include <catch2/catch.hpp>
#include <gbrl/backend/cpu.hpp>
#include <gbrl/core/rng.hpp>
#include <gbrl/data/binned_matrix.hpp>
#include <gbrl/data/quantile.hpp>
#include <gbrl/leaf/mean_gradient.hpp>
#include <gbrl/learners/greedy.hpp>
#include <gbrl/learners/oblivious.hpp>
#include <gbrl/split/cosine.hpp>
#include <gbrl/split/l2.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <sstream>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

namespace {

using gbrl::index_t;

// ---- The old scans, verbatim but for the names (split_finder.hpp at b700f29; scan_feature's comments
// left out). ----
namespace old_scan {

using namespace gbrl;

template <class Visit, class Repeat>
void scan_feature(const histogram& hist, const binned_matrix& binned, index_t feature, const double* total,
                  double* scratch, Visit&& visit, Repeat&& repeat) {
    const index_t stride = hist.stride();
    double* left = scratch;
    double* right = scratch + stride;
    const index_t first = binned.bin_offset[feature];
    const index_t n_bins = binned.n_bins(feature);
    if (!binned.is_categorical(feature)) {
        std::fill(left, left + stride, 0.0);
        for (index_t j = 0; j + 1 < n_bins; ++j) {
            const double* row = hist.row(first + j);
            if (row[0] == 0 && j > 0) {
                repeat(j);
                continue;
            }
            for (index_t k = 0; k < stride; ++k) {
                left[k] += row[k];
                right[k] = total[k] - left[k];
            }
            visit(j, static_cast<const double*>(left), static_cast<const double*>(right));
        }
    } else {
        const mirrored_pair mirror = mirrored_candidates(hist, first, n_bins);
        for (index_t b = 1; b < n_bins; ++b) {
            const double* row = hist.row(first + (b == mirror.upper ? mirror.lower : b));
            for (index_t k = 0; k < stride; ++k) left[k] = total[k] - row[k];
            visit(b, static_cast<const double*>(left), row);
        }
    }
}

template <split_criterion Criterion>
split_choice best_node_split(const histogram& hist, const binned_matrix& binned, std::span<const double> total,
                             double parent_term, const split_constraints& constraints, int n_threads) {
    const index_t n_features = binned.n_features();
    const index_t n_outputs = hist.n_outputs();
    const double min_side = static_cast<double>(std::max<index_t>(1, constraints.min_data_in_leaf));
    std::vector<split_choice> per_feature(static_cast<std::size_t>(n_features));
    std::vector<double> scratch_of_features(static_cast<std::size_t>(2 * hist.stride() * n_features));
    parallel_for(0, n_features, n_threads, binned.total_bins() * hist.stride(), [&](index_t f) {
        double* scratch = scratch_of_features.data() + 2 * hist.stride() * f;
        const double weight = constraints.feature_weights[static_cast<std::size_t>(f)];
        split_choice& best = per_feature[static_cast<std::size_t>(f)];
        old_scan::scan_feature(
            hist, binned, f, total.data(), scratch,
            [&](index_t candidate, const double* left, const double* right) {
                if (left[0] < min_side || right[0] < min_side) return;
                const double gain = weight * Criterion::score(left, right, n_outputs) - parent_term;
                if (gain > best.gain) best = {f, candidate, gain};
            },
            [](index_t) {});
    });
    split_choice best;
    for (const auto& choice : per_feature)
        if (choice.found() && choice.gain > best.gain) best = choice;
    return best;
}

template <split_criterion Criterion>
void add_node_to_level(const histogram& hist, const binned_matrix& binned, const split_constraints& constraints,
                       std::span<double> level_score, std::span<unsigned char> invalid, std::span<unsigned char> useful,
                       int n_threads) {
    const index_t n_outputs = hist.n_outputs();
    const auto min_side = static_cast<double>(constraints.min_data_in_leaf);
    const std::vector<double> total = node_total(hist, binned);
    std::vector<double> scratch_of_features(static_cast<std::size_t>(2 * hist.stride() * binned.n_features()));
    parallel_for(0, binned.n_features(), n_threads, binned.total_bins() * hist.stride(), [&](index_t f) {
        double* scratch = scratch_of_features.data() + 2 * hist.stride() * f;
        const double weight = constraints.feature_weights[static_cast<std::size_t>(f)];
        const index_t first = binned.bin_offset[f];
        double score = 0;
        bool breaks_min = false;
        bool separates = false;
        const auto add = [&](std::size_t c) {
            level_score[c] += score;
            if (breaks_min) invalid[c] = 1;
            if (separates) useful[c] = 1;
        };
        old_scan::scan_feature(
            hist, binned, f, total.data(), scratch,
            [&](index_t candidate, const double* left, const double* right) {
                score = weight * Criterion::score(left, right, n_outputs);
                breaks_min = left[0] < min_side || right[0] < min_side;
                separates = left[0] > 0 && right[0] > 0;
                add(static_cast<std::size_t>(first + candidate));
            },
            [&](index_t candidate) { add(static_cast<std::size_t>(first + candidate)); });
    });
}

// The learners' growth (learners/oblivious.hpp, learners/greedy.hpp) on the old scans.
template <split_criterion Criterion> oblivious_tree grow_oblivious(const growth_input& input) {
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
    level[0].hist = pooled_histogram(binned.total_bins(), n_outputs);
    cpu::build_histogram(binned, input.split_gradients, partition.samples(level[0].range), *level[0].hist,
                         input.n_threads);
    oblivious_tree tree;
    std::vector<double> level_score(total_bins);
    std::vector<unsigned char> invalid(total_bins);
    std::vector<unsigned char> useful(total_bins);
    for (int depth = 0; depth < input.max_depth; ++depth) {
        std::fill(level_score.begin(), level_score.end(), 0.0);
        std::fill(invalid.begin(), invalid.end(), 0);
        std::fill(useful.begin(), useful.end(), 0);
        for (const level_node& node : level)
            if (node.range.size() > 0)
                old_scan::add_node_to_level<Criterion>(*node.hist, binned, input.constraints, level_score, invalid,
                                                       useful, input.n_threads);
        const split_choice choice = best_level_split(binned, level_score, invalid, useful);
        if (!choice.found()) break;
        tree.levels.push_back(condition_of(choice, binned));
        const bool last_level = depth + 1 == input.max_depth;
        std::vector<level_node> next(level.size() * 2);
        for (std::size_t k = 0; k < level.size(); ++k) {
            level_node& node = level[k];
            const index_t middle = partition.split(node.range, choice, binned);
            level_node& left = next[2 * k];
            level_node& right = next[2 * k + 1];
            left.range = {node.range.begin, middle};
            right.range = {middle, node.range.end};
            if (last_level || node.range.size() == 0) continue;
            level_node& smaller = left.range.size() <= right.range.size() ? left : right;
            level_node& larger = &smaller == &left ? right : left;
            if (smaller.range.size() > 0) {
                smaller.hist = pooled_histogram(binned.total_bins(), n_outputs);
                cpu::build_histogram(binned, input.split_gradients, partition.samples(smaller.range), *smaller.hist,
                                     input.n_threads);
                larger.hist = std::move(node.hist);
                larger.hist->assign_difference(*larger.hist, *smaller.hist);
            } else {
                larger.hist = std::move(node.hist);
            }
        }
        level = std::move(next);
    }
    tree.leaf_values.resize(level.size() * static_cast<std::size_t>(n_outputs));
    for (std::size_t k = 0; k < level.size(); ++k)
        mean_gradient::leaf_values(input.raw_gradients, partition.samples(level[k].range),
                                   tree.leaf_values.data() + k * static_cast<std::size_t>(n_outputs));
    return tree;
}

template <split_criterion Criterion> greedy_tree grow_greedy(const growth_input& input) {
    const binned_matrix& binned = input.binned;
    const index_t n_outputs = input.raw_gradients.cols();
    detail::node_partition partition(binned.rows);
    struct open_node {
        std::int32_t id;
        detail::sample_range range;
        pooled_histogram hist;
    };
    greedy_tree tree;
    tree.nodes.emplace_back();
    std::vector<open_node> level;
    level.push_back({0, {0, binned.rows}, pooled_histogram(binned.total_bins(), n_outputs)});
    cpu::build_histogram(binned, input.split_gradients, partition.samples(level[0].range), *level[0].hist,
                         input.n_threads);
    auto close_as_leaf = [&](const open_node& node) {
        greedy_node& leaf = tree.nodes[static_cast<std::size_t>(node.id)];
        leaf.leaf = static_cast<std::int32_t>(tree.leaf_values.size() / static_cast<std::size_t>(n_outputs));
        tree.leaf_values.resize(tree.leaf_values.size() + static_cast<std::size_t>(n_outputs));
        mean_gradient::leaf_values(input.raw_gradients, partition.samples(node.range),
                                   tree.leaf_values.data() + tree.leaf_values.size() - n_outputs);
    };
    for (int depth = 0; !level.empty(); ++depth) {
        std::vector<open_node> next;
        for (open_node& node : level) {
            if (depth == input.max_depth) {
                close_as_leaf(node);
                continue;
            }
            const std::vector<double> total = node_total(*node.hist, binned);
            const double parent_term = depth == 0 ? 0.0 : Criterion::parent_term(total.data(), n_outputs);
            const split_choice choice = old_scan::best_node_split<Criterion>(*node.hist, binned, total, parent_term,
                                                                             input.constraints, input.n_threads);
            if (!choice.found() || choice.gain < 0) {
                close_as_leaf(node);
                continue;
            }
            const index_t middle = partition.split(node.range, choice, binned);
            const auto left_id = static_cast<std::int32_t>(tree.nodes.size());
            greedy_node& inner = tree.nodes[static_cast<std::size_t>(node.id)];
            inner.condition = condition_of(choice, binned);
            inner.left = left_id;
            tree.nodes.resize(tree.nodes.size() + 2);
            open_node left{left_id, {node.range.begin, middle}, {}};
            open_node right{left_id + 1, {middle, node.range.end}, {}};
            if (depth + 1 == input.max_depth) {
                next.push_back(std::move(left));
                next.push_back(std::move(right));
                continue;
            }
            open_node& smaller = left.range.size() <= right.range.size() ? left : right;
            open_node& larger = &smaller == &left ? right : left;
            smaller.hist = pooled_histogram(binned.total_bins(), n_outputs);
            cpu::build_histogram(binned, input.split_gradients, partition.samples(smaller.range), *smaller.hist,
                                 input.n_threads);
            larger.hist = std::move(node.hist);
            larger.hist->assign_difference(*larger.hist, *smaller.hist);
            next.push_back(std::move(left));
            next.push_back(std::move(right));
        }
        level = std::move(next);
    }
    return tree;
}

} // namespace old_scan

/// A random problem, mostly categorical: 1 to 60 categorical features of 2 to 60 codes with skewed
/// frequencies (MiniGrid-like: a few common codes, a long tail), 0 to 3 numeric ones, D 1 to 9.
struct problem {
    gbrl::row_matrix numeric;
    gbrl::code_matrix codes;
    gbrl::row_matrix raw;
    gbrl::row_matrix split;
    gbrl::binned_matrix binned;
    std::vector<double> weights;
    index_t min_data_in_leaf = 0;
    int max_depth = 1;
    std::string description;
};

template <class Criterion> problem random_problem(gbrl::rng& random, int index) {
    problem p;
    const bool wide = random.uniform() < 0.25; // wide enough for two threads to split the scans
    const auto rows = static_cast<index_t>(wide ? 200 + random.below(1800) : 8 + random.below(300));
    const auto n_numeric = static_cast<index_t>(random.below(4));
    const auto n_categorical = static_cast<index_t>(wide ? 20 + random.below(41) : 1 + random.below(12));
    const auto n_outputs = static_cast<index_t>(1 + random.below(9));
    p.numeric.resize(rows, n_numeric);
    p.codes.resize(rows, n_categorical);
    p.raw.resize(rows, n_outputs);
    std::vector<std::uint64_t> cardinality(static_cast<std::size_t>(n_categorical));
    for (auto& k : cardinality) k = 2 + random.below(random.uniform() < 0.5 ? 8 : 59);
    const double skew = random.uniform();
    for (index_t i = 0; i < rows; ++i) {
        for (index_t f = 0; f < n_numeric; ++f) p.numeric(i, f) = static_cast<float>(random.below(7)) - 3.0f;
        for (index_t c = 0; c < n_categorical; ++c) {
            const std::uint64_t k = cardinality[static_cast<std::size_t>(c)];
            std::int32_t code = 0;
            while (code + 1 < static_cast<std::int32_t>(k) && random.uniform() < skew) ++code;
            if (random.uniform() < 0.2) code = static_cast<std::int32_t>(random.below(k));
            p.codes(i, c) = code * (c % 3 == 0 ? 1 : 5) + (c % 4 == 0 ? 2 : 0); // some codes spread out
        }
    }
    // Gradients: continuous, or from a few values (exact ties between candidates), or with columns of
    // zeros, plus some dependence on the first codes so that splits matter.
    // Magnitudes 2^-40 to 2^40 (kind 3) make sums of floats in double round, and so leave residues
    // in the empty bins of histograms made by subtraction.
    const int kind = static_cast<int>(random.below(4));
    for (index_t i = 0; i < rows; ++i)
        for (index_t d = 0; d < n_outputs; ++d) {
            double g = kind == 1 ? static_cast<double>(random.below(3)) - 1.0 : 2 * random.uniform() - 1;
            if (kind == 2 && d % 2 == 1) g = 0;
            if (kind == 3) g = std::ldexp(g, static_cast<int>(random.below(81)) - 40);
            if (p.codes(i, 0) == 0) g += 0.5;
            if (n_categorical > 1 && p.codes(i, 1) > 3) g -= 0.25 * static_cast<double>(d + 1);
            p.raw(i, d) = static_cast<float>(g);
        }
    Criterion::prepare(p.raw, p.split);

    const int n_bins = random.uniform() < 0.7 ? 250 : static_cast<int>(1 + random.below(16));
    const index_t max_categorical = random.uniform() < 0.3 ? static_cast<index_t>(1 + random.below(40)) : 0;
    const gbrl::feature_view features = gbrl::feature_view::of(p.numeric, p.codes);
    p.binned = gbrl::bin_batch<gbrl::quantile>(features, p.split.data(), n_outputs, n_bins,
                                               max_categorical > 0 ? max_categorical : n_categorical * n_bins, 1);

    p.weights.assign(static_cast<std::size_t>(n_numeric + n_categorical), 1.0);
    if (random.uniform() < 0.4)
        for (auto& w : p.weights) w = random.uniform() < 0.15 ? 0.0 : 0.3 + 1.4 * random.uniform();
    const index_t min_data[] = {0, 0, 1, 2, 5, 20};
    p.min_data_in_leaf = min_data[random.below(6)];
    p.max_depth = static_cast<int>(1 + random.below(6));

    std::ostringstream out;
    out << "problem " << index << ": " << rows << " rows, " << n_numeric << " numeric, " << n_categorical
        << " categorical, D " << n_outputs << ", n_bins " << n_bins << ", max_categorical " << max_categorical
        << ", gradients " << kind << ", min_data_in_leaf " << p.min_data_in_leaf << ", max_depth " << p.max_depth;
    p.description = out.str();
    return p;
}

template <class T> bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

bool same_tree(const gbrl::oblivious_tree& a, const gbrl::oblivious_tree& b) {
    return a.levels == b.levels && same_bits(a.leaf_values, b.leaf_values);
}
bool same_tree(const gbrl::greedy_tree& a, const gbrl::greedy_tree& b) {
    return a.nodes == b.nodes && same_bits(a.leaf_values, b.leaf_values);
}

using criteria = std::tuple<gbrl::l2, gbrl::cosine>;

} // namespace

TEMPLATE_LIST_TEST_CASE("the categorical scans give the old scans' per-node results bit for bit",
                        "[split][categorical][scan]", criteria) {
    using Criterion = TestType;
    gbrl::rng random(std::is_same_v<Criterion, gbrl::l2> ? 711 : 712);
    int residue_rows = 0;   // rows of count 0 with a non-zero sum: scored in full
    int empty_rows = 0;     // rows of count 0 and zero sums: the node's empty-bin term
    int mirrored_nodes = 0; // nodes with a mirrored pair
    for (int k = 0; k < 300; ++k) {
        const problem p = random_problem<Criterion>(random, k);
        INFO(p.description);
        const gbrl::binned_matrix& b = p.binned;
        const index_t n_outputs = p.raw.cols();
        const gbrl::split_constraints constraints{p.min_data_in_leaf, p.weights};
        // Nodes as the learners make them: a grandparent and an uncle from their samples, the parent
        // by subtraction, a child from its samples and its sibling by subtracting it from the parent,
        // whose empty bins can then hold a rounding residue in their sums.
        const int coarse = static_cast<int>(random.below(3));
        std::vector<std::int32_t> grandparent;
        std::vector<std::int32_t> uncle;
        std::vector<std::int32_t> child;
        for (std::int32_t i = 0; i < static_cast<std::int32_t>(b.rows); ++i) {
            if (coarse > 0 && random.uniform() < 0.3) continue;
            grandparent.push_back(i);
            if (random.uniform() < 0.4)
                uncle.push_back(i);
            else if (random.uniform() < (coarse == 2 ? 0.9 : 0.4))
                child.push_back(i);
        }
        const auto histogram_of = [&](const std::vector<std::int32_t>& samples) {
            gbrl::histogram hist(b.total_bins(), n_outputs);
            gbrl::cpu::build_histogram(b, p.split, samples, hist, 1);
            return hist;
        };
        const gbrl::histogram grandparent_hist = histogram_of(grandparent);
        const gbrl::histogram child_hist = histogram_of(child);
        gbrl::histogram parent_hist;
        parent_hist.assign_difference(grandparent_hist, histogram_of(uncle));
        gbrl::histogram sibling_hist;
        sibling_hist.assign_difference(parent_hist, child_hist);
        for (const gbrl::histogram* hist : std::initializer_list<const gbrl::histogram*>{
                 &grandparent_hist, &parent_hist, &child_hist, &sibling_hist}) {
            const std::vector<double> total = gbrl::node_total(*hist, b);
            if (total[0] == 0) continue; // the learners pass no empty node
            for (index_t f = b.n_numeric; f < b.n_features(); ++f) {
                for (index_t bin = b.bin_offset[f] + 1; bin < b.bin_offset[f + 1]; ++bin) {
                    const double* row = hist->row(bin);
                    if (row[0] != 0) continue;
                    bool zero = true;
                    for (index_t s = 0; s < hist->stride(); ++s) zero = zero && row[s] == 0;
                    (zero ? empty_rows : residue_rows) += 1;
                }
                if (gbrl::mirrored_candidates(*hist, b.bin_offset[f], b.n_bins(f)).upper >= 0) ++mirrored_nodes;
            }
            for (const int threads : {1, 2}) {
                const auto n = static_cast<std::size_t>(b.total_bins());
                // The level's arrays start from another node's contribution, as in a level of several.
                std::vector<double> score_old(n);
                std::vector<unsigned char> invalid_old(n);
                std::vector<unsigned char> useful_old(n);
                for (std::size_t c = 0; c < n; ++c) {
                    score_old[c] = random.uniform() < 0.5 ? 0.0 : random.uniform();
                    invalid_old[c] = random.uniform() < 0.1 ? 1 : 0;
                    useful_old[c] = random.uniform() < 0.5 ? 1 : 0;
                }
                std::vector<double> score_new = score_old;
                std::vector<unsigned char> invalid_new = invalid_old;
                std::vector<unsigned char> useful_new = useful_old;
                old_scan::add_node_to_level<Criterion>(*hist, b, constraints, score_old, invalid_old, useful_old,
                                                       threads);
                gbrl::add_node_to_level<Criterion>(*hist, b, constraints, score_new, invalid_new, useful_new, threads);
                CHECK(same_bits(score_old, score_new));
                CHECK(invalid_old == invalid_new);
                CHECK(useful_old == useful_new);

                for (const double parent_term : {0.0, Criterion::parent_term(total.data(), n_outputs)}) {
                    const gbrl::split_choice old_choice =
                        old_scan::best_node_split<Criterion>(*hist, b, total, parent_term, constraints, threads);
                    const gbrl::split_choice new_choice =
                        gbrl::best_node_split<Criterion>(*hist, b, total, parent_term, constraints, threads);
                    CHECK(old_choice.feature == new_choice.feature);
                    CHECK(old_choice.bin == new_choice.bin);
                    CHECK(std::memcmp(&old_choice.gain, &new_choice.gain, sizeof(double)) == 0);
                }
            }
        }
    }
    // Every path of the new scans was taken.
    CHECK(empty_rows > 10000);
    // l2's standardised gradients span too few binades for float sums in double to round: only the
    // cosine problems leave residues.
    if (std::is_same_v<Criterion, gbrl::cosine>) CHECK(residue_rows > 20);
    CHECK(mirrored_nodes > 20);
}

TEMPLATE_LIST_TEST_CASE("trees grown on the categorical scans equal the old scans' trees bit for bit",
                        "[learners][categorical][scan]", criteria) {
    using Criterion = TestType;
    gbrl::rng random(std::is_same_v<Criterion, gbrl::l2> ? 721 : 722);
    int categorical_splits = 0;
    for (int k = 0; k < 300; ++k) {
        const problem p = random_problem<Criterion>(random, k);
        INFO(p.description);
        const gbrl::matrix_cref raw(p.raw);
        for (const int threads : {1, 2}) {
            INFO("threads " << threads);
            const gbrl::growth_input input{p.binned,    p.split, raw, {p.min_data_in_leaf, p.weights},
                                           p.max_depth, threads};
            const gbrl::oblivious_tree old_oblivious = old_scan::grow_oblivious<Criterion>(input);
            const gbrl::oblivious_tree new_oblivious =
                gbrl::oblivious<Criterion>::template grow<gbrl::cpu, gbrl::mean_gradient>(input);
            CHECK(same_tree(old_oblivious, new_oblivious));
            const gbrl::greedy_tree old_greedy = old_scan::grow_greedy<Criterion>(input);
            const gbrl::greedy_tree new_greedy =
                gbrl::greedy<Criterion>::template grow<gbrl::cpu, gbrl::mean_gradient>(input);
            CHECK(same_tree(old_greedy, new_greedy));
            if (threads == 1) {
                for (const auto& c : new_oblivious.levels)
                    categorical_splits += c.feature >= p.binned.n_numeric ? 1 : 0;
                for (const auto& n : new_greedy.nodes)
                    categorical_splits += !n.is_leaf() && n.condition.feature >= p.binned.n_numeric ? 1 : 0;
            }
        }
    }
    CHECK(categorical_splits > 1000);
}
