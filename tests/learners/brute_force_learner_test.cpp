// The greedy and oblivious learners against exhaustive reference learners written plainly here: no
// histograms, every candidate of every node scored by scanning the node's samples with the literal
// formulas of the reference implementation (split/l2.hpp, split/cosine.hpp), the validity, tie and
// stopping rules of learners/greedy.hpp and learners/oblivious.hpp.

#include <catch2/catch.hpp>
#include <gbrl/backend/cpu.hpp>
#include <gbrl/core/rng.hpp>
#include <gbrl/data/binned_matrix.hpp>
#include <gbrl/data/quantile.hpp>
#include <gbrl/data/uniform.hpp>
#include <gbrl/leaf/mean_gradient.hpp>
#include <gbrl/learners/greedy.hpp>
#include <gbrl/learners/oblivious.hpp>
#include <gbrl/split/cosine.hpp>
#include <gbrl/split/l2.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include "support/test_support.hpp"

namespace {

using gbrl::index_t;
using gbrl_test::reference_parent;
using gbrl_test::reference_score;
using samples_t = std::vector<std::int32_t>;

/// One small random learning problem, binned.
struct problem {
    index_t n_numeric = 0;
    index_t n_categorical = 0;
    gbrl::row_matrix numeric;
    gbrl::code_matrix codes;
    gbrl::row_matrix raw;   // G
    gbrl::row_matrix split; // G'
    gbrl::binned_matrix binned;
    std::vector<double> weights;
    index_t min_data_in_leaf = 0;
    int max_depth = 1;
    std::string description;
};

template <class Criterion> problem random_problem(gbrl::rng& random, int index) {
    problem p;
    const auto rows = static_cast<index_t>(20 + random.below(181));
    p.n_numeric = static_cast<index_t>(1 + random.below(4));
    p.n_categorical = static_cast<index_t>(random.below(3));
    const auto n_outputs = static_cast<index_t>(1 + random.below(3));
    p.numeric.resize(rows, p.n_numeric);
    p.codes.resize(rows, p.n_categorical);
    p.raw.resize(rows, n_outputs);
    std::vector<int> levels(static_cast<std::size_t>(p.n_numeric));
    for (auto& l : levels) l = random.uniform() < 0.4 ? static_cast<int>(2 + random.below(6)) : 0; // 0: continuous
    std::vector<std::uint64_t> n_categories(static_cast<std::size_t>(p.n_categorical));
    for (auto& k : n_categories) k = 2 + random.below(4);
    for (index_t i = 0; i < rows; ++i) {
        for (index_t f = 0; f < p.n_numeric; ++f) {
            const int l = levels[static_cast<std::size_t>(f)];
            p.numeric(i, f) = l > 0 ? static_cast<float>(random.below(static_cast<std::uint64_t>(l)))
                                    : static_cast<float>(4 * random.uniform() - 2);
        }
        for (index_t c = 0; c < p.n_categorical; ++c)
            p.codes(i, c) = static_cast<std::int32_t>(random.below(n_categories[static_cast<std::size_t>(c)]));
    }
    // Continuous gradients with some dependence on the features, so that splits matter.
    for (index_t i = 0; i < rows; ++i)
        for (index_t d = 0; d < n_outputs; ++d) {
            double g = 2 * random.uniform() - 1 + 0.3 * (d + 1);
            g += p.numeric(i, d % p.n_numeric) > 0.5f ? 0.8 : -0.4;
            if (p.n_categorical > 0 && p.codes(i, 0) == 1) g -= 0.7;
            p.raw(i, d) = static_cast<float>(g);
        }
    Criterion::prepare(p.raw, p.split);

    const int n_bins = random.uniform() < 0.8 ? static_cast<int>(1 + random.below(16)) : 255;
    const index_t max_categorical =
        random.uniform() < 0.3 ? static_cast<index_t>(1 + random.below(4)) : p.n_categorical * n_bins;
    const bool use_uniform = random.uniform() < 0.3;
    const gbrl::feature_view features = gbrl::feature_view::of(p.numeric, p.codes);
    p.binned = use_uniform
                   ? gbrl::bin_batch<gbrl::uniform>(features, p.split.data(), n_outputs, n_bins, max_categorical, 1)
                   : gbrl::bin_batch<gbrl::quantile>(features, p.split.data(), n_outputs, n_bins, max_categorical, 1);

    p.weights.assign(static_cast<std::size_t>(p.n_numeric + p.n_categorical), 1.0);
    if (random.uniform() < 0.4)
        for (auto& w : p.weights) w = random.uniform() < 0.15 ? 0.0 : 0.3 + 1.4 * random.uniform();
    p.min_data_in_leaf = random.uniform() < 0.35 ? static_cast<index_t>(1 + random.below(12)) : 0;
    p.max_depth = static_cast<int>(1 + random.below(5));

    std::ostringstream out;
    out << "problem " << index << ": " << rows << " rows, " << p.n_numeric << " numeric, " << p.n_categorical
        << " categorical, D " << n_outputs << ", n_bins " << n_bins << (use_uniform ? " uniform" : " quantile")
        << ", max_categorical " << max_categorical << ", min_data_in_leaf " << p.min_data_in_leaf << ", max_depth "
        << p.max_depth << ", weights";
    for (const double w : p.weights) out << ' ' << w;
    p.description = out.str();
    return p;
}

/// Every candidate of the binned matrix as the condition it stands for, in the learners' order: features
/// ascending, then thresholds or categories ascending.
std::vector<gbrl::split_condition> candidates_of(const problem& p) {
    std::vector<gbrl::split_condition> candidates;
    for (index_t f = 0; f < p.n_numeric; ++f)
        for (const float t : p.binned.thresholds[static_cast<std::size_t>(f)]) {
            gbrl::split_condition c;
            c.feature = static_cast<std::int32_t>(f);
            c.threshold = t;
            candidates.push_back(c);
        }
    for (index_t k = 0; k < p.n_categorical; ++k)
        for (const std::int32_t code : p.binned.categories[static_cast<std::size_t>(k)]) {
            gbrl::split_condition c;
            c.feature = static_cast<std::int32_t>(p.n_numeric + k);
            c.category = code;
            candidates.push_back(c);
        }
    return candidates;
}

/// Numeric x > threshold goes right, categorical code == category goes right; read from the raw data.
bool goes_right(const problem& p, const gbrl::split_condition& c, std::int32_t i) {
    if (c.feature < p.n_numeric) return p.numeric(i, c.feature) > c.threshold;
    return p.codes(i, c.feature - p.n_numeric) == c.category;
}

void partition(const problem& p, const gbrl::split_condition& c, const samples_t& node, samples_t& left,
               samples_t& right) {
    left.clear();
    right.clear();
    for (const auto i : node) (goes_right(p, c, i) ? right : left).push_back(i);
}

/// Mean raw gradient of a leaf, 0 for an empty leaf.
std::vector<float> leaf_of(const problem& p, const samples_t& samples) {
    std::vector<float> leaf(static_cast<std::size_t>(p.raw.cols()), 0.0f);
    for (index_t d = 0; d < p.raw.cols(); ++d) {
        double sum = 0;
        for (const auto i : samples) sum += p.raw(i, d);
        leaf[static_cast<std::size_t>(d)] = samples.empty() ? 0.0f : static_cast<float>(sum / samples.size());
    }
    return leaf;
}

// ---- the greedy reference ----

struct reference_node {
    bool is_leaf = true;
    gbrl::split_condition condition;
    int left = -1;
    int right = -1;
    std::vector<float> value;
    double gain = 0;
};

template <class Criterion>
int grow_greedy(const problem& p, const std::vector<gbrl::split_condition>& candidates, const samples_t& node,
                int depth, std::vector<reference_node>& tree) {
    const int id = static_cast<int>(tree.size());
    tree.emplace_back();
    const auto make_leaf = [&] {
        tree[static_cast<std::size_t>(id)].value = leaf_of(p, node);
        return id;
    };
    if (depth == p.max_depth) return make_leaf();
    const double parent = depth == 0 ? 0.0 : reference_parent<Criterion>(p.split, node);
    const auto min_side = static_cast<std::size_t>(std::max<index_t>(1, p.min_data_in_leaf));
    double best_gain = -std::numeric_limits<double>::infinity();
    const gbrl::split_condition* best = nullptr;
    samples_t left;
    samples_t right;
    for (const auto& c : candidates) {
        partition(p, c, node, left, right);
        if (left.size() < min_side || right.size() < min_side) continue;
        const double gain =
            p.weights[static_cast<std::size_t>(c.feature)] * reference_score<Criterion>(p.split, left, right) - parent;
        if (gain > best_gain) { // strictly greater: the first (lowest feature, lowest candidate) wins ties
            best_gain = gain;
            best = &c;
        }
    }
    if (best == nullptr || best_gain < 0) return make_leaf();
    partition(p, *best, node, left, right);
    const int l = grow_greedy<Criterion>(p, candidates, left, depth + 1, tree);
    const int r = grow_greedy<Criterion>(p, candidates, right, depth + 1, tree);
    reference_node& inner = tree[static_cast<std::size_t>(id)];
    inner.is_leaf = false;
    inner.condition = *best;
    inner.left = l;
    inner.right = r;
    inner.gain = best_gain;
    return id;
}

std::string describe(const gbrl::split_condition& c) {
    std::ostringstream out;
    out << "feature " << c.feature << " threshold " << c.threshold << " category " << c.category;
    return out.str();
}

bool same_leaf(const float* got, const std::vector<float>& expected) {
    for (std::size_t d = 0; d < expected.size(); ++d)
        if (std::abs(got[d] - expected[d]) > 1e-6f * std::max(1.0f, std::abs(expected[d]))) return false;
    return true;
}

/// Walks the learner's tree and the reference together; returns the number of nodes compared.
int compare_greedy(const gbrl::greedy_tree& got, std::int32_t got_id, const std::vector<reference_node>& expected,
                   int expected_id, index_t n_outputs, const std::string& path) {
    INFO("node at path '" << path << "'");
    REQUIRE(got_id >= 0);
    REQUIRE(static_cast<std::size_t>(got_id) < got.nodes.size());
    const gbrl::greedy_node& node = got.nodes[static_cast<std::size_t>(got_id)];
    const reference_node& ref = expected[static_cast<std::size_t>(expected_id)];
    if (ref.is_leaf) {
        INFO("the reference has a leaf here; the learner has "
             << (node.is_leaf() ? "a leaf" : describe(node.condition)));
        REQUIRE(node.is_leaf());
        REQUIRE(static_cast<std::size_t>((node.leaf + 1) * n_outputs) <= got.leaf_values.size());
        CHECK(same_leaf(got.leaf_values.data() + node.leaf * n_outputs, ref.value));
        return 1;
    }
    INFO("the reference splits on " << describe(ref.condition) << " with gain " << ref.gain << "; the learner has "
                                    << (node.is_leaf() ? std::string("a leaf") : describe(node.condition)));
    REQUIRE(!node.is_leaf());
    REQUIRE(node.condition == ref.condition);
    return 1 + compare_greedy(got, node.left, expected, ref.left, n_outputs, path + "L") +
           compare_greedy(got, node.left + 1, expected, ref.right, n_outputs, path + "R");
}

// ---- the oblivious reference ----

struct reference_oblivious {
    std::vector<gbrl::split_condition> levels;
    std::vector<std::vector<float>> leaves;
};

template <class Criterion>
reference_oblivious grow_oblivious(const problem& p, const std::vector<gbrl::split_condition>& candidates) {
    samples_t all(static_cast<std::size_t>(p.binned.rows));
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<std::int32_t>(i);
    std::vector<samples_t> nodes{all};
    reference_oblivious tree;
    const auto min_side = static_cast<std::size_t>(p.min_data_in_leaf);
    samples_t left;
    samples_t right;
    for (int depth = 0; depth < p.max_depth; ++depth) {
        double best_score = -std::numeric_limits<double>::infinity();
        const gbrl::split_condition* best = nullptr;
        for (const auto& c : candidates) {
            double score = 0;
            bool invalid = false;
            bool useful = false;
            for (const samples_t& node : nodes) {
                if (node.empty()) continue;
                partition(p, c, node, left, right);
                score +=
                    p.weights[static_cast<std::size_t>(c.feature)] * reference_score<Criterion>(p.split, left, right);
                invalid = invalid || left.size() < min_side || right.size() < min_side;
                useful = useful || (!left.empty() && !right.empty());
            }
            if (invalid || !useful) continue;
            if (score > best_score) {
                best_score = score;
                best = &c;
            }
        }
        if (best == nullptr) break;
        tree.levels.push_back(*best);
        std::vector<samples_t> next;
        for (const samples_t& node : nodes) {
            partition(p, *best, node, left, right);
            next.push_back(left);
            next.push_back(right);
        }
        nodes = std::move(next);
    }
    for (const samples_t& node : nodes) tree.leaves.push_back(leaf_of(p, node));
    return tree;
}

gbrl::growth_input input_of(const problem& p, const gbrl::matrix_cref& raw) {
    return {p.binned, p.split, raw, gbrl::split_constraints{p.min_data_in_leaf, p.weights}, p.max_depth, 1};
}

using criteria = std::tuple<gbrl::l2, gbrl::cosine>;

} // namespace

TEMPLATE_LIST_TEST_CASE("greedy trees equal an exhaustive brute-force reference on small random problems",
                        "[learners][greedy][brute_force]", criteria) {
    using Criterion = TestType;
    gbrl::rng random(std::is_same_v<Criterion, gbrl::l2> ? 301 : 302);
    int inner_nodes = 0;
    int categorical_splits = 0;
    int deep_trees = 0;
    for (int k = 0; k < 500; ++k) {
        const problem p = random_problem<Criterion>(random, k);
        INFO(p.description);
        const auto candidates = candidates_of(p);
        samples_t all(static_cast<std::size_t>(p.binned.rows));
        for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<std::int32_t>(i);
        std::vector<reference_node> expected;
        grow_greedy<Criterion>(p, candidates, all, 0, expected);

        const gbrl::matrix_cref raw(p.raw);
        const gbrl::greedy_tree got =
            gbrl::greedy<Criterion>::template grow<gbrl::cpu, gbrl::mean_gradient>(input_of(p, raw));
        const int compared = compare_greedy(got, 0, expected, 0, p.raw.cols(), "");
        // Same shape: no node of the learner's tree is left out of the walk.
        CHECK(static_cast<std::size_t>(compared) == got.nodes.size());
        CHECK(got.nodes.size() == expected.size());
        const auto n_leaves = static_cast<std::size_t>(
            std::count_if(expected.begin(), expected.end(), [](const auto& n) { return n.is_leaf; }));
        CHECK(got.leaf_values.size() == n_leaves * static_cast<std::size_t>(p.raw.cols()));
        inner_nodes += static_cast<int>(expected.size() - n_leaves);
        for (const auto& n : expected) categorical_splits += !n.is_leaf && n.condition.feature >= p.n_numeric ? 1 : 0;
        deep_trees += expected.size() - n_leaves >= 7 ? 1 : 0;
    }
    // The problems exercise real trees, not only stumps and single leaves.
    CHECK(inner_nodes > 2500);
    CHECK(deep_trees > 140);
    CHECK(categorical_splits > 100);
}

TEMPLATE_LIST_TEST_CASE("oblivious trees equal an exhaustive brute-force reference on small random problems",
                        "[learners][oblivious][brute_force]", criteria) {
    using Criterion = TestType;
    gbrl::rng random(std::is_same_v<Criterion, gbrl::l2> ? 311 : 312);
    int levels = 0;
    int categorical_splits = 0;
    int stopped_early = 0;
    int empty_leaves = 0;
    for (int k = 0; k < 500; ++k) {
        const problem p = random_problem<Criterion>(random, k);
        INFO(p.description);
        const auto candidates = candidates_of(p);
        const reference_oblivious expected = grow_oblivious<Criterion>(p, candidates);

        const gbrl::matrix_cref raw(p.raw);
        const gbrl::oblivious_tree got =
            gbrl::oblivious<Criterion>::template grow<gbrl::cpu, gbrl::mean_gradient>(input_of(p, raw));
        REQUIRE(got.levels.size() == expected.levels.size());
        for (std::size_t l = 0; l < got.levels.size(); ++l) {
            INFO("level " << l << ": the learner has " << describe(got.levels[l]) << ", the reference "
                          << describe(expected.levels[l]));
            CHECK(got.levels[l] == expected.levels[l]);
        }
        const auto n_outputs = static_cast<std::size_t>(p.raw.cols());
        REQUIRE(expected.leaves.size() == std::size_t{1} << expected.levels.size());
        REQUIRE(got.leaf_values.size() == expected.leaves.size() * n_outputs);
        for (std::size_t leaf = 0; leaf < expected.leaves.size(); ++leaf) {
            INFO("leaf " << leaf);
            CHECK(same_leaf(got.leaf_values.data() + leaf * n_outputs, expected.leaves[leaf]));
            bool zero = true;
            for (const float v : expected.leaves[leaf]) zero = zero && v == 0.0f;
            empty_leaves += zero ? 1 : 0;
        }
        levels += static_cast<int>(expected.levels.size());
        for (const auto& c : expected.levels) categorical_splits += c.feature >= p.n_numeric ? 1 : 0;
        stopped_early += static_cast<int>(expected.levels.size()) < p.max_depth ? 1 : 0;
    }
    CHECK(levels > 1000);
    CHECK(stopped_early > 70);
    CHECK(empty_leaves > 1000);
    CHECK(categorical_splits > 50);
}
