// Growth statistics: the covers a learner records are the training rows that reach each node, the
// gains are those of the chosen splits, both survive a save and load, and files of version 1 (no
// statistics) still load, their trees marked unrecorded.

#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "support/test_support.hpp"
#include "support/version_one_model.hpp"

namespace {

using gbrl::index_t;

struct batch {
    gbrl::row_matrix numeric;
    gbrl::string_matrix strings;
    gbrl::row_matrix gradients;
};

batch random_batch(gbrl::rng& random, index_t rows) {
    batch b{gbrl::row_matrix(rows, 3), gbrl::string_matrix(rows, 1), gbrl::row_matrix(rows, 2)};
    const std::vector<std::string> colours{"red", "green", "blue", "grey"};
    for (index_t i = 0; i < rows; ++i) {
        for (int f = 0; f < 3; ++f) b.numeric(i, f) = static_cast<float>(4 * random.uniform() - 2);
        const auto colour = random.below(4);
        b.strings(i, 0) = colours[static_cast<std::size_t>(colour)];
        for (int d = 0; d < 2; ++d)
            b.gradients(i, d) = static_cast<float>(std::sin(3.0 * b.numeric(i, d)) + (colour == 2 ? 1.5 : 0.0) +
                                                   0.3 * random.uniform());
    }
    return b;
}

template <class Ensemble> Ensemble model_settings_for_test() {
    gbrl::ensemble_settings s;
    s.n_outputs = 2;
    s.n_numeric = 3;
    s.n_categorical = 1;
    s.tree.max_depth = 4;
    s.tree.n_bins = 16;
    s.tree.min_data_in_leaf = 3;
    s.learning_rates = {{0, 2, gbrl_test::constant(0.2)}};
    s.n_threads = 1;
    return Ensemble(s);
}

/// The rows of the batch that pass through each node of greedy tree t (a direct walk).
std::vector<float> routed_covers(const gbrl::greedy_forest& forest, index_t tree, const gbrl::row_matrix& numeric,
                                 const gbrl::code_matrix& codes) {
    const auto first = static_cast<std::size_t>(forest.node_begin()[static_cast<std::size_t>(tree)]);
    const auto last = static_cast<std::size_t>(forest.node_begin()[static_cast<std::size_t>(tree) + 1]);
    std::vector<float> covers(last - first, 0.0f);
    for (index_t i = 0; i < numeric.rows(); ++i) {
        std::size_t k = 0;
        while (true) {
            covers[k] += 1;
            const gbrl::greedy_node& node = forest.nodes()[first + k];
            if (node.is_leaf()) break;
            const bool right = node.condition.goes_right(numeric.row(i).data(), codes.row(i).data(), 3);
            k = static_cast<std::size_t>(node.left + (right ? 1 : 0));
        }
    }
    return covers;
}

/// The rows of the batch that reach each leaf of oblivious tree t.
std::vector<float> routed_covers(const gbrl::oblivious_forest& forest, index_t tree, const gbrl::row_matrix& numeric,
                                 const gbrl::code_matrix& codes) {
    const index_t first_value = forest.leaf_begin()[static_cast<std::size_t>(tree)];
    const index_t n_values = forest.leaf_begin()[static_cast<std::size_t>(tree) + 1] - first_value;
    std::vector<float> covers(static_cast<std::size_t>(n_values / forest.n_outputs()), 0.0f);
    for (index_t i = 0; i < numeric.rows(); ++i) {
        const float* leaf = forest.leaf(tree, numeric.row(i).data(), codes.row(i).data());
        covers[static_cast<std::size_t>((leaf - forest.leaf_values().data() - first_value) / forest.n_outputs())] += 1;
    }
    return covers;
}

std::vector<float> stored_covers(const gbrl::greedy_forest& forest, index_t tree) {
    const auto t = static_cast<std::size_t>(tree);
    return {forest.covers().begin() + forest.node_begin()[t], forest.covers().begin() + forest.node_begin()[t + 1]};
}

std::vector<float> stored_covers(const gbrl::oblivious_forest& forest, index_t tree) {
    const auto t = static_cast<std::size_t>(tree);
    const index_t d = forest.n_outputs();
    return {forest.leaf_covers().begin() + forest.leaf_begin()[t] / d,
            forest.leaf_covers().begin() + forest.leaf_begin()[t + 1] / d};
}

/// The gains of tree t's splits (greedy: inner nodes; oblivious: levels).
std::vector<float> stored_gains(const gbrl::greedy_forest& forest, index_t tree) {
    std::vector<float> gains;
    const auto t = static_cast<std::size_t>(tree);
    for (index_t k = forest.node_begin()[t]; k < forest.node_begin()[t + 1]; ++k) {
        const auto node = static_cast<std::size_t>(k);
        if (forest.nodes()[node].is_leaf())
            CHECK(forest.gains()[node] == 0.0f);
        else
            gains.push_back(forest.gains()[node]);
    }
    return gains;
}

std::vector<float> stored_gains(const gbrl::oblivious_forest& forest, index_t tree) {
    const auto t = static_cast<std::size_t>(tree);
    return {forest.level_gains().begin() + forest.level_begin()[t],
            forest.level_gains().begin() + forest.level_begin()[t + 1]};
}

using ensembles = std::tuple<gbrl::ensemble<gbrl::greedy<gbrl::l2>>, gbrl::ensemble<gbrl::greedy<gbrl::cosine>>,
                             gbrl::ensemble<gbrl::oblivious<gbrl::l2>>, gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>>;

} // namespace

TEMPLATE_LIST_TEST_CASE("a grown tree records the training rows that reach each node and its split gains",
                        "[tree][growth_statistics]", ensembles) {
    gbrl::rng random(7);
    TestType model = model_settings_for_test<TestType>();
    for (int step = 0; step < 6; ++step) {
        const batch b = random_batch(random, 200 + 37 * step);
        model.step(b.numeric, b.strings, b.gradients);
        const index_t tree = model.n_trees() - 1;
        INFO("tree " << tree);
        const gbrl::code_matrix codes = model.categories().encode(b.strings, gbrl::unseen_category::unseen);
        REQUIRE(model.forest().has_statistics(tree));
        CHECK(stored_covers(model.forest(), tree) == routed_covers(model.forest(), tree, b.numeric, codes));
        const std::vector<float> gains = stored_gains(model.forest(), tree);
        CHECK(!gains.empty());
        for (const float gain : gains) CHECK(gain >= 0.0f); // a split is taken only at a non-negative gain
    }
}

TEMPLATE_LIST_TEST_CASE("growth statistics survive a save and load, and version 1 files load without them",
                        "[tree][growth_statistics][io]", ensembles) {
    gbrl::rng random(11);
    TestType model = model_settings_for_test<TestType>();
    for (int step = 0; step < 4; ++step) {
        const batch b = random_batch(random, 300);
        model.step(b.numeric, b.strings, b.gradients);
    }
    const nlohmann::json document = gbrl::to_json_document(model);
    CHECK(document["version"] == gbrl::k_model_file_version);
    const TestType reloaded = gbrl::from_json_document<TestType>(document);
    for (index_t t = 0; t < model.n_trees(); ++t) {
        CHECK(reloaded.forest().has_statistics(t));
        CHECK(stored_covers(reloaded.forest(), t) == stored_covers(model.forest(), t));
        CHECK(stored_gains(reloaded.forest(), t) == stored_gains(model.forest(), t));
    }

    // The same model as a version 1 file: the statistics' fields did not exist.
    TestType from_old = gbrl::from_json_document<TestType>(gbrl_test::version_one_document(model));
    const batch test = random_batch(random, 100);
    CHECK(gbrl_test::n_different(from_old.predict(test.numeric, test.strings),
                                 model.predict(test.numeric, test.strings)) == 0);
    for (index_t t = 0; t < from_old.n_trees(); ++t) {
        CHECK_FALSE(from_old.forest().has_statistics(t));
        for (const float cover : stored_covers(from_old.forest(), t)) CHECK(cover == gbrl::k_unrecorded_cover);
    }
    // Trees grown after loading record theirs; the old ones stay unrecorded, and the file says so.
    const batch more = random_batch(random, 300);
    from_old.step(more.numeric, more.strings, more.gradients);
    CHECK(from_old.forest().has_statistics(from_old.n_trees() - 1));
    CHECK_FALSE(from_old.forest().has_statistics(0));
    const TestType mixed = gbrl::from_json_document<TestType>(gbrl::to_json_document(from_old));
    CHECK(mixed.forest().has_statistics(mixed.n_trees() - 1));
    CHECK_FALSE(mixed.forest().has_statistics(0));

    // A version 2 file must hold them.
    nlohmann::json missing = document;
    missing["model"]["forest"].erase(document["model"]["forest"].contains("covers") ? "covers" : "leaf_covers");
    missing["checksum"] = gbrl::detail::checksum_of(missing["model"]);
    CHECK_THROWS_AS(gbrl::from_json_document<TestType>(missing), gbrl::model_file_error);
}

TEST_CASE("a tree appended with statistics of the wrong length is refused and the forest is unchanged",
          "[tree][growth_statistics]") {
    gbrl::greedy_forest forest(1, 2);
    gbrl::greedy_tree tree;
    tree.nodes.resize(3);
    tree.nodes[0].condition = {0, 0.5f, -1};
    tree.nodes[0].left = 1;
    tree.nodes[1].leaf = 0;
    tree.nodes[2].leaf = 1;
    tree.leaf_values = {1.0f, 2.0f};
    tree.covers = {10.0f, 4.0f};
    CHECK_THROWS_AS(forest.append(tree), gbrl::value_error);
    CHECK(forest.n_trees() == 0);
    CHECK(forest.covers().empty());
    tree.covers = {10.0f, 4.0f, 6.0f};
    tree.gains = {3.0f, 0.0f, 0.0f};
    forest.append(tree);
    CHECK(forest.has_statistics(0));
    tree.covers.clear();
    tree.gains.clear();
    forest.append(tree);
    CHECK_FALSE(forest.has_statistics(1));
    CHECK(forest.covers().size() == 6);
}
