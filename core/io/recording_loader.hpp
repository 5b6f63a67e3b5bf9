#pragma once
/// \file recording_loader.hpp
/// One entry point for every recording file GimbalLab reads, recognised by content (never by
/// extension): HDF5 (BROAD trial), SQLite (session file), the recording CSV, NilsPodLib's and
/// imucal's CSVs (by their header names), NilsPod `.bin` (by header plausibility).
#include <functional>
#include <string>

#include "core/io/load_progress.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::io {

/// Options for inputs that do not carry everything themselves.
struct LoadOptions {
  std::string from_acc_unit;  ///< declared acc unit for CSVs without units ("a.u."). Default: none
  std::string from_gyr_unit;  ///< declared gyr unit for CSVs without units ("a.u."). Default: none
  double rate_hz = 0;  ///< sampling rate, Hz, for CSVs without a time column. Default: 0 (none)
  /// Progress and cancellation (load_progress.hpp): the NilsPod and CSV readers call it about
  /// every MiB of input, HDF5 and session files at start and end. Returning false cancels:
  /// loadRecording returns the Error "cancelled". Default: none.
  ProgressFn progress;
};

/// Loads any supported recording. Errors say what the file is not:
/// "not a recognised recording: <why>".
Result<Recording> loadRecording(const std::string& path, const LoadOptions& options = {});

/// The format recognised from the content: "nilspod", "csv" (any dialect), "hdf5-broad"
/// (any HDF5 file), "session" (SQLite), or "unknown: <why>".
std::string detectFormat(const std::string& path);

/// Parses the CLI's `--from-units ACC,GYR` value ("a.u.,a.u.", "g,deg/s") into the two unit
/// names of LoadOptions; the error explains the expected form.
Result<LoadOptions> parseFromUnits(const std::string& acc_comma_gyr, LoadOptions base = {});

/// Session files (SQLite) are read by core/session, which io does not link against. The
/// session module registers its reader here; until then loadRecording returns an Error saying
/// "session files are read through core/session".
using SessionRecordingLoader = std::function<Result<Recording>(const std::string& path)>;
/// Registers (or, with an empty function, removes) the session file reader.
void setSessionRecordingLoader(SessionRecordingLoader loader);

}  // namespace gimballab::core::io
