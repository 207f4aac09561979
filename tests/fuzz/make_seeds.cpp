// Writes the fuzzers' seed corpora from the library's own saves, at build time (nothing binary is
// committed): real model files of each ensemble type in JSON and CBOR, a real checkpoint's manifest
// and trainer part, and files nested far past the loader's depth limit, which once overflowed the
// parser's stack. Each seed starts with the mode byte its fuzzer reads (see the fuzzers' headers).
//
// Usage: gbrl_fuzz_make_seeds <output folder>; writes model_json/, model_cbor/ and checkpoint/ in it.

#include "checkpoint_setup.hpp"

#include <iostream>
#include <string>

namespace {

using gbrl::index_t;
using gbrl_fuzz::bytes_t;

/// A small model with numeric and categorical features, two learning-rate slices and feature
/// weights: the fields a loader must check, in a few hundred bytes per tree.
template <class Ensemble> Ensemble small_model(int n_steps) {
    gbrl::ensemble_settings s;
    s.n_outputs = 2;
    s.n_numeric = 2;
    s.n_categorical = 1;
    s.tree.max_depth = 2;
    s.tree.n_bins = 8;
    s.learning_rates = {{0, 1, {gbrl::schedule_kind::linear, 0.3, 0.05, 10}},
                        {1, 2, {gbrl::schedule_kind::constant, 0.1, 0.1, 0}}};
    s.feature_weights = {1.0, 0.5, 2.0};
    s.n_threads = 1;
    s.seed = 5;
    Ensemble model(s);
    gbrl::rng random(11);
    const std::vector<std::string> words{"wall", "door", "key"};
    for (int step = 0; step < n_steps; ++step) {
        gbrl::row_matrix numeric(64, 2), gradients(64, 2);
        gbrl::string_matrix strings(64, 1);
        for (index_t i = 0; i < 64; ++i) {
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

void write_seed(const std::filesystem::path& path, std::uint8_t mode, const bytes_t& file) {
    bytes_t seed{mode};
    seed.insert(seed.end(), file.begin(), file.end());
    gbrl_fuzz::write_bytes(path, seed);
}

bytes_t text_bytes(const std::string& text) { return {text.begin(), text.end()}; }

constexpr int k_deep = 5000; // far past k_max_file_nesting (64), small enough to keep the corpus light

/// JSON nested k_deep levels: arrays, and objects under a model's "model" key.
bytes_t deep_json_arrays() { return text_bytes(std::string(k_deep, '[') + std::string(k_deep, ']')); }
bytes_t deep_json_model() {
    std::string text = R"({"format":"gbrl-model","version":2,"checksum":"0","model":)";
    for (int k = 0; k < k_deep; ++k) text += R"({"a":)";
    text += "0" + std::string(k_deep, '}') + "}";
    return text_bytes(text);
}
/// CBOR nested k_deep levels: one-element arrays (0x81), and one-entry maps {"a": ...} (0xA1 0x61 'a').
bytes_t deep_cbor_arrays() {
    bytes_t bytes(k_deep, 0x81);
    bytes.push_back(0x00);
    return bytes;
}
bytes_t deep_cbor_maps() {
    bytes_t bytes;
    for (int k = 0; k < k_deep; ++k) bytes.insert(bytes.end(), {0xA1, 0x61, 'a'});
    bytes.push_back(0x00);
    return bytes;
}

template <class Ensemble>
void write_model_seeds(const std::filesystem::path& out, const char* name, std::uint8_t type) {
    for (const int n_steps : {0, 3}) {
        const nlohmann::json document = gbrl::to_json_document(small_model<Ensemble>(n_steps));
        const std::string stem = std::string(name) + "-" + std::to_string(n_steps) + "-trees";
        const std::uint8_t reseal = 2;
        write_seed(out / "model_json" / (stem + ".json"), type, text_bytes(document.dump()));
        write_seed(out / "model_json" / (stem + "-resealed.json"), type | reseal, text_bytes(document.dump(1)));
        write_seed(out / "model_cbor" / (stem + ".cbor"), type, nlohmann::json::to_cbor(document));
        write_seed(out / "model_cbor" / (stem + "-resealed.cbor"), type | reseal, nlohmann::json::to_cbor(document));
    }
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::cerr << "usage: gbrl_fuzz_make_seeds <output folder>\n";
        return 2;
    }
    const std::filesystem::path out = argv[1];
    for (const char* folder : {"model_json", "model_cbor", "checkpoint"})
        std::filesystem::create_directories(out / folder);

    write_model_seeds<gbrl_fuzz::greedy_ensemble>(out, "greedy", 0);
    write_model_seeds<gbrl_fuzz::oblivious_ensemble>(out, "oblivious", 1);
    write_seed(out / "model_json" / "deep-arrays.json", 0, deep_json_arrays());
    write_seed(out / "model_json" / "deep-model.json", 3, deep_json_model());
    write_seed(out / "model_cbor" / "deep-arrays.cbor", 0, deep_cbor_arrays());
    write_seed(out / "model_cbor" / "deep-maps.cbor", 3, deep_cbor_maps());

    const auto scratch = out / "checkpoint-scratch";
    const gbrl_fuzz::template_checkpoint t = gbrl_fuzz::make_template_checkpoint(scratch);
    std::filesystem::remove_all(scratch);
    write_seed(out / "checkpoint" / "manifest.json", 0, t.manifest_file);
    write_seed(out / "checkpoint" / "trainer.cbor", 1, t.trainer);
    write_seed(out / "checkpoint" / "trainer-resealed.cbor", 2, t.trainer);
    write_seed(out / "checkpoint" / "trainer-old-layout.cbor", 3, t.trainer);
    write_seed(out / "checkpoint" / "deep-manifest.json", 0, deep_json_arrays());
    write_seed(out / "checkpoint" / "deep-trainer.cbor", 1, deep_cbor_maps());
    write_seed(out / "checkpoint" / "deep-trainer-old-layout.cbor", 3, deep_cbor_arrays());
    return 0;
}
