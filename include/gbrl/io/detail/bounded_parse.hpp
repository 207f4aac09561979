#pragma once
// Parsing a file's bytes (JSON or CBOR) into nlohmann's DOM with a nesting limit and no duplicate
// keys, for model files and checkpoints alike.
//
// Why a SAX handler and not json::parse / json::from_cbor: nlohmann's CBOR reader recurses once per
// nesting level, and its to_cbor, dump and operator== do too, so a file of 100 KB of nested arrays
// overflowed the stack while loading (JSON parsing itself is iterative, but the checksum is computed
// with to_cbor). Both readers call start_array / start_object before they descend, and stop when the
// handler returns false, so refusing to open level k_max_file_nesting + 1 bounds the recursion of the
// reader and of everything that later walks the document. The same handler sees every key before
// its value and rejects a key its object already has: the DOM parser would keep the last one, and the
// checksum, computed over the DOM, would still match.

#include "gbrl/core/error.hpp"

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace gbrl {

/// Deepest nesting of arrays and objects a model file or checkpoint may have. Model files need 6
/// levels (document, model, settings, learning_rates, slice, schedule) and checkpoints 7; the limit
/// leaves room for growth while keeping the readers' recursion a few kilobytes of stack.
inline constexpr int k_max_file_nesting = 64;

namespace detail {

/// Empties a document bottom-up. nlohmann's destructor of a non-empty array or object first moves
/// the children into a std::vector it allocates, so dropping a large document after memory ran out
/// threw from a destructor (std::terminate); emptied from the leaves up, no container is destroyed
/// with children and nothing is allocated. The recursion is at most k_max_file_nesting deep for a
/// document parse_bounded built.
inline void release_document(nlohmann::json& value) noexcept {
    if (value.is_array()) {
        auto& array = *value.get_ptr<nlohmann::json::array_t*>();
        while (!array.empty()) {
            release_document(array.back());
            array.pop_back();
        }
    } else if (value.is_object()) {
        auto& object = *value.get_ptr<nlohmann::json::object_t*>();
        for (auto& entry : object) release_document(entry.second);
        object.clear();
    }
}

/// Releases a document with release_document when the scope ends, however it ends.
class document_release {
  public:
    explicit document_release(nlohmann::json& document) : document_(document) {}
    ~document_release() { release_document(document_); }
    document_release(const document_release&) = delete;
    document_release& operator=(const document_release&) = delete;

  private:
    nlohmann::json& document_;
};

/// Builds the DOM from SAX events: iteratively, refusing to nest deeper than max_depth or to repeat a
/// key in an object. After a failed parse, failure() says why.
class bounded_dom_builder final : public nlohmann::json::json_sax_t {
  public:
    explicit bounded_dom_builder(int max_depth) : max_depth_(max_depth) {}
    ~bounded_dom_builder() override { release_document(root_); } // a partial document, after a failure
    bounded_dom_builder(const bounded_dom_builder&) = delete;
    bounded_dom_builder& operator=(const bounded_dom_builder&) = delete;

    bool null() override { return add(nullptr); }
    bool boolean(bool value) override { return add(value); }
    bool number_integer(number_integer_t value) override { return add(value); }
    bool number_unsigned(number_unsigned_t value) override { return add(value); }
    bool number_float(number_float_t value, const string_t&) override { return add(value); }
    bool string(string_t& value) override { return add(std::move(value)); }
    bool binary(binary_t& value) override { return add(nlohmann::json::binary(std::move(value))); }
    bool start_object(std::size_t) override { return open(nlohmann::json::object()); }
    bool start_array(std::size_t) override { return open(nlohmann::json::array()); }
    bool end_object() override { return close(); }
    bool end_array() override { return close(); }

    bool key(string_t& name) override {
        nlohmann::json& object = *open_.back().container;
        if (object.contains(name)) {
            failure_ = concat("duplicate key \"", name, "\" in the object at ", where());
            return false;
        }
        open_.back().key = std::move(name);
        return true;
    }

    bool parse_error(std::size_t, const std::string&, const nlohmann::json::exception& failure) override {
        failure_ = failure.what();
        return false;
    }

    [[nodiscard]] nlohmann::json& root() { return root_; }
    [[nodiscard]] const std::string& failure() const { return failure_; }

  private:
    struct level {
        nlohmann::json* container; ///< an array or object being filled
        std::string key;           ///< in an object: the key whose value comes next
    };

    /// Places a finished value (or a new, empty container) where the document expects the next one.
    nlohmann::json* place(nlohmann::json&& value) {
        if (open_.empty()) {
            root_ = std::move(value);
            return &root_;
        }
        level& top = open_.back();
        if (top.container->is_array()) {
            top.container->push_back(std::move(value));
            return &top.container->back();
        }
        // Pointers into an array stay valid: an array grows only while its children are closed.
        return &((*top.container)[top.key] = std::move(value));
    }

    bool add(nlohmann::json&& value) {
        place(std::move(value));
        return true;
    }

    bool open(nlohmann::json&& container) {
        if (static_cast<int>(open_.size()) >= max_depth_) {
            failure_ = concat("arrays and objects are nested deeper than ", max_depth_, " levels (at ", where(), ")");
            return false;
        }
        nlohmann::json* placed = place(std::move(container));
        open_.push_back({placed, {}});
        return true;
    }

    bool close() {
        open_.pop_back();
        return true;
    }

    /// The position being filled, as a JSON pointer ("/model/forest/leaf_values/3"); cut short after a
    /// few levels, since the message is about a document nested too deep.
    [[nodiscard]] std::string where() const {
        std::string path;
        const std::size_t shown = open_.size() < 8 ? open_.size() : 8;
        for (std::size_t k = 0; k + 1 < shown; ++k) {
            const level& at = open_[k];
            path += '/';
            path += at.container->is_array() ? std::to_string(at.container->size() - 1) : at.key;
        }
        if (shown < open_.size()) path += "/...";
        return path.empty() ? "the top level" : path;
    }

    int max_depth_;
    nlohmann::json root_;
    std::vector<level> open_;
    std::string failure_;
};

enum class encoding { json, cbor };

/// Parses a whole JSON text or CBOR item (nothing may follow it), at most k_max_file_nesting levels
/// deep and without duplicate keys; any failure is a model_file_error "<what>: cannot parse: why".
inline nlohmann::json parse_bounded(std::span<const std::uint8_t> bytes, encoding format, std::string_view what) {
    bounded_dom_builder builder(k_max_file_nesting);
    const auto input =
        format == encoding::json ? nlohmann::json::input_format_t::json : nlohmann::json::input_format_t::cbor;
    if (!nlohmann::json::sax_parse(bytes.begin(), bytes.end(), &builder, input, true))
        throw model_file_error(concat(
            what, ": cannot parse: ", builder.failure().empty() ? std::string("malformed input") : builder.failure()));
    return std::move(builder.root());
}

} // namespace detail
} // namespace gbrl
