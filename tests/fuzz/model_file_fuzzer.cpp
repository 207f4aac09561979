// libFuzzer target for model files, built twice: GBRL_FUZZ_CBOR=0 (JSON) and 1 (CBOR).
//
// Input: one mode byte, then the file. Bit 0 of the mode picks the ensemble type (greedy or
// oblivious). Bit 1 "reseals" the file: a file that parses gets its checksum recomputed before it is
// saved and loaded, so mutations reach the structural checks behind the checksum instead of all
// stopping at "checksum mismatch". Either way the bytes go through gbrl::load from a real file, the
// path users take; the input passes when it loads or throws a gbrl::error.

#include "fuzz_support.hpp"

#ifndef GBRL_FUZZ_CBOR
#error "GBRL_FUZZ_CBOR must be 0 (JSON model files) or 1 (CBOR model files)"
#endif

namespace {

constexpr bool k_cbor = GBRL_FUZZ_CBOR != 0;

/// The file with its checksum made to match its model, when it parses as a model-like document;
/// otherwise the file as it was.
gbrl_fuzz::bytes_t resealed(std::span<const std::uint8_t> file) {
    nlohmann::json document;
    try {
        document = gbrl::parse_model_bytes(file);
    } catch (const gbrl::error&) {
        return {file.begin(), file.end()};
    }
    if (document.is_object() && document.contains("model"))
        document["checksum"] = gbrl::detail::checksum_of(document["model"]);
    if (k_cbor) return nlohmann::json::to_cbor(document);
    // A CBOR input (the JSON fuzzer is fed those too) may hold strings that are not UTF-8, which
    // dump() refuses; replacing them still yields a file to load.
    const std::string text = document.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    return {text.begin(), text.end()};
}

template <class Ensemble> void load_and_use(const std::filesystem::path& path) {
    const Ensemble model = gbrl::load<Ensemble>(path);
    // A loaded model must be usable: predict one row of zeros (and of the first category).
    gbrl::row_matrix numeric = gbrl::row_matrix::Zero(1, model.settings().n_numeric);
    gbrl::string_matrix strings(1, model.settings().n_categorical);
    for (int c = 0; c < model.settings().n_categorical; ++c)
        strings(0, c) = model.categories().size(c) > 0 ? model.categories().names(c).front() : std::string("x");
    (void)model.predict(numeric, strings);
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const gbrl_fuzz::split_input input = gbrl_fuzz::split(data, size);
    const std::uint8_t mode = input.mode;
    const std::span<const std::uint8_t> file = input.rest;
    const gbrl_fuzz::bytes_t bytes = (mode & 2) != 0 ? resealed(file) : gbrl_fuzz::bytes_t(file.begin(), file.end());
    const auto path =
        gbrl_fuzz::scratch_folder(k_cbor ? "model-cbor" : "model-json") / (k_cbor ? "model.cbor" : "model.json");
    gbrl_fuzz::write_bytes(path, bytes);
    gbrl_fuzz::expect_library_outcome([&] {
        if ((mode & 1) == 0)
            load_and_use<gbrl_fuzz::greedy_ensemble>(path);
        else
            load_and_use<gbrl_fuzz::oblivious_ensemble>(path);
    });
    return 0;
}
