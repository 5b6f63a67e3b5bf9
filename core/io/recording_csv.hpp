#pragma once
/// \file recording_csv.hpp
/// Recording CSV (docs/CLI.md "Files") read and write, plus the CSV dialects GimbalLab imports:
/// NilsPodLib's export, imucal's annotated Ferraris session and a generic import driven by a
/// column mapping (docs/FORMATS.md "CSV conventions").
///
/// Written file: `t_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_deg_s,gyr_y_deg_s,gyr_z_deg_s`,
/// optionally followed by `counter` and `true_q_w,true_q_x,true_q_y,true_q_z` (q_ES), '.' as
/// decimal separator whatever the locale, shortest round-trip number text (std::to_chars).
/// Recordings in raw units keep their numbers and say so in the column names: the unit
/// "a.u." gives `acc_x_au` / `gyr_x_au`, "g" gives `acc_x_g`, "deg/s" `gyr_x_deg_s`,
/// "rad/s" (SI, converted to deg/s on writing) `gyr_x_deg_s`; other units are spelled with
/// every character outside [A-Za-z0-9] replaced by '_'. Metadata goes into the JSON sidecar
/// `OUT.csv.json` (rate_hz, units, sensor_id, source, format, metadata, warnings).
///
/// Round trip: t_s, acc, counter and quaternions come back bit for bit; gyr in rad/s comes back
/// within one ulp because the file stores deg/s (the contract's unit). Raw-unit gyr columns
/// are not converted and come back bit for bit.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/io/load_progress.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::io {

/// Options of writeRecordingCsv.
struct CsvWriteOptions {
  bool truth = true;    ///< write true_q_* columns when the recording has them. Default: true
  bool counter = true;  ///< write the counter column when present. Default: true
  bool sidecar = true;  ///< write the OUT.csv.json metadata sidecar. Default: true
  /// Also write the optional tracks when present: mag_x_<unit>..mag_z_<unit> (unit token "uT",
  /// or "au" when metadata mag_unit says raw counts), ref_q_w..ref_q_z (NaN = missing),
  /// movement (0/1) and every extra channel under its own name (baro, temp, analog_0, ...),
  /// in that order after the columns above. readRecordingCsv reads them all back. Default:
  /// false.
  bool all_channels = false;
};

/// Column mapping of a generic CSV import; savable as a small JSON profile
/// (see saveCsvColumnMapping). Column references are header names, or 1-based column numbers
/// written as text ("1", "2", ...) when the file has no header row.
struct CsvColumnMapping {
  char delimiter = ',';       ///< field separator. Default: ','
  int skip_rows = 0;          ///< lines to skip before the header row (or data). Default: 0
  bool has_header = true;     ///< the first line after skip_rows names the columns. Default: true
  std::string time;           ///< time column; empty = none (then rate_hz is needed)
  double time_scale_s = 1.0;  ///< seconds per time unit (0.001 for ms). Default: 1
  std::vector<std::string> acc;    ///< three acc columns x, y, z (required)
  std::vector<std::string> gyr;    ///< three gyr columns x, y, z (required)
  std::vector<std::string> quat;   ///< optional four columns w, x, y, z (reference q_ES)
  std::string acc_unit = "m/s^2";  ///< "m/s^2", "g" or a raw unit ("a.u."). Default: "m/s^2"
  std::string gyr_unit = "deg/s";  ///< "deg/s", "rad/s" or a raw unit. Default: "deg/s"
  double rate_hz = 0.0;            ///< nominal rate, Hz; 0 = from the time column. Default: 0

  /// Problems with the mapping (empty = usable).
  std::vector<std::string> validate() const;
};

/// Options of readRecordingCsv.
struct CsvReadOptions {
  /// Declared acc unit for columns without a unit in the name (imucal: "a.u."), or an override
  /// of the dialect's unit. Accepted: "m/s^2", "g", "a.u." (and other raw names). Default: none.
  std::string from_acc_unit;
  /// Declared gyr unit, as from_acc_unit: "deg/s", "rad/s", "a.u.". Default: none.
  std::string from_gyr_unit;
  /// Sampling rate, Hz, used when the file has no time column. 0 = none. Default: 0.
  double rate_hz = 0.0;
  /// Generic import: when set, the file is read through this mapping instead of by dialect.
  std::optional<CsvColumnMapping> mapping;
  /// Progress and cancellation (load_progress.hpp): called with the fraction of the text
  /// parsed about every MiB and with 1.0 at the end; false stops the read with the Error
  /// "cancelled". Default: none.
  ProgressFn progress;
};

/// The CSV dialects recognised from the header row.
enum class CsvDialect {
  kUnknown,     ///< not a recording CSV
  kRecording,   ///< GimbalLab recording CSV (t_s, acc_x_<unit>, gyr_x_<unit>, ...)
  kNilsPodLib,  ///< NilsPodLib export: t or n_samples, gyr_x.., acc_x.., [mag_x.., baro, ...]
  kImucal,      ///< imucal annotated session: part, samples, acc_x.., gyr_x..
};

/// Dialect of a CSV from its first line (the header row).
CsvDialect detectCsvDialect(std::string_view header_line);

/// Writes the recording CSV and (unless disabled) the sidecar `path + ".json"`.
Result<void> writeRecordingCsv(const Recording& rec, const std::string& path,
                               const CsvWriteOptions& options = {});

/// The CSV text writeRecordingCsv puts into the file.
std::string formatRecordingCsv(const Recording& rec, const CsvWriteOptions& options = {});

/// Reads any CSV dialect above (or the generic mapping in options). Errors name the file,
/// line and column. acc comes back in m/s^2 and gyr in rad/s when the file is in physical
/// units (g and deg/s are converted), else the numbers are kept and Recording::units says so.
/// A sidecar `path + ".json"` written by writeRecordingCsv restores sensor_id and metadata.
Result<Recording> readRecordingCsv(const std::string& path, const CsvReadOptions& options = {});

/// Same from text in memory; `name` is used in messages (no sidecar is read).
Result<Recording> readRecordingCsvBuffer(std::string_view text, const CsvReadOptions& options,
                                         const std::string& name);

/// Loads a column-mapping profile (JSON object with the CsvColumnMapping field names).
Result<CsvColumnMapping> loadCsvColumnMapping(const std::string& path);
/// Saves a column-mapping profile as JSON.
Result<void> saveCsvColumnMapping(const CsvColumnMapping& mapping, const std::string& path);

/// Column-name token of a unit: "a.u." -> "au", "m/s^2" -> "m_s2", "deg/s" -> "deg_s",
/// "rad/s" -> "rad_s", "g" -> "g"; others with non-alphanumerics replaced by '_'.
std::string unitToken(const std::string& unit);
/// Inverse of unitToken for the known units ("au" -> "a.u.", ...); unknown tokens unchanged.
std::string unitFromToken(const std::string& token);

}  // namespace gimballab::core::io
