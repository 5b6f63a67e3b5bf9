#include "core/calibration/calibrate_recording.hpp"

namespace gimballab::core::calibration {

Result<CalibrationRun> calibrateRecording(const Recording& rec, const CalibrationRequest& request) {
  auto chosen = chooseSections(rec, request.sections);
  if (!chosen) return std::unexpected(chosen.error());
  auto computed = computeFerraris(rec, chosen->sections, request.params);
  if (!computed) return request.name.empty() ? std::unexpected(computed.error()) : failWith(computed.error(), request.name + ": ");
  CalibrationRun run;
  run.timing = analyseTiming(rec, computed->rate_hz);
  run.outcome = makeCalibrationOutcome(std::move(*computed), chosen->origin, chosen->description, request.limits);
  run.sections = std::move(*chosen);
  return run;
}

}  // namespace gimballab::core::calibration
