#pragma once
/// \file gimbal_calibration.hpp
/// Gimbal self-calibration from recordings of the gimbal-identify protocol, and the reference
/// orientation of a protocol step with a calibrated gimbal model (docs/ALGORITHMS.md, "Gimbal
/// self-calibration").
///
/// From a recording: the rest detector finds the holds, one per static step of the protocol,
/// in order. Each hold gives the up direction (mean accelerometer reading, normalised) at the
/// step's dials. Between two holds whose steps are joined by exactly one rotation step (one
/// joint turned alone from the first hold's dials to the second's), the gyro samples, less the
/// mean gyro of the two holds (bias), give that joint's axis in the sensor frame as the
/// principal direction of the angular velocity. The recordings must be calibrated (SI units,
/// accelerometer bias, scale and misalignment removed): gravity directions carry the
/// accelerometer's errors one to one.
#include <optional>
#include <string>
#include <vector>

#include "core/evaluation/static_sections.hpp"
#include "core/gimbal/gimbal_identification.hpp"
#include "core/protocols/protocol.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"
#include "core/result_table.hpp"

namespace gimballab::core::evaluation {

/// Settings of the observation extraction.
struct GimbalObservationParams {
  RestSectionParams rest;  ///< hold detector. Default: the evaluation's rest detector.
  /// Gyro samples of a turn count when their rate exceeds this fraction of the turn's largest
  /// rate (slow phases at the ends carry little direction and more noise). Default 0.2.
  double rate_fraction = 0.2;
  /// Least number of samples of a turn (after rate_fraction). Default 20.
  std::size_t min_turn_samples = 20;
  std::vector<std::string> validate() const;
};

/// The observations of one recording of `protocol`. `name` labels messages (file name).
/// Errors: units not SI (ErrorKind::Units), holds found vs static steps (ErrorKind::Sections),
/// a protocol without static steps or turns (ErrorKind::Protocol).
Result<gimbal::IdentificationData> gimbalObservations(const Recording& rec,
                                                      const protocols::Protocol& protocol,
                                                      const std::string& name,
                                                      const GimbalObservationParams& params = {});

/// Observations of every recording (gimbalObservations, labelled by Recording::source_path or
/// "recording N"), then gimbal::identifyGimbal over all of them.
Result<gimbal::GimbalIdentification> identifyGimbalFromRecordings(
    const std::vector<Recording>& recordings, const protocols::Protocol& protocol,
    const GimbalObservationParams& params = {}, const gimbal::IdentificationOptions& options = {});

/// The estimate as a table, one row per gimbal error key (gimbalErrorKeys() order): estimate
/// and standard deviation in degrees, or "not identifiable" for the keys held at 0; the notes
/// give the fit figures. Shown by the guided session's result and written with its report.
ResultTable gimbalIdentificationTable(const gimbal::GimbalIdentification& id);

/// The reference orientation of a protocol step: the ideal chain (ProtocolStep::expected_q_ES)
/// without a gimbal model, or the chain of the calibrated gimbal at the step's dials. The one
/// place where the evaluation's reference is corrected.
math::Quat referenceQ_ES(const protocols::ProtocolStep& step,
                         const std::optional<gimbal::GimbalErrors>& gimbal);

}  // namespace gimballab::core::evaluation
