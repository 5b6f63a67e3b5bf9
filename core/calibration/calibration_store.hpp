#pragma once
/// \file calibration_store.hpp
/// A folder of calibration files in imucal's suggested layout (docs/FORMATS.md; imucal.management):
///   {root}/{sensor_id}/{cal_type}/{sensor_id}_YYYY-MM-DD_HH-MM.json   (time in UTC)
/// with the sensor id lower-case and alphanumeric. Finds the calibrations of a sensor and the one
/// closest in time to a recording.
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

  /// Writes `info` to {root}/{id}/{cal_type}/{id}_{time}.json and returns the path. Error when
  /// sensorIdProblem(id) is not empty or the file cannot be written.
  Result<std::string> save(const CalibrationInfo& info, const std::string& sensor_id,
                           CalTime time) const;
  /// Calibrations of a sensor (any sub-folder of {root}/{id}), oldest first, optionally of one
  /// type; files that match the name pattern but cannot be read are listed in `skipped`.
  Result<std::vector<StoredCalibration>> list(const std::string& sensor_id,
                                              std::optional<CalType> type = {},
                                              std::vector<std::string>* skipped = nullptr) const;
  /// The calibration of a sensor closest to `time` (see CalSearch). Error when there is none,
  /// naming the sensor and the root.
  Result<StoredCalibration> closest(const std::string& sensor_id, CalTime time,
                                    CalSearch search = CalSearch::Closest,
                                    std::optional<CalType> type = {}) const;
  /// closest() for a recording: its sensor_id and its start time (first_sample_unix_s, else
  /// start_time_utc). Error when either is unknown.
  Result<StoredCalibration> closestForRecording(const Recording& rec,
                                                CalSearch search = CalSearch::Closest,
                                                std::optional<CalType> type = {}) const;

 private:
  std::string m_root;
};

}  // namespace gimballab::core::calibration
