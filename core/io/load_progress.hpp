#pragma once
/// \file load_progress.hpp
/// Progress reporting and cancellation of the file readers.
#include <cstddef>
#include <functional>
#include <string_view>

#include "core/result.hpp"

namespace gimballab::core::io {

/// Called by a reader with the fraction of the input done so far, in [0, 1] and
/// non-decreasing; 1.0 is reported once the recording is complete. Returning false cancels
/// the read: the reader stops and returns the Error kCancelledMessage (no partial recording).
/// Called from the reading thread; an empty function means no reporting.
using ProgressFn = std::function<bool(double fraction)>;

/// Error message of a cancelled read.
inline constexpr std::string_view kCancelledMessage = "cancelled";

/// True if `e` is the error of a read cancelled through its ProgressFn.
inline bool isCancelled(const Error& e) { return e.kind == ErrorKind::Cancelled; }

/// Input bytes between two progress calls of the streaming readers (1 MiB).
inline constexpr std::size_t kProgressStepBytes = std::size_t{1} << 20;

}  // namespace gimballab::core::io
