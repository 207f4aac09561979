#pragma once
// Saving and loading ensembles as versioned JSON or CBOR (nlohmann's binary form of the same tree).
//
// A file is {"format": "gbrl-model", "version": 2, "checksum": "<hex>", "model": {...}}, where the
// checksum is FNV-1a 64 over the CBOR encoding of "model". Loading checks the format, the version,
// the checksum, that the file's learner, criterion, generator and leaf rule are the ensemble type's,
// and then every array of the forest; any failure is a model_file_error. docs/file-format.md lists
// the fields and the limits loading enforces (nesting, sizes, exact numbers, unique keys).

#include "gbrl/boosting/ensemble.hpp"
#include "gbrl/io/detail/bounded_parse.hpp"
#include "gbrl/io/detail/checksum.hpp"
#include "gbrl/io/detail/json_reading.hpp"
#include "gbrl/io/detail/settings_reading.hpp"
#include "gbrl/io/durable_file.hpp"
#include "gbrl/io/forest_json.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <new>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace gbrl {

/// Version 2 added the trees' growth statistics (covers and gains); version 1 files still load, their
/// trees without statistics. Version 3 no longer stores n_threads, a setting of the machine that runs
/// the model rather than of the model: a loaded ensemble uses all the machine's threads
/// (ensemble::set_n_threads to change it); versions 1 and 2 still hold it, checked and ignored.
inline constexpr int k_model_file_version = 3;
inline constexpr int k_oldest_model_file_version = 1;
inline constexpr const char* k_model_file_format = "gbrl-model";

enum class file_format { json, cbor };

namespace detail {

inline std::string checksum_of(const nlohmann::json& model) {
    const std::vector<std::uint8_t> bytes = nlohmann::json::to_cbor(model);
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(fnv1a64(bytes)));
    return text;
}

inline nlohmann::json category_json(const category_dictionary& categories) {
    nlohmann::json names = nlohmann::json::array();
    for (int c = 0; c < categories.n_features(); ++c) names.push_back(categories.names(c));
    return names;
}

} // namespace detail

/// The whole file content of an ensemble as JSON.
template <class Ensemble> nlohmann::json to_json_document(const Ensemble& model) {
    nlohmann::json body = {
        {"learner", Ensemble::learner_type::name},
        {"criterion", Ensemble::criterion_type::name},
        {"generator", Ensemble::generator_type::name},
        {"leaf_rule", Ensemble::leaf_rule_type::name},
        {"settings", detail::stored_settings(model.settings())},
        {"bias", std::vector<float>(model.bias().data(), model.bias().data() + model.bias().size())},
        {"categories", detail::category_json(model.categories())},
        {"forest", forest_to_json(model.forest())},
    };
    return {{"format", k_model_file_format},
            {"version", k_model_file_version},
            {"checksum", detail::checksum_of(body)},
            {"model", std::move(body)}};
}

/// An ensemble from a file's JSON content; throws model_file_error on anything wrong.
template <class Ensemble> Ensemble from_json_document(const nlohmann::json& document) {
    using detail::read_field;
    detail::require<model_file_error>(document.is_object(), "model file: the top level is not an object");
    detail::require<model_file_error>(read_field<std::string>(document, "format") == k_model_file_format,
                                      "model file: not a gbrl model (format \"",
                                      read_field<std::string>(document, "format"), "\")");
    const int version = read_field<int>(document, "version");
    detail::require<model_file_error>(version >= k_oldest_model_file_version && version <= k_model_file_version,
                                      "model file: version ", version, " is not supported (this build reads versions ",
                                      k_oldest_model_file_version, " to ", k_model_file_version, ")");
    const nlohmann::json& body = detail::field(document, "model");
    detail::require<model_file_error>(read_field<std::string>(document, "checksum") == detail::checksum_of(body),
                                      "model file: checksum mismatch; the file is damaged");

    const auto expect = [&](const char* what, std::string_view wanted) {
        const auto stored = read_field<std::string>(body, what);
        detail::require<model_file_error>(stored == wanted, "model file: it holds a ", what, " \"", stored,
                                          "\" but the ensemble type uses \"", wanted, "\"");
    };
    expect("learner", Ensemble::learner_type::name);
    expect("criterion", Ensemble::criterion_type::name);
    expect("generator", Ensemble::generator_type::name);
    expect("leaf_rule", Ensemble::leaf_rule_type::name);

    auto settings = detail::read_settings(detail::field(body, "settings"), version);
    try { // the limits on sizes come first, before anything is allocated by them (docs/file-format.md)
        settings.validate();
    } catch (const error& failure) {
        throw model_file_error(detail::concat("model file: invalid settings: ", failure.what()));
    }
    settings.n_threads = 0; // an old file's count, checked above, belongs to the machine that saved it
    const auto bias = read_field<std::vector<float>>(body, "bias");
    const auto names = read_field<std::vector<std::vector<std::string>>>(body, "categories");
    try {
        category_dictionary categories = category_dictionary::from_names(names);
        detail::require<model_file_error>(categories.n_features() == settings.n_categorical,
                                          "model file: ", categories.n_features(), " category tables for ",
                                          settings.n_categorical, " categorical features");
        std::vector<std::int32_t> counts;
        for (int c = 0; c < categories.n_features(); ++c) counts.push_back(categories.size(c));
        auto forest = forest_from_json<typename Ensemble::forest_type>(
            detail::field(body, "forest"), settings.n_outputs, settings.n_numeric, counts, version >= 2);
        const output_vector bias_vector =
            Eigen::Map<const output_vector>(bias.data(), static_cast<index_t>(bias.size()));
        return Ensemble(settings, bias_vector, std::move(categories), std::move(forest));
    } catch (const model_file_error&) {
        throw;
    } catch (const error& failure) {
        throw model_file_error(detail::concat("model file: ", failure.what()));
    }
}

/// Writes the model to path durably and atomically (durable_file.hpp: a flushed temporary file in
/// the same folder renamed into place), so an interrupted save never leaves a half-written model
/// under the final name, and a failed one leaves no temporary file.
template <class Ensemble>
void save(const Ensemble& model, const std::filesystem::path& path, file_format format = file_format::json) {
    const nlohmann::json document = to_json_document(model);
    if (format == file_format::json) {
        write_file_durably(path, document.dump());
    } else {
        write_file_durably(path, nlohmann::json::to_cbor(document));
    }
}

/// Parses file bytes as JSON (text whose first character after whitespace or a UTF-8 byte-order mark
/// is '{') or else CBOR, at most k_max_file_nesting levels deep and without duplicate keys
/// (bounded_parse.hpp); any parse failure is a model_file_error.
inline nlohmann::json parse_model_bytes(std::span<const std::uint8_t> bytes) {
    detail::require<model_file_error>(!bytes.empty(), "model file: the file is empty");
    std::size_t first = bytes.size() >= 3 && bytes[0] == 0xEF && bytes[1] == 0xBB && bytes[2] == 0xBF ? 3 : 0;
    while (first < bytes.size() &&
           (bytes[first] == ' ' || bytes[first] == '\n' || bytes[first] == '\r' || bytes[first] == '\t'))
        ++first;
    if (first < bytes.size() && bytes[first] == '{')
        return detail::parse_bounded(bytes.subspan(first), detail::encoding::json, "model file");
    return detail::parse_bounded(bytes, detail::encoding::cbor, "model file");
}

/// Loads an ensemble of type Ensemble from a JSON or CBOR file (detected from its first byte). Every
/// failure, running out of memory included, is a model_file_error whose message starts with the path.
template <class Ensemble> Ensemble load(const std::filesystem::path& path) {
    const auto named = [&](const auto&... parts) {
        return model_file_error(detail::concat(path.string(), ": ", parts...));
    };
    try {
        std::ifstream in(path, std::ios::binary);
        if (!in.good()) throw named("cannot open the model file");
        std::vector<std::uint8_t> bytes;
        try { // reading a folder, say, throws from inside the stream buffer
            bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
        } catch (const std::ios_base::failure& failure) {
            throw named("cannot read the model file: ", failure.what());
        }
        nlohmann::json document = parse_model_bytes(bytes);
        const detail::document_release release(document); // frees it without allocating, even out of memory
        return from_json_document<Ensemble>(document);
    } catch (const model_file_error& failure) {
        if (std::string_view(failure.what()).starts_with(path.string() + ": ")) throw;
        throw named(failure.what());
    } catch (const std::bad_alloc&) {
        throw named("model file: out of memory while loading it");
    } catch (const std::exception& failure) { // nothing else should reach here; if it does, say where
        throw named("model file: ", failure.what());
    }
}

} // namespace gbrl
