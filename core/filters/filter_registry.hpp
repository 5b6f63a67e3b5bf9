#pragma once
/// \file filter_registry.hpp
/// The orientation filters by name: their parameters (name, default, unit, description),
/// creation from a name and a parameter map, and the batch entry point runFilter().
///
/// Names: "gyro" (strapdown integration), "madgwick" (beta), "mahony" (kp, ki), "vqf" (VQF
/// with bias estimation and rest detection), "vqf_basic" (VQF without bias estimation),
/// "vqf_offline" (forward-backward bias fusion; batch only), "smoother" (error-state Kalman
/// filter and Rauch-Tung-Striebel smoother over the whole recording; batch only).
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/filters/filter_common.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::filters {

/// One tunable parameter of a filter.
struct FilterParamInfo {
  std::string name;           ///< key in the parameter map, e.g. "beta"
  double default_value = 0.0; ///< default (booleans: 0 / 1)
  std::string unit;           ///< unit, e.g. "rad/s", "deg/s", "s", "bool"
  std::string description;    ///< one line for help texts
  /// Range of sensible values (spin boxes, sliders, tuning grids); the filter itself accepts
  /// any value its validate() accepts. Infinite when unbounded or not given.
  double min_value = -std::numeric_limits<double>::infinity();
  double max_value = std::numeric_limits<double>::infinity();
};

/// A filter known to the registry.
struct FilterInfo {
  std::string name;                     ///< registry name
  std::string description;              ///< one line
  bool streaming = true;                ///< false: batch only (runFilter), no createFilter
  std::vector<FilterParamInfo> params;  ///< tunable parameters
  std::string title = {};               ///< short display name, e.g. "Madgwick" (empty: use name)
};

/// All filters, in a fixed order (gyro, madgwick, mahony, vqf, vqf_basic, vqf_offline).
const std::vector<FilterInfo>& listFilters();
/// The entry of `name`, or nullptr.
const FilterInfo* findFilter(const std::string& name);

/// Streaming filter behind a common interface (for UIs and live sources; one virtual call per
/// sample). Batch runs should use runFilter(), whose loops are not virtual.
class OrientationFilter {
 public:
  virtual ~OrientationFilter() = default;
  /// One sample: gyr rad/s, acc (m/s^2; only VQF's rest detection needs the unit), dt s.
  virtual void update(const Vec3& gyr_rad_s, const Vec3& acc, double dt_s) = 0;
  /// Current q_ES.
  virtual Quat q_ES() const = 0;
  /// Internals of the last update.
  virtual FilterDiagnostics diagnostics() const = 0;
  /// Restarts from q0_ES.
  virtual void reset(const Quat& q0_ES) = 0;
  /// Registry name.
  virtual std::string name() const = 0;
};

/// A streaming filter by name. Unknown filter, unknown parameter or invalid value give an
/// Error naming it. ts_s is the nominal sample time (VQF coefficients), s.
Result<std::unique_ptr<OrientationFilter>> createFilter(const std::string& name,
                                                        const std::map<std::string, double>& params,
                                                        double ts_s, const Quat& q0_ES = Quat::Identity());

/// Checks a filter name and parameter map without running anything (same errors as
/// createFilter / runFilter).
Result<void> checkFilterParams(const std::string& name, const std::map<std::string, double>& params);

/// Batch run on raw arrays from q0_ES. Per-sample results equal the streaming filter's.
Result<std::vector<Quat>> runFilter(const std::string& name, const std::map<std::string, double>& params,
                                    const BatchInput& in, const Quat& q0_ES, const ProgressFn& progress = {});

/// Batch run on a recording, which must be in SI units (acc m/s^2, gyr rad/s: calibrate or
/// convert raw recordings first) and non-empty. Each sample steps by its own time step from the
/// time stamps (core/sample_timing.hpp, sampleSteps: 1 / rate_hz for a uniform recording, the
/// median step being the nominal one when the rate is unknown). The initial orientation
/// follows `init`.
Result<std::vector<Quat>> runFilter(const std::string& name, const std::map<std::string, double>& params,
                                    const Recording& rec, InitMode init, const ProgressFn& progress = {});

}  // namespace gimballab::core::filters
