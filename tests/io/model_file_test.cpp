// Model files: JSON and CBOR round trips that keep predictions bit for bit, and damaged, foreign or
// inconsistent files that must fail with model_file_error (never another exception, never a crash).

#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>

#include <climits>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "support/temporary_folder.hpp"
#include "support/test_support.hpp"
#include "support/version_one_model.hpp"

namespace {

using gbrl::index_t;
using gbrl_test::label;
using gbrl_test::n_different;

using greedy_l2 = gbrl::ensemble<gbrl::greedy<gbrl::l2>>;
using greedy_cosine = gbrl::ensemble<gbrl::greedy<gbrl::cosine>>;
using greedy_l2_uniform = gbrl::ensemble<gbrl::greedy<gbrl::l2>, gbrl::uniform>;
using oblivious_cosine = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;

using gbrl_test::temporary_folder;

std::vector<std::uint8_t> read_bytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Each write goes to a new file: rewriting a truncated file makes some file systems flush it to disk
// on close, which would make the many small writes below slow.
void write_bytes(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes, std::size_t size) {
    std::filesystem::remove(path);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(size));
}

void write_text(const std::filesystem::path& path, const std::string& text) {
    std::filesystem::remove(path);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
}

struct observations {
    gbrl::row_matrix numeric;
    gbrl::string_matrix strings;
    gbrl::row_matrix gradients;
};

observations make_batch(gbrl::rng& random, index_t rows) {
    observations b{gbrl::row_matrix(rows, 3), gbrl::string_matrix(rows, 2), gbrl::row_matrix(rows, 3)};
    const std::vector<std::string> words{"door,yellow,locked", "wall", "key,blue", "empty", "goal"};
    for (index_t i = 0; i < rows; ++i) {
        for (int f = 0; f < 3; ++f) b.numeric(i, f) = static_cast<float>(4 * random.uniform() - 2);
        b.strings(i, 0) = words[static_cast<std::size_t>(random.below(5))];
        b.strings(i, 1) = label("mission ", random.below(3));
        for (int d = 0; d < 3; ++d)
            b.gradients(i, d) =
                static_cast<float>(std::cos(2.0 * b.numeric(i, d)) + (b.strings(i, 0) == "key,blue" ? 1.0 + d : 0.0) -
                                   (b.strings(i, 1) == "mission 1" ? 0.7 : 0.0) + 0.2 * random.uniform());
    }
    return b;
}

/// An ensemble with categorical features, a linear schedule, feature weights and a non-zero bias.
template <class Ensemble> Ensemble trained_model(std::uint64_t seed, int steps = 12) {
    gbrl::ensemble_settings s;
    s.n_outputs = 3;
    s.n_numeric = 3;
    s.n_categorical = 2;
    s.tree.max_depth = 4;
    s.tree.n_bins = 32;
    s.tree.min_data_in_leaf = 2;
    s.learning_rates = {{0, 2, {gbrl::schedule_kind::linear, 0.3, 0.05, 10}},
                        {2, 3, {gbrl::schedule_kind::constant, 0.1, 0.1, 0}}};
    s.feature_weights = {1.0, 0.5, 2.0, 1.0, 0.25};
    s.n_threads = 1;
    s.seed = 99;
    Ensemble model(s);
    gbrl::output_vector bias(3);
    bias << 0.1f, -2.0f, 3.5f;
    model.set_bias(bias);
    gbrl::rng random(seed);
    for (int k = 0; k < steps; ++k) {
        const observations b = make_batch(random, 300);
        model.step(b.numeric, b.strings, b.gradients);
    }
    return model;
}

/// Test observations with a few categories no model has seen.
observations test_batch() {
    gbrl::rng random(1234);
    observations b = make_batch(random, 400);
    b.strings(3, 0) = "lava";
    b.strings(4, 1) = "mission 99";
    return b;
}

template <class Ensemble> bool same_model(const Ensemble& a, const Ensemble& b) {
    if (!(gbrl_test::without_threads(a.settings()) == gbrl_test::without_threads(b.settings())) || a.bias() != b.bias())
        return false;
    if (a.categories().n_features() != b.categories().n_features()) return false;
    for (int c = 0; c < a.categories().n_features(); ++c)
        if (a.categories().names(c) != b.categories().names(c)) return false;
    return gbrl::to_json_document(a) == gbrl::to_json_document(b);
}

const char* format_name(gbrl::file_format format) { return format == gbrl::file_format::json ? "json" : "cbor"; }

/// Loads a file that must either fail with model_file_error or give the very same model; returns
/// whether it failed. Any other exception fails the test.
template <class Ensemble>
bool rejected_or_identical(const std::filesystem::path& path, const Ensemble& original, const observations& test,
                           const gbrl::row_matrix& expected) {
    try {
        const auto loaded = gbrl::load<Ensemble>(path);
        CHECK(loaded.settings() == gbrl_test::without_threads(original.settings()));
        CHECK(n_different(loaded.predict(test.numeric, test.strings), expected) == 0);
        return false;
    } catch (const gbrl::model_file_error&) {
        return true;
    } catch (const std::exception& failure) {
        FAIL("not a model_file_error: " << failure.what());
    } catch (...) {
        FAIL("an exception that is not a std::exception");
    }
    return true;
}

} // namespace

TEMPLATE_TEST_CASE("saving and loading keeps the model and its predictions bit for bit", "[io][model_file]", greedy_l2,
                   oblivious_cosine) {
    const temporary_folder folder;
    TestType model = trained_model<TestType>(7);
    const observations test = test_batch();
    const gbrl::row_matrix expected = model.predict(test.numeric, test.strings);
    for (const gbrl::file_format format : {gbrl::file_format::json, gbrl::file_format::cbor}) {
        INFO("format " << format_name(format));
        const auto path = folder / (std::string("model.") + format_name(format));
        gbrl::save(model, path, format);
        CHECK_FALSE(std::filesystem::exists(path.string() + ".tmp"));
        const std::vector<std::uint8_t> bytes = read_bytes(path);
        REQUIRE_FALSE(bytes.empty());
        CHECK((bytes.front() == '{') == (format == gbrl::file_format::json));

        TestType loaded = gbrl::load<TestType>(path);
        CHECK(loaded.settings() == gbrl_test::without_threads(model.settings()));
        CHECK(loaded.bias() == model.bias());
        CHECK(loaded.n_trees() == model.n_trees());
        CHECK(loaded.forest().leaf_values() == model.forest().leaf_values());
        CHECK(loaded.forest().leaf_begin() == model.forest().leaf_begin());
        for (int c = 0; c < 2; ++c) CHECK(loaded.categories().names(c) == model.categories().names(c));
        CHECK(same_model(loaded, model));
        CHECK(n_different(loaded.predict(test.numeric, test.strings), expected) == 0);
        for (index_t t : {0, 5, 10, 20})
            for (int d = 0; d < 3; ++d) CHECK(loaded.learning_rate(t, d) == model.learning_rate(t, d));

        // Saved again, the file is the same bytes; stepped on, the copy grows the same trees.
        const auto again = folder / (std::string("again.") + format_name(format));
        gbrl::save(loaded, again, format);
        CHECK(read_bytes(again) == bytes);
        TestType original = model;
        gbrl::rng random(99);
        for (int k = 0; k < 3; ++k) {
            const observations b = make_batch(random, 200);
            original.step(b.numeric, b.strings, b.gradients);
            loaded.step(b.numeric, b.strings, b.gradients);
        }
        CHECK(n_different(loaded.predict(test.numeric, test.strings), original.predict(test.numeric, test.strings)) ==
              0);
        CHECK(n_different(loaded.predict(test.numeric, test.strings), expected) > 0);
    }
    CHECK(read_bytes(folder / "model.cbor").size() < read_bytes(folder / "model.json").size());
    // A folder that does not exist cannot be written to.
    CHECK_THROWS_AS(gbrl::save(model, folder / "no-such-folder" / "model.json"), gbrl::model_file_error);
    // Saving over an existing file replaces it.
    const TestType other = trained_model<TestType>(8, 3);
    gbrl::save(other, folder / "model.json");
    CHECK(gbrl::load<TestType>(folder / "model.json").n_trees() == 3);
}

TEMPLATE_TEST_CASE("a truncated model file fails with model_file_error", "[io][model_file][damaged]", greedy_l2,
                   oblivious_cosine) {
    const temporary_folder folder;
    const TestType model = trained_model<TestType>(11);
    gbrl::rng random(12);
    for (const gbrl::file_format format : {gbrl::file_format::json, gbrl::file_format::cbor}) {
        INFO("format " << format_name(format));
        gbrl::save(model, folder / "whole", format);
        const std::vector<std::uint8_t> bytes = read_bytes(folder / "whole");
        REQUIRE(bytes.size() > 1000);
        std::vector<std::size_t> sizes{0, 1, 2, bytes.size() / 2, bytes.size() - 2, bytes.size() - 1};
        for (int k = 0; k < 120; ++k) sizes.push_back(static_cast<std::size_t>(random.below(bytes.size())));
        for (const std::size_t size : sizes) {
            INFO("truncated to " << size << " of " << bytes.size() << " bytes");
            write_bytes(folder / "cut", bytes, size);
            CHECK_THROWS_AS(gbrl::load<TestType>(folder / "cut"), gbrl::model_file_error);
        }
    }
}

TEMPLATE_TEST_CASE("a model file with flipped bytes fails cleanly or loads the same model", "[io][model_file][damaged]",
                   greedy_l2, oblivious_cosine) {
    const temporary_folder folder;
    const TestType model = trained_model<TestType>(13);
    const observations test = test_batch();
    const gbrl::row_matrix expected = model.predict(test.numeric, test.strings);
    gbrl::rng random(14);
    for (const gbrl::file_format format : {gbrl::file_format::json, gbrl::file_format::cbor}) {
        INFO("format " << format_name(format));
        gbrl::save(model, folder / "whole", format);
        const std::vector<std::uint8_t> bytes = read_bytes(folder / "whole");
        const int trials = 250;
        int rejected = 0;
        for (int trial = 0; trial < trials; ++trial) {
            std::vector<std::uint8_t> damaged = bytes;
            const int flips = 1 + static_cast<int>(random.below(3));
            std::string where;
            for (int k = 0; k < flips; ++k) {
                const auto at = static_cast<std::size_t>(random.below(damaged.size()));
                damaged[at] ^= static_cast<std::uint8_t>(1 + random.below(255));
                where += label(" ", at);
            }
            INFO("trial " << trial << ", bytes changed at" << where);
            write_bytes(folder / "damaged", damaged, damaged.size());
            rejected += rejected_or_identical(folder / "damaged", model, test, expected) ? 1 : 0;
        }
        CHECK(rejected > trials * 9 / 10);
    }
}

TEST_CASE("a wrong version, format or model type fails with model_file_error", "[io][model_file][foreign]") {
    using Catch::Contains;
    const temporary_folder folder;
    const greedy_l2 model = trained_model<greedy_l2>(15, 3);
    gbrl::save(model, folder / "model.json");
    const nlohmann::json document = nlohmann::json::parse(read_bytes(folder / "model.json"));
    REQUIRE_NOTHROW(gbrl::from_json_document<greedy_l2>(document));

    const auto write_document = [&](const nlohmann::json& changed, gbrl::file_format format) {
        const auto path = folder / "changed";
        if (format == gbrl::file_format::json) {
            write_text(path, changed.dump());
        } else {
            const std::vector<std::uint8_t> bytes = nlohmann::json::to_cbor(changed);
            write_bytes(path, bytes, bytes.size());
        }
        return path;
    };
    for (const gbrl::file_format format : {gbrl::file_format::json, gbrl::file_format::cbor}) {
        INFO("format " << format_name(format));
        nlohmann::json version = document;
        version["version"] = gbrl::k_model_file_version + 1;
        CHECK_THROWS_AS(gbrl::load<greedy_l2>(write_document(version, format)), gbrl::model_file_error);
        CHECK_THROWS_WITH(gbrl::load<greedy_l2>(write_document(version, format)), Contains("version 4"));
        version["version"] = 0;
        CHECK_THROWS_WITH(gbrl::load<greedy_l2>(write_document(version, format)), Contains("version 0"));
        version["version"] = "1";
        CHECK_THROWS_AS(gbrl::load<greedy_l2>(write_document(version, format)), gbrl::model_file_error);
        version.erase("version");
        CHECK_THROWS_WITH(gbrl::load<greedy_l2>(write_document(version, format)), Contains("version"));

        nlohmann::json foreign = document;
        foreign["format"] = "xgboost-model";
        CHECK_THROWS_AS(gbrl::load<greedy_l2>(write_document(foreign, format)), gbrl::model_file_error);
        CHECK_THROWS_WITH(gbrl::load<greedy_l2>(write_document(foreign, format)), Contains("xgboost-model"));
        foreign["format"] = 17;
        CHECK_THROWS_AS(gbrl::load<greedy_l2>(write_document(foreign, format)), gbrl::model_file_error);
    }

    // Another learner, criterion or generator than the ensemble type's.
    const oblivious_cosine symmetric = trained_model<oblivious_cosine>(16, 3);
    gbrl::save(symmetric, folder / "oblivious.json");
    gbrl::save(symmetric, folder / "oblivious.cbor", gbrl::file_format::cbor);
    CHECK_THROWS_AS(gbrl::load<greedy_l2>(folder / "oblivious.json"), gbrl::model_file_error);
    CHECK_THROWS_WITH(gbrl::load<greedy_l2>(folder / "oblivious.json"), Contains("learner"));
    CHECK_THROWS_AS(gbrl::load<greedy_l2>(folder / "oblivious.cbor"), gbrl::model_file_error);
    CHECK_THROWS_WITH(gbrl::load<greedy_cosine>(folder / "model.json"), Contains("criterion"));
    CHECK_THROWS_AS(gbrl::load<greedy_cosine>(folder / "model.json"), gbrl::model_file_error);
    CHECK_THROWS_WITH(gbrl::load<greedy_l2_uniform>(folder / "model.json"), Contains("generator"));
    CHECK_THROWS_AS(gbrl::load<greedy_l2_uniform>(folder / "model.json"), gbrl::model_file_error);
    CHECK_NOTHROW(gbrl::load<oblivious_cosine>(folder / "oblivious.cbor"));
}

TEST_CASE("an empty, missing or non-model file fails with model_file_error", "[io][model_file][foreign]") {
    using Catch::Contains;
    const temporary_folder folder;
    write_text(folder / "empty", "");
    CHECK_THROWS_AS(gbrl::load<greedy_l2>(folder / "empty"), gbrl::model_file_error);
    CHECK_THROWS_WITH(gbrl::load<greedy_l2>(folder / "empty"), Contains("empty"));
    CHECK_THROWS_AS(gbrl::load<greedy_l2>(folder / "does-not-exist.json"), gbrl::model_file_error);
    CHECK_THROWS_WITH(gbrl::load<greedy_l2>(folder / "does-not-exist.json"), Contains("does-not-exist.json"));
    CHECK_THROWS_AS(gbrl::load<greedy_l2>(folder.path()), gbrl::model_file_error); // a folder

    const std::vector<std::string> not_models{
        R"({"hello": "world"})",
        R"([1, 2, 3])",
        "42",
        R"("gbrl-model")",
        "null",
        "true",
        " {\"format\": \"gbrl-model\"}",
        R"({"format": "gbrl-model", "version": 1})",
        R"({"format": "gbrl-model", "version": 1, "checksum": "0000000000000000", "model": {}})",
        R"({"format": "gbrl-model", "version": 1, "checksum": 5, "model": []})",
        R"({"format": "gbrl-model", "version": 1, "checksum": "0", "model": {"learner": "greedy"}})",
        "this is not json at all",
        "{",
    };
    for (const std::string& text : not_models) {
        INFO(text);
        write_text(folder / "other.json", text);
        CHECK_THROWS_AS(gbrl::load<greedy_l2>(folder / "other.json"), gbrl::model_file_error);
    }
    // The same documents in CBOR.
    for (const std::string& text : not_models) {
        const nlohmann::json parsed = nlohmann::json::parse(text, nullptr, false);
        if (parsed.is_discarded()) continue;
        INFO("CBOR of " << text);
        const std::vector<std::uint8_t> bytes = nlohmann::json::to_cbor(parsed);
        write_bytes(folder / "other.cbor", bytes, bytes.size());
        CHECK_THROWS_AS(gbrl::load<greedy_l2>(folder / "other.cbor"), gbrl::model_file_error);
    }
}

TEMPLATE_TEST_CASE("a file whose checksum matches but whose content is inconsistent fails with model_file_error",
                   "[io][model_file][foreign]", greedy_l2, oblivious_cosine) {
    // Hand-edited or foreign files carry a correct checksum; loading must still check every part.
    const temporary_folder folder;
    const TestType model = trained_model<TestType>(17, 4);
    const nlohmann::json document = gbrl::to_json_document(model);
    const auto load_changed = [&](const auto& change) {
        nlohmann::json changed = document;
        change(changed["model"]);
        changed["checksum"] = gbrl::detail::checksum_of(changed["model"]);
        write_text(folder / "changed.json", changed.dump());
        return gbrl::load<TestType>(folder / "changed.json");
    };
    REQUIRE_NOTHROW(load_changed([](nlohmann::json&) {}));
    const bool greedy = std::is_same_v<typename TestType::forest_type, gbrl::greedy_forest>;
    const char* offsets = greedy ? "node_begin" : "level_begin";

    const std::vector<std::pair<std::string, std::function<void(nlohmann::json&)>>> changes{
        {"max_depth 0", [](nlohmann::json& m) { m["settings"]["tree"]["max_depth"] = 0; }},
        {"an extra settings member", [](nlohmann::json& m) { m["settings"]["colour"] = "blue"; }},
        {"a missing settings member", [](nlohmann::json& m) { m["settings"].erase("seed"); }},
        {"n_threads, which version 3 does not store", [](nlohmann::json& m) { m["settings"]["n_threads"] = 1; }},
        {"a mistyped settings member", [](nlohmann::json& m) { m["settings"]["n_outputs"] = "three"; }},
        {"an unknown schedule",
         [](nlohmann::json& m) { m["settings"]["learning_rates"][0]["schedule"]["kind"] = "cosine"; }},
        {"overlapping slices", [](nlohmann::json& m) { m["settings"]["learning_rates"][1]["begin"] = 1; }},
        {"a short bias", [](nlohmann::json& m) { m["bias"].erase(2); }},
        {"a null bias entry", [](nlohmann::json& m) { m["bias"][1] = nullptr; }},
        {"a bias that is no array", [](nlohmann::json& m) { m["bias"] = 1.5; }},
        {"duplicate categories", [](nlohmann::json& m) { m["categories"][0].push_back(m["categories"][0][0]); }},
        {"too few category tables", [](nlohmann::json& m) { m["categories"].erase(1); }},
        {"no forest", [](nlohmann::json& m) { m.erase("forest"); }},
        {"a missing leaf value", [](nlohmann::json& m) { m["forest"]["leaf_values"].erase(0); }},
        {"a leaf value that is a string", [](nlohmann::json& m) { m["forest"]["leaf_values"][0] = "0.5"; }},
        {"an extra leaf value",
         [](nlohmann::json& m) {
             m["forest"]["leaf_values"].push_back(0.5);
             m["forest"]["leaf_begin"].back() = m["forest"]["leaf_begin"].back().get<index_t>() + 1;
         }},
        {"decreasing offsets", [=](nlohmann::json& m) { m["forest"][offsets][1] = -1; }},
        {"offsets past the end",
         [=](nlohmann::json& m) { m["forest"][offsets].back() = m["forest"][offsets].back().get<index_t>() + 1; }},
        {"offsets and leaf offsets of different lengths",
         [=](nlohmann::json& m) { m["forest"]["leaf_begin"].erase(1); }},
        {"a feature outside the model", [](nlohmann::json& m) { m["forest"]["conditions"]["feature"][0] = 5; }},
        {"a negative feature", [](nlohmann::json& m) { m["forest"]["conditions"]["feature"][0] = -1; }},
        {"condition arrays of different lengths",
         [](nlohmann::json& m) { m["forest"]["conditions"]["threshold"].erase(0); }},
        {"no covers", [=](nlohmann::json& m) { m["forest"].erase(greedy ? "covers" : "leaf_covers"); }},
        {"a missing cover", [=](nlohmann::json& m) { m["forest"][greedy ? "covers" : "leaf_covers"].erase(0); }},
        {"a negative cover", [=](nlohmann::json& m) { m["forest"][greedy ? "covers" : "leaf_covers"][1] = -3.0; }},
        {"a cover marked unrecorded in a recorded tree",
         [=](nlohmann::json& m) { m["forest"][greedy ? "covers" : "leaf_covers"][1] = gbrl::k_unrecorded_cover; }},
        {"a missing gain", [=](nlohmann::json& m) { m["forest"][greedy ? "gains" : "level_gains"].erase(0); }},
        {"a gain that is a string",
         [=](nlohmann::json& m) { m["forest"][greedy ? "gains" : "level_gains"][0] = "large"; }},
    };
    for (const auto& [what, change] : changes) {
        INFO(what);
        CHECK_THROWS_AS(load_changed(change), gbrl::model_file_error);
    }
    if (greedy) // an inner node's cover is the sum of its children's
        CHECK_THROWS_WITH(load_changed([](nlohmann::json& m) { m["forest"]["covers"][0] = 1e6; }),
                          Catch::Matchers::Contains("but its children"));

    // A categorical split on a code the dictionary does not have.
    const auto conditions = document["model"]["forest"]["conditions"];
    const auto features = conditions["feature"].get<std::vector<int>>();
    std::size_t categorical = features.size();
    for (std::size_t k = 0; k < features.size() && categorical == features.size(); ++k)
        if (features[k] >= 3 && (!greedy || document["model"]["forest"]["leaf"][k] == -1)) categorical = k;
    REQUIRE(categorical < features.size());
    const int n_codes = static_cast<int>(document["model"]["categories"][features[categorical] - 3].size());
    CHECK_THROWS_AS(
        load_changed([&](nlohmann::json& m) { m["forest"]["conditions"]["category"][categorical] = n_codes; }),
        gbrl::model_file_error);
    CHECK_THROWS_AS(load_changed([&](nlohmann::json& m) { m["forest"]["conditions"]["category"][categorical] = -1; }),
                    gbrl::model_file_error);

    if constexpr (std::is_same_v<typename TestType::forest_type, gbrl::greedy_forest>) {
        const auto set_root = [&](const char* field, int value) {
            return [=](nlohmann::json& m) { m["forest"][field][0] = value; };
        };
        CHECK_THROWS_AS(load_changed(set_root("left", 0)), gbrl::model_file_error);       // a loop
        CHECK_THROWS_AS(load_changed(set_root("left", 100000)), gbrl::model_file_error);  // outside the tree
        CHECK_THROWS_AS(load_changed(set_root("left", INT_MAX)), gbrl::model_file_error); // left + 1 overflows
        CHECK_THROWS_AS(load_changed(set_root("left", INT_MIN)), gbrl::model_file_error);
        CHECK_THROWS_AS(load_changed(set_root("leaf", 3)), gbrl::model_file_error); // inner node with a leaf index
        CHECK_THROWS_AS(load_changed(set_root("leaf", 0)), gbrl::model_file_error); // the root a leaf: unreached nodes
    } else {
        // A tree claiming 20 levels.
        CHECK_THROWS_AS(
            load_changed([](nlohmann::json& m) {
                auto& begin = m["forest"]["level_begin"];
                for (std::size_t t = 1; t < begin.size(); ++t) begin[t] = begin[t].get<index_t>() + 20;
                for (int k = 0; k < 20; ++k) {
                    m["forest"]["conditions"]["feature"].insert(m["forest"]["conditions"]["feature"].begin(), 0);
                    m["forest"]["conditions"]["threshold"].insert(m["forest"]["conditions"]["threshold"].begin(), 0.0);
                    m["forest"]["conditions"]["category"].insert(m["forest"]["conditions"]["category"].begin(), -1);
                }
            }),
            gbrl::model_file_error);
    }
}

TEST_CASE("model files do not store n_threads: a loaded model uses all threads, whatever its saver used",
          "[io][model_file]") {
    using Catch::Contains;
    const temporary_folder folder;
    const greedy_l2 model = trained_model<greedy_l2>(5);
    REQUIRE(model.settings().n_threads == 1);
    const nlohmann::json document = gbrl::to_json_document(model);
    CHECK(document["version"] == 3);
    CHECK_FALSE(document["model"]["settings"].contains("n_threads"));
    gbrl::save(model, folder / "model.json");
    greedy_l2 loaded = gbrl::load<greedy_l2>(folder / "model.json");
    CHECK(loaded.settings().n_threads == 0);
    loaded.set_n_threads(2);
    CHECK(loaded.settings().n_threads == 2);
    CHECK_THROWS_AS(loaded.set_n_threads(-1), gbrl::value_error);
    CHECK_THROWS_WITH(loaded.set_n_threads(gbrl::k_max_threads + 1), Contains("n_threads must be in [0, 1024]"));
    const observations test = test_batch();
    CHECK(n_different(loaded.predict(test.numeric, test.strings), model.predict(test.numeric, test.strings)) == 0);

    // Versions 1 and 2 stored it: the value is checked like any field, then dropped.
    for (const bool version_one : {false, true}) {
        INFO("version " << (version_one ? 1 : 2));
        nlohmann::json old =
            version_one ? gbrl_test::version_one_document(model) : gbrl_test::version_two_document(model);
        REQUIRE(old["model"]["settings"]["n_threads"] == 1);
        const greedy_l2 from_old = gbrl::from_json_document<greedy_l2>(old);
        CHECK(from_old.settings() == gbrl_test::without_threads(model.settings()));
        CHECK(n_different(from_old.predict(test.numeric, test.strings), model.predict(test.numeric, test.strings)) ==
              0);
        for (const int bad : {100000, -1}) {
            old["model"]["settings"]["n_threads"] = bad;
            old["checksum"] = gbrl::detail::checksum_of(old["model"]);
            CHECK_THROWS_AS(gbrl::from_json_document<greedy_l2>(old), gbrl::model_file_error);
            CHECK_THROWS_WITH(gbrl::from_json_document<greedy_l2>(old), Contains("n_threads must be"));
        }
        old["model"]["settings"].erase("n_threads");
        old["checksum"] = gbrl::detail::checksum_of(old["model"]);
        CHECK_THROWS_WITH(gbrl::from_json_document<greedy_l2>(old), Contains("has no member \"n_threads\""));
    }
}
