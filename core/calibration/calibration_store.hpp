#pragma once
/// \file calibration_store.hpp
/// A folder of calibration files in imucal's suggested layout (docs/FORMATS.md; imucal.management):
///   {root}/{sensor_id}/{cal_type}/{sensor_id}_YYYY-MM-DD_HH-MM.json   (time in UTC)
/// with the sensor id lower-case and alphanumeric. A second calibration of the same sensor and
/// type in the same minute is kept beside the first as {sensor_id}_YYYY-MM-DD_HH-MM_2.json (then
/// _3, ...), never over it. Finds the calibrations of a sensor and the one closest in time to a
/// recording.
///
/// Several processes (two app windows, a CLI session) may use one store at once: save() holds
/// an exclusive lock on {root}/.lock (flock) while it picks the file name and writes the file,
/// and writes it atomically (core/atomic_file.hpp), so no save overwrites another and a reader
/// never sees a partial file. Reading needs no lock.
#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration/calibration_info.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::calibration {

/// Calibration time, minute resolution, UTC.
using CalTime = std::chrono::sys_seconds;

/// "YYYY-MM-DD_HH-MM" of a time (UTC), as used in the file names.
std::string formatCalTime(CalTime t);
/// Parses "YYYY-MM-DD_HH-MM" (file names) or an ISO time "YYYY-MM-DDTHH:MM[:SS[.fff]][Z]".
Result<CalTime> parseCalTime(const std::string& text);

/// One calibration file found in a store.
struct StoredCalibration {
  std::string path;                      ///< file path
  std::string sensor_id;                 ///< lower-case id from the file name
  CalType cal_type = CalType::Ferraris;  ///< from the file content
  CalTime time;                          ///< from the file name
  int sequence = 1;                      ///< 1, or N of a "_N" name (the N-th save in that minute)
};

/// Which side of the requested time a calibration may be on.
enum class CalSearch {
  Closest,  ///< either side; on a tie the earlier one (as imucal)
  Before,   ///< at or before the time
  After,    ///< at or after the time
};

/// Why `id` cannot name a sensor in the store (empty when it can): letters, digits, '-' and
/// '_' (NilsPod names such as "NilsPodX-6F13"), not starting with '-', at most 64 characters.
/// The store's folder and file names use the id in lower case.
std::string sensorIdProblem(const std::string& id);

/// A calibration folder tree. Cheap to copy; every call reads the file system.
class CalibrationStore {
 public:
  /// Store rooted at `root` (created on the first save).
  explicit CalibrationStore(std::string root);
  /// Root folder.
  const std::string& root() const { return m_root; }

  /// Writes `info` to {root}/{id}/{cal_type}/{id}_{time}.json (or _N.json when that minute is
  /// taken) and returns the path. Error when sensorIdProblem(id) is not empty, the store is
  /// locked by another process for longer than lock_timeout_ms, or the file cannot be written
  /// (ErrorKind::Io, naming the file; nothing is left behind).
  Result<std::string> save(const CalibrationInfo& info, const std::string& sensor_id,
                           CalTime time) const;
  /// How long save() waits for another process's lock, ms. Default 10000.
  void setLockTimeout(int ms) { m_lock_timeout_ms = ms; }
  /// Calibrations of a sensor (any sub-folder of {root}/{id}), oldest first (in a minute, in the
  /// order saved), optionally of one
  /// type; files that match the name pattern but cannot be read are listed in `skipped`.
  Result<std::vector<StoredCalibration>> list(const std::string& sensor_id,
                                              std::optional<CalType> type = {},
                                              std::vector<std::string>* skipped = nullptr) const;
  /// The calibration of a sensor closest to `time` (see CalSearch). Error when there is none,
  /// naming the sensor and the root. Of several saved in the same minute, the last one saved.
  Result<StoredCalibration> closest(const std::string& sensor_id, CalTime time,
                                    CalSearch search = CalSearch::Closest,
                                    std::optional<CalType> type = {}) const;
  /// closest() for a recording: its sensor_id and its start time (first_sample_unix_s, else
  /// start_time_utc). Error when either is unknown.
  Result<StoredCalibration> closestForRecording(const Recording& rec,
                                                CalSearch search = CalSearch::Closest,
                                                std::optional<CalType> type = {}) const;
  /// The sensor ids that have at least one calibration in the store, sorted.
  std::vector<std::string> sensors() const;

 private:
  std::string m_root;
  int m_lock_timeout_ms = 10000;
};

/// Where the quality figures and grades of a stored calibration are kept: beside it, as
/// {stem}.quality.json (calibration_report.hpp's qualityToJson; list() does not take it for a
/// calibration, imucal ignores it).
std::string qualityPathOf(const std::string& calibration_path);
/// Writes `quality_json` beside the stored calibration `calibration_path` (atomically).
/// Errors: Io naming the file.
Result<void> saveQualityBeside(const std::string& calibration_path, const std::string& quality_json);
/// The grade kept beside a stored calibration ("pass", "warn" or "fail"); empty when it has
/// none (saved without its figures, by another tool) or it cannot be read.
std::string storedGrade(const std::string& calibration_path);

}  // namespace gimballab::core::calibration
