#pragma once
/// \file result.hpp
/// The result type of every expected failure in core: a value, or an Error with a kind (what
/// went wrong, for code to decide on), a location (file, line, field, step) and a one-line
/// message for the user that names the file, field or step at fault (docs/STYLE.md, rule 5).
/// Callers decide by `kind`, never by searching the message text.
#include <cstddef>
#include <expected>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace gimballab::core {

/// What kind of failure an Error is. Code branches on this, the user reads the message.
enum class ErrorKind {
  Other,      ///< anything not listed below
  Io,         ///< a file or device could not be opened, read or written
  Format,     ///< the content is not what its format requires (foreign, truncated, corrupt)
  Units,      ///< the data's units are raw or unknown and must be declared (--from-units)
  Rate,       ///< the sampling rate is missing and must be declared (--rate-hz)
  Sections,   ///< calibration / evaluation sections are missing or unusable
  Protocol,   ///< a protocol (or a step of it) is unknown or invalid
  Device,     ///< a live device: disconnected, silent, malformed data
  Cancelled,  ///< the operation was cancelled by the user
  Usage,      ///< a caller or user gave an invalid argument
  State       ///< the operation is not possible now (wrong step, session not running, ...)
};

/// "other", "io", "format", "units", "rate", "sections", "protocol", "device", "cancelled",
/// "usage", "state".
constexpr std::string_view toString(ErrorKind k) {
  switch (k) {
    case ErrorKind::Io: return "io";
    case ErrorKind::Format: return "format";
    case ErrorKind::Units: return "units";
    case ErrorKind::Rate: return "rate";
    case ErrorKind::Sections: return "sections";
    case ErrorKind::Protocol: return "protocol";
    case ErrorKind::Device: return "device";
    case ErrorKind::Cancelled: return "cancelled";
    case ErrorKind::Usage: return "usage";
    case ErrorKind::State: return "state";
    case ErrorKind::Other: break;
  }
  return "other";
}

/// Where a problem is: any of file, line (1-based), field and step that apply.
struct Where {
  Where() = default;
  Where(std::string file_, std::optional<std::size_t> line_ = std::nullopt, std::string field_ = {},
        std::string step_ = {})
      : file(std::move(file_)), line(line_), field(std::move(field_)), step(std::move(step_)) {}
  std::string file;                 ///< path of the file, or a source name ("udp:5005")
  std::optional<std::size_t> line;  ///< 1-based line (text formats) or sample index
  std::string field;                ///< column, JSON key, header field
  std::string step;                 ///< protocol step id
};

/// An expected failure: kind, location and a one-line message for the user.
struct Error {
  Error() = default;
  Error(std::string message_, ErrorKind kind_ = ErrorKind::Other, Where where_ = {})
      : message(std::move(message_)), kind(kind_), where(std::move(where_)) {}
  std::string message;              ///< names what is wrong and where
  ErrorKind kind = ErrorKind::Other;
  Where where;
};

/// What kind of problem a Warning reports.
enum class WarningKind {
  Other,
  Truncated,       ///< the file ends inside a sample or before its announced length
  SamplesLost,     ///< counter jumps or time-stamp gaps: samples are missing
  NonFinite,       ///< NaN or Inf values in a channel
  Timing,          ///< time going backwards, duplicate time stamps, rate mismatch
  Units,           ///< units guessed or converted
  Metadata         ///< a header field is missing or inconsistent
};

/// "other", "truncated", "samples_lost", "non_finite", "timing", "units", "metadata".
constexpr std::string_view toString(WarningKind k) {
  switch (k) {
    case WarningKind::Truncated: return "truncated";
    case WarningKind::SamplesLost: return "samples_lost";
    case WarningKind::NonFinite: return "non_finite";
    case WarningKind::Timing: return "timing";
    case WarningKind::Units: return "units";
    case WarningKind::Metadata: return "metadata";
    case WarningKind::Other: break;
  }
  return "other";
}

/// A problem that does not stop the work (shown, never hidden), with kind and location.
struct Warning {
  Warning() = default;
  Warning(WarningKind kind_, std::string message_, Where where_ = {})
      : kind(kind_), message(std::move(message_)), where(std::move(where_)) {}
  WarningKind kind = WarningKind::Other;
  std::string message;
  Where where;
};

/// A value of T or an Error.
template <class T>
using Result = std::expected<T, Error>;

/// Shorthand for returning an error: `return fail("file.bin: header is 12 bytes, need 52");`
inline std::unexpected<Error> fail(std::string message) {
  return std::unexpected<Error>(Error{std::move(message), ErrorKind::Other, {}});
}

/// An error of a given kind: `return fail(ErrorKind::Format, path + ": header cut", {path});`
inline std::unexpected<Error> fail(ErrorKind kind, std::string message, Where where = {}) {
  return std::unexpected<Error>(Error{std::move(message), kind, std::move(where)});
}

/// The error `e` with its message prefixed (context added on the way up); kind and location
/// are kept.
inline std::unexpected<Error> failWith(const Error& e, std::string_view prefix) {
  Error out = e;
  out.message = std::string(prefix) + e.message;
  return std::unexpected<Error>(std::move(out));
}

}  // namespace gimballab::core
