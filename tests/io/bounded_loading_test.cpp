// Bounded, exact loading: files nested too deep, size fields past their limits, numbers their field
// cannot hold exactly and duplicate keys all fail with a model_file_error naming the file, before the
// parser recurses or anything large is allocated; files the library wrote still load bit for bit.

#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>

#include <algorithm>
#include <climits>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#if defined(__unix__)
#include <sys/resource.h>
#endif

#include "support/temporary_folder.hpp"
#include "support/test_support.hpp"

namespace {

using Catch::Contains;
using gbrl::index_t;
using gbrl_test::label;
using gbrl_test::n_different;

using greedy_l2 = gbrl::ensemble<gbrl::greedy<gbrl::l2>>;
using oblivious_cosine = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;
using bytes_t = std::vector<std::uint8_t>;

using gbrl_test::temporary_folder;

bytes_t read_bytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::filesystem::path write_bytes(const std::filesystem::path& path, const bytes_t& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    return path;
}

std::filesystem::path write_text(const std::filesystem::path& path, const std::string& text) {
    return write_bytes(path, bytes_t(text.begin(), text.end()));
}

/// Writes the document as JSON or CBOR.
std::filesystem::path write_document(const std::filesystem::path& path, const nlohmann::json& document, bool cbor) {
    return cbor ? write_bytes(path, nlohmann::json::to_cbor(document)) : write_text(path, document.dump());
}

/// Nesting depth of a document (arrays and objects; a scalar is 0). Recursive: used on saved files only.
int depth_of(const nlohmann::json& value) {
    if (!value.is_structured()) return 0;
    int deepest = 0;
    for (const nlohmann::json& child : value) deepest = std::max(deepest, depth_of(child));
    return deepest + 1;
}

/// A model with numeric and categorical features, two learning-rate slices and feature weights.
template <class Ensemble> Ensemble small_model(std::uint64_t seed) {
    gbrl::ensemble_settings s;
    s.n_outputs = 2;
    s.n_numeric = 2;
    s.n_categorical = 1;
    s.tree.max_depth = 3;
    s.tree.n_bins = 16;
    s.learning_rates = {{0, 1, {gbrl::schedule_kind::linear, 0.3, 0.05, 10}},
                        {1, 2, {gbrl::schedule_kind::constant, 0.1, 0.1, 0}}};
    s.feature_weights = {1.0, 0.5, 2.0};
    s.n_threads = 1;
    s.seed = 5;
    Ensemble model(s);
    gbrl::rng random(seed);
    const std::vector<std::string> words{"wall", "door", "key"};
    for (int step = 0; step < 6; ++step) {
        gbrl::row_matrix numeric(100, 2), gradients(100, 2);
        gbrl::string_matrix strings(100, 1);
        for (index_t i = 0; i < 100; ++i) {
            numeric(i, 0) = static_cast<float>(random.uniform());
            numeric(i, 1) = static_cast<float>(random.uniform() - 0.5);
            strings(i, 0) = words[static_cast<std::size_t>(random.below(3))];
            gradients(i, 0) = numeric(i, 0) + (strings(i, 0) == "key" ? 1.0f : 0.0f);
            gradients(i, 1) = numeric(i, 1) * numeric(i, 0);
        }
        model.step(numeric, strings, gradients);
    }
    return model;
}

/// The file's document with the model changed and the checksum recomputed, so only the change is
/// wrong (as in a hand-edited or hostile file).
template <class Ensemble>
nlohmann::json changed_document(const Ensemble& model, const std::function<void(nlohmann::json&)>& change) {
    nlohmann::json document = gbrl::to_json_document(model);
    change(document["model"]);
    document["checksum"] = gbrl::detail::checksum_of(document["model"]);
    return document;
}

/// The message of the model_file_error that loading path throws; fails the test on any other outcome.
template <class Ensemble> std::string load_failure(const std::filesystem::path& path) {
    try {
        (void)gbrl::load<Ensemble>(path);
    } catch (const gbrl::model_file_error& failure) {
        return failure.what();
    } catch (const std::exception& failure) {
        FAIL("not a model_file_error: " << failure.what());
    }
    FAIL("the file loaded");
    return {};
}

/// Bytes of CBOR nesting: a map {"model": [[[...null...]]]} with depth arrays of the given head byte
/// (0x81: an array of one item; 0x9F: an indefinite-length array, closed by 0xFF).
bytes_t deep_cbor(std::size_t depth, std::uint8_t head, bool closed = true) {
    bytes_t bytes{0xA1, 0x65, 'm', 'o', 'd', 'e', 'l'};
    bytes.insert(bytes.end(), depth, head);
    bytes.push_back(0xF6);
    if (head == 0x9F && closed) bytes.insert(bytes.end(), depth, 0xFF);
    return bytes;
}

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define GBRL_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define GBRL_TEST_SANITIZED 1
#endif
#endif

/// While alive, the process may map at most `headroom` bytes more than it has now, so a load that
/// tried to allocate gigabytes would fail with bad_alloc (surfaced as "out of memory") instead of
/// passing unnoticed on a large machine. Sanitizers reserve terabytes of shadow memory up front, so
/// under them (and off Linux) this does nothing.
class address_space_limit {
  public:
    explicit address_space_limit(std::size_t headroom) {
#if defined(__linux__) && !defined(GBRL_TEST_SANITIZED)
        std::ifstream statm("/proc/self/statm");
        std::size_t pages = 0;
        statm >> pages;
        if (pages == 0 || getrlimit(RLIMIT_AS, &saved_) != 0) return;
        rlimit limited = saved_;
        limited.rlim_cur = static_cast<rlim_t>(pages * 4096 + headroom);
        if (saved_.rlim_max != RLIM_INFINITY && limited.rlim_cur > saved_.rlim_max) return;
        active_ = setrlimit(RLIMIT_AS, &limited) == 0;
#else
        (void)headroom;
#endif
    }
    ~address_space_limit() {
#if defined(__linux__) && !defined(GBRL_TEST_SANITIZED)
        if (active_) setrlimit(RLIMIT_AS, &saved_);
#endif
    }
    address_space_limit(const address_space_limit&) = delete;
    address_space_limit& operator=(const address_space_limit&) = delete;

  private:
#if defined(__linux__) && !defined(GBRL_TEST_SANITIZED)
    rlimit saved_{};
#endif
    bool active_ = false;
};

} // namespace

TEMPLATE_TEST_CASE("model files the library saves are 6 levels deep and still load bit for bit",
                   "[io][model_file][bounded]", greedy_l2, oblivious_cosine) {
    const temporary_folder folder;
    const TestType model = small_model<TestType>(1);
    const nlohmann::json document = gbrl::to_json_document(model);
    // document, model, settings, learning_rates, a slice, its schedule: far inside the limit.
    CHECK(depth_of(document) == 6);
    CHECK(depth_of(document) < gbrl::k_max_file_nesting);
    gbrl::row_matrix numeric(50, 2);
    gbrl::string_matrix strings(50, 1);
    for (index_t i = 0; i < 50; ++i) {
        numeric(i, 0) = static_cast<float>(i) / 50.0f;
        numeric(i, 1) = static_cast<float>(i % 7) / 7.0f - 0.5f;
        strings(i, 0) = i % 3 == 0 ? "key" : (i % 3 == 1 ? "wall" : "lava");
    }
    const gbrl::row_matrix expected = model.predict(numeric, strings);
    for (const auto format : {gbrl::file_format::json, gbrl::file_format::cbor}) {
        const auto path = folder / (format == gbrl::file_format::json ? "model.json" : "model.cbor");
        gbrl::save(model, path, format);
        const TestType loaded = gbrl::load<TestType>(path);
        CHECK(loaded.settings() == gbrl_test::without_threads(model.settings()));
        CHECK(gbrl::to_json_document(loaded) == document);
        CHECK(n_different(loaded.predict(numeric, strings), expected) == 0);
        gbrl::save(loaded, folder / "again", format);
        CHECK(read_bytes(folder / "again") == read_bytes(path));
    }
}

TEST_CASE("deeply nested JSON and CBOR model files fail with model_file_error instead of overflowing the stack",
          "[io][model_file][bounded]") {
    // Without the limit each of these crashed: nlohmann's CBOR reader recurses per level, and a JSON
    // document parses iteratively but its checksum (to_cbor of "model") recurses.
    const temporary_folder folder;
    const std::size_t megabyte = 1 << 20;
    const std::string open(megabyte, '['), close(megabyte, ']');
    const auto json_path =
        write_text(folder / "deep.json",
                   R"({"format": "gbrl-model", "version": 2, "checksum": "0", "model": )" + open + close + "}");
    CHECK_THAT(load_failure<greedy_l2>(json_path), Contains("nested deeper than 64 levels"));
    CHECK_THAT(load_failure<greedy_l2>(write_text(folder / "unclosed.json", "{\"model\": " + open)),
               Contains("nested deeper than 64 levels"));
    std::string objects = "{\"format\": \"gbrl-model\", \"model\": ";
    for (int k = 0; k < 100000; ++k) objects += "{\"a\": ";
    CHECK_THAT(load_failure<greedy_l2>(write_text(folder / "objects.json", objects + "1" + std::string(100001, '}'))),
               Contains("nested deeper than 64 levels"));

    const std::size_t levels = 100 * 1024;
    for (const std::uint8_t head : {std::uint8_t{0x81}, std::uint8_t{0x9F}}) {
        INFO("CBOR array head " << int{head});
        CHECK_THAT(load_failure<greedy_l2>(write_bytes(folder / "deep.cbor", deep_cbor(levels, head))),
                   Contains("nested deeper than 64 levels"));
        CHECK_THAT(load_failure<greedy_l2>(write_bytes(folder / "cut.cbor", deep_cbor(levels, head, false))),
                   Contains("nested deeper than 64 levels"));
    }
    bytes_t maps{0xA1, 0x65, 'm', 'o', 'd', 'e', 'l'};
    for (std::size_t k = 0; k < levels; ++k) maps.insert(maps.end(), {0xA1, 0x61, 'a'});
    maps.push_back(0xF6);
    CHECK_THAT(load_failure<greedy_l2>(write_bytes(folder / "maps.cbor", maps)), Contains("nested deeper than 64"));
    // Tags are refused outright (a tag before each level would otherwise be one more recursion).
    bytes_t tagged{0xA1, 0x65, 'm', 'o', 'd', 'e', 'l'};
    for (std::size_t k = 0; k < levels; ++k) tagged.insert(tagged.end(), {0xC6, 0x81});
    tagged.push_back(0xF6);
    CHECK_THAT(load_failure<greedy_l2>(write_bytes(folder / "tagged.cbor", tagged)), Contains("cannot parse"));

    // The limit is exact: 64 levels parse (and fail later, on content), 65 do not.
    const auto nested = [](int depth) {
        return "{\"format\": \"gbrl-model\", \"x\": " + std::string(static_cast<std::size_t>(depth - 1), '[') +
               std::string(static_cast<std::size_t>(depth - 1), ']') + "}";
    };
    const std::string at_limit = load_failure<greedy_l2>(write_text(folder / "64.json", nested(64)));
    CHECK_THAT(at_limit, !Contains("nested deeper") && Contains("version"));
    CHECK_THAT(load_failure<greedy_l2>(write_text(folder / "65.json", nested(65))), Contains("nested deeper"));
    const std::string at_limit_cbor =
        load_failure<greedy_l2>(write_document(folder / "64.cbor", nlohmann::json::parse(nested(64)), true));
    CHECK_THAT(at_limit_cbor, !Contains("nested deeper") && Contains("version"));
}

TEMPLATE_TEST_CASE("a size field past its limit fails before anything is allocated for it", "[io][model_file][bounded]",
                   greedy_l2, oblivious_cosine) {
    const temporary_folder folder;
    const TestType model = small_model<TestType>(2);
    struct oversized {
        const char* what;
        std::function<void(nlohmann::json&)> change;
        const char* message;
    };
    const std::vector<oversized> cases{
        {"n_outputs 2e9", [](nlohmann::json& m) { m["settings"]["n_outputs"] = 2000000000; },
         "n_outputs must be at most"},
        {"n_outputs 65537", [](nlohmann::json& m) { m["settings"]["n_outputs"] = gbrl::k_max_outputs + 1; },
         "n_outputs must be at most"},
        {"n_numeric 2e9", [](nlohmann::json& m) { m["settings"]["n_numeric"] = 2000000000; },
         "at most 1048576 features"},
        {"n_numeric INT_MAX with a categorical feature",
         [](nlohmann::json& m) { m["settings"]["n_numeric"] = INT_MAX; }, "at most 1048576 features"},
        {"n_categorical 2e9", [](nlohmann::json& m) { m["settings"]["n_categorical"] = 2000000000; },
         "at most 1048576 features"},
        {"1,048,577 features in all",
         [](nlohmann::json& m) {
             m["settings"]["n_numeric"] = gbrl::k_max_features;
             m["settings"]["feature_weights"] = nlohmann::json::array();
         },
         "at most 1048576 features"},
        {"n_threads, not stored since version 3", [](nlohmann::json& m) { m["settings"]["n_threads"] = 100000; },
         "unknown member \"n_threads\""},
        {"n_bins 1e6", [](nlohmann::json& m) { m["settings"]["tree"]["n_bins"] = 1000000; }, "n_bins must be in"},
        {"max_depth 1000", [](nlohmann::json& m) { m["settings"]["tree"]["max_depth"] = 1000; }, "max_depth"},
        {"a slice ending at 2e9", [](nlohmann::json& m) { m["settings"]["learning_rates"][1]["end"] = 2000000000; },
         "learning-rate slice"},
    };
    for (const oversized& size : cases) {
        INFO(size.what);
        const auto path = write_document(folder / "oversized.json", changed_document(model, size.change), false);
        std::string message;
        {
            const address_space_limit limit(std::size_t{512} << 20); // the fields ask for 8 to 16 GB
            message = load_failure<TestType>(path);
        }
        CHECK_THAT(message, Contains(size.message) && !Contains("out of memory"));
    }
    // A tree that claims more nodes than any tree of depth 16 has is refused before its tables exist.
    if constexpr (std::is_same_v<typename TestType::forest_type, gbrl::greedy_forest>) {
        const auto document = changed_document(model, [](nlohmann::json& m) {
            auto& forest = m["forest"];
            const std::size_t extra = (std::size_t{2} << gbrl::k_max_tree_depth);
            for (const char* name : {"left", "leaf"}) forest[name].insert(forest[name].end(), extra, -1);
            for (const char* name : {"feature", "category"})
                forest["conditions"][name].insert(forest["conditions"][name].end(), extra, 0);
            forest["conditions"]["threshold"].insert(forest["conditions"]["threshold"].end(), extra, 0.0);
            for (const char* name : {"covers", "gains"}) forest[name].insert(forest[name].end(), extra, 0.0);
            for (std::size_t t = 1; t < forest["node_begin"].size(); ++t)
                forest["node_begin"][t] = forest["node_begin"][t].get<index_t>() + static_cast<index_t>(extra);
        });
        CHECK_THAT(load_failure<TestType>(write_document(folder / "huge-tree.cbor", document, true)),
                   Contains("more than a tree of depth 16 can have"));
    }
}

TEMPLATE_TEST_CASE("a number its field cannot hold exactly fails with model_file_error naming the field",
                   "[io][model_file][bounded]", greedy_l2, oblivious_cosine) {
    const temporary_folder folder;
    const TestType model = small_model<TestType>(3);
    const nlohmann::json document = gbrl::to_json_document(model);
    const int feature = document["model"]["forest"]["conditions"]["feature"][0].get<int>();
    struct inexact {
        const char* what;
        std::function<void(nlohmann::json&)> change;
        const char* field;
    };
    const std::vector<inexact> cases{
        {"a feature index of 2^32 + k",
         [=](nlohmann::json& m) { m["forest"]["conditions"]["feature"][0] = (std::int64_t{1} << 32) + feature; },
         "\"feature\"[0]"},
        {"a category of -2^31 - 1",
         [](nlohmann::json& m) { m["forest"]["conditions"]["category"][0] = std::int64_t{INT_MIN} - 1; },
         "\"category\"[0]"},
        {"n_outputs 2.0", [](nlohmann::json& m) { m["settings"]["n_outputs"] = 2.0; }, "\"n_outputs\""},
        {"n_outputs 2.5", [](nlohmann::json& m) { m["settings"]["n_outputs"] = 2.5; }, "\"n_outputs\""},
        {"n_outputs true", [](nlohmann::json& m) { m["settings"]["n_outputs"] = true; }, "\"n_outputs\""},
        {"a seed of -1", [](nlohmann::json& m) { m["settings"]["seed"] = -1; }, "\"seed\""},
        {"n_trees 1.5", [](nlohmann::json& m) { m["settings"]["learning_rates"][0]["schedule"]["n_trees"] = 1.5; },
         "\"n_trees\""},
        {"a slice end of 2^32 + 2",
         [](nlohmann::json& m) { m["settings"]["learning_rates"][1]["end"] = (std::int64_t{1} << 32) + 2; }, "\"end\""},
        {"min_data_in_leaf 1e30", [](nlohmann::json& m) { m["settings"]["tree"]["min_data_in_leaf"] = 1e30; },
         "\"min_data_in_leaf\""},
        {"a leaf offset of 1.5", [](nlohmann::json& m) { m["forest"]["leaf_begin"][1] = 1.5; }, "\"leaf_begin\"[1]"},
        {"a leaf value no float holds (0.1 as a double)",
         [](nlohmann::json& m) { m["forest"]["leaf_values"][0] = 0.1; }, "\"leaf_values\"[0]"},
        {"a threshold of 1e300", [](nlohmann::json& m) { m["forest"]["conditions"]["threshold"][0] = 1e300; },
         "\"threshold\"[0]"},
        {"a bias of 2^53 + 1 (an integer no float holds)",
         [](nlohmann::json& m) { m["bias"][0] = (std::int64_t{1} << 53) + 1; }, "\"bias\"[0]"},
        {"an unknown schedule kind",
         [](nlohmann::json& m) { m["settings"]["learning_rates"][0]["schedule"]["kind"] = "cosine"; }, "cosine"},
        {"an extra settings member", [](nlohmann::json& m) { m["settings"]["colour"] = "blue"; }, "colour"},
        {"a missing tree member", [](nlohmann::json& m) { m["settings"]["tree"].erase("n_bins"); }, "n_bins"},
    };
    for (const bool cbor : {false, true}) {
        for (const inexact& number : cases) {
            INFO(number.what << (cbor ? " (CBOR)" : " (JSON)"));
            const auto path = write_document(folder / "inexact", changed_document(model, number.change), cbor);
            CHECK_THAT(load_failure<TestType>(path), Contains(number.field));
        }
        nlohmann::json version = document;
        for (const nlohmann::json& value : {nlohmann::json(1.5), nlohmann::json(2.0), nlohmann::json(4294967298LL)}) {
            INFO("version " << value.dump());
            version["version"] = value;
            CHECK_THAT(load_failure<TestType>(write_document(folder / "version", version, cbor)),
                       Contains("\"version\""));
        }
    }
    // Integers where floats are expected are exact, so they load (an integral leaf value, say).
    const auto integral = changed_document(model, [](nlohmann::json& m) { m["bias"][0] = 3; });
    CHECK(gbrl::load<TestType>(write_document(folder / "integral.json", integral, false)).bias()[0] == 3.0f);
}

TEST_CASE("a duplicate key fails with model_file_error in JSON and in CBOR", "[io][model_file][bounded]") {
    // The DOM keeps the last of two equal keys, and the checksum, computed over the DOM, still matched.
    const temporary_folder folder;
    const greedy_l2 model = small_model<greedy_l2>(4);
    const std::string text = gbrl::to_json_document(model).dump();
    REQUIRE_NOTHROW(gbrl::load<greedy_l2>(write_text(folder / "model.json", text)));
    const auto replaced = [&](const std::string& from, const std::string& to) {
        const auto at = text.find(from);
        REQUIRE(at != std::string::npos);
        return text.substr(0, at) + to + text.substr(at + from.size());
    };
    CHECK_THAT(load_failure<greedy_l2>(
                   write_text(folder / "top.json", replaced("\"format\":", "\"format\":\"gbrl-model\",\"format\":"))),
               Contains("duplicate key \"format\"") && Contains("the top level"));
    CHECK_THAT(load_failure<greedy_l2>(write_text(
                   folder / "settings.json", replaced("\"n_categorical\":", "\"n_categorical\":2,\"n_categorical\":"))),
               Contains("duplicate key \"n_categorical\"") && Contains("/model/settings"));
    // An escaped spelling of the same key is the same key.
    CHECK_THAT(load_failure<greedy_l2>(
                   write_text(folder / "escaped.json", replaced("\"seed\":5", "\"seed\":5,\"se\\u0065d\":5"))),
               Contains("duplicate key \"seed\""));

    // CBOR: a document with a second key of the same length, then that key's bytes renamed.
    const auto cbor_with_duplicate = [&](const char* original, const char* twin) {
        nlohmann::json document = gbrl::to_json_document(model);
        nlohmann::json& object = document.contains(original) ? document : document["model"]["settings"];
        object[twin] = object[original];
        bytes_t bytes = nlohmann::json::to_cbor(document);
        const std::string from(twin), to(original);
        const auto at = std::search(bytes.begin(), bytes.end(), from.begin(), from.end());
        REQUIRE(at != bytes.end());
        std::copy(to.begin(), to.end(), at);
        return bytes;
    };
    CHECK_THAT(load_failure<greedy_l2>(write_bytes(folder / "top.cbor", cbor_with_duplicate("format", "formaz"))),
               Contains("duplicate key \"format\""));
    CHECK_THAT(load_failure<greedy_l2>(write_bytes(folder / "seed.cbor", cbor_with_duplicate("seed", "seez"))),
               Contains("duplicate key \"seed\"") && Contains("/model/settings"));
}

TEST_CASE("every model file failure names the file, out of memory included", "[io][model_file][bounded]") {
    const temporary_folder folder;
    const greedy_l2 model = small_model<greedy_l2>(5);
    nlohmann::json document = gbrl::to_json_document(model);
    const auto starts_with_path = [](const std::filesystem::path& path) {
        return Catch::Matchers::StartsWith(path.string() + ": ");
    };
    const auto missing = folder / "missing.json";
    CHECK_THAT(load_failure<greedy_l2>(missing), starts_with_path(missing));
    const auto garbage = write_text(folder / "garbage.json", "{\"format\": ");
    CHECK_THAT(load_failure<greedy_l2>(garbage), starts_with_path(garbage) && Contains("cannot parse"));
    const auto empty = write_text(folder / "empty.json", "");
    CHECK_THAT(load_failure<greedy_l2>(empty), starts_with_path(empty) && Contains("empty"));
    nlohmann::json damaged = document;
    damaged["model"]["bias"][0] = 0.5;
    for (const bool cbor : {false, true}) {
        const auto path = write_document(folder / (cbor ? "damaged.cbor" : "damaged.json"), damaged, cbor);
        CHECK_THAT(load_failure<greedy_l2>(path), starts_with_path(path) && Contains("checksum mismatch"));
    }
    const auto deep = write_bytes(folder / "deep.cbor", deep_cbor(100000, 0x81));
    CHECK_THAT(load_failure<greedy_l2>(deep), starts_with_path(deep) && Contains("nested deeper"));
    const auto oversized =
        write_document(folder / "oversized.json",
                       changed_document(model, [](nlohmann::json& m) { m["settings"]["n_outputs"] = 1e9; }), false);
    CHECK_THAT(load_failure<greedy_l2>(oversized), starts_with_path(oversized) && Contains("\"n_outputs\""));
    const auto wrong_type = write_document(folder / "wrong-type.json", document, false);
    CHECK_THAT(load_failure<oblivious_cosine>(wrong_type), starts_with_path(wrong_type) && Contains("learner"));

#if defined(__linux__) && !defined(GBRL_TEST_SANITIZED)
    // A model whose parsed document does not fit the memory allowed: std::bad_alloc, reported as a
    // model_file_error naming the file instead of escaping load().
    const greedy_l2 large = small_model<greedy_l2>(6);
    nlohmann::json big = gbrl::to_json_document(large);
    big["padding"] = std::vector<int>(4 << 20, 0); // 4 MB of CBOR, hundreds of MB as a DOM
    const auto path = write_document(folder / "large.cbor", big, true);
    std::string message;
    {
        const address_space_limit limit(std::size_t{32} << 20);
        message = load_failure<greedy_l2>(path);
    }
    CHECK_THAT(message, starts_with_path(path) && Contains("out of memory"));
#endif
}
