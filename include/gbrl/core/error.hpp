#pragma once
// The library's exceptions. Everything gbrl throws derives from gbrl::error, so a caller can catch one
// type; the derived types say which kind of mistake it was.

#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace gbrl {

/// Base of every exception thrown by gbrl.
class error : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

/// An argument whose shape disagrees with another argument or with the model.
class shape_error : public error {
  public:
    using error::error;
};

/// A value that is out of range, not finite, or otherwise impossible (bad settings included).
class value_error : public error {
  public:
    using error::error;
};

/// A model file that cannot be read, is damaged or truncated, or was written by something else.
class model_file_error : public error {
  public:
    using error::error;
};

namespace detail {

/// Builds a message from streamable parts: concat("row ", 3, " is NaN").
template <class... Parts> std::string concat(Parts&&... parts) {
    std::ostringstream out;
    (out << ... << std::forward<Parts>(parts));
    return out.str();
}

/// Throws Error with the concatenated message when the condition fails.
template <class Error = value_error, class... Parts> void require(bool condition, Parts&&... parts) {
    if (!condition) throw Error(concat(std::forward<Parts>(parts)...));
}

} // namespace detail
} // namespace gbrl
