#pragma once
/// \file result.hpp
/// The result type of every expected failure in core: a value, or an Error whose message
/// names the file, field or step at fault (STYLE.md rule 5).
#include <expected>
#include <string>
#include <utility>

namespace gimballab::core {

/// An expected failure: a one-line message for the user, naming what is wrong and where.
struct Error {
  std::string message;
};

/// A value of T or an Error.
template <class T>
using Result = std::expected<T, Error>;

/// Shorthand for returning an error: `return fail("file.bin: header is 12 bytes, need 52");`
inline std::unexpected<Error> fail(std::string message) {
  return std::unexpected<Error>(Error{std::move(message)});
}

}  // namespace gimballab::core
