#pragma once
/// \file protocol.hpp
/// Protocol definitions are data (resources/protocols/*.json): a list of steps with dial
/// settings, holds and rotations. The wizard, the simulator, section matching and the
/// evaluation all read the same definition. Expected orientations are derived from the ideal
/// gimbal model here, never typed by hand.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/gimbal/gimbal_model.hpp"
#include "core/result.hpp"

namespace gimballab::core::protocols {

using gimbal::DialAngles;
using gimbal::Joint;
using math::Quat;
using math::Vec3;

/// What a step asks of the operator.
enum class StepKind {
  Static,    ///< set the dials, then hold still for at least hold_s
  Rotation,  ///< turn one joint by angle_deg while recording (calibration turn or a step)
  Move       ///< reposition without a data requirement (e.g. loosen the bearing clamp)
};
std::string stepKindName(StepKind k);

/// One step of a protocol.
struct ProtocolStep {
  std::string id;           ///< unique within the protocol, e.g. "x_p", "step_03"
  StepKind kind = StepKind::Static;
  DialAngles dials;         ///< target setting (static, move) or start setting (rotation), deg
  double hold_s = 0.0;      ///< minimum hold for static steps, s
  double duration_s = 0.0;  ///< typical duration of the motion (rotation or move), s
  std::string instruction;  ///< short text for the operator
  std::string section;      ///< imucal section label (x_p ... z_rot) or empty
  std::optional<Joint> joint;  ///< joint turned by a rotation step
  double angle_deg = 0.0;   ///< dial travel of a rotation, deg (positive = clockwise from tip)

  // Derived from the ideal gimbal model when the protocol is loaded:
  Quat expected_q_ES = Quat::Identity();  ///< orientation at `dials`
  DialAngles end_dials;                   ///< dials after the step
  Vec3 rotation_axis_S = Vec3::Zero();    ///< rotation axis in the sensor frame (unit)
  /// Right-handed rotation angle about rotation_axis_S, deg (a clockwise turn about an axis
  /// pointing up is negative: imucal's -360).
  double rotation_angle_deg = 0.0;
  std::string up_axis;                    ///< sensor axis pointing up at `dials`, e.g. "+X"
};

/// A whole protocol.
struct Protocol {
  std::string name;         ///< file stem and CLI name, e.g. "ferraris-gimbal"
  std::string title;        ///< human title
  std::string description;  ///< a paragraph for the setup page
  std::string purpose;      ///< "calibration", "evaluation" or "construction-check"
  std::string method;       ///< "ferraris", "steps18", "defined-steps", "construction-z", "construction-y"
  std::string device;       ///< "gimbal", "cube" or "turntable"
  std::string axis;         ///< evaluated angle for evaluation protocols: "pitch" or "roll"
  int repetitions = 1;      ///< suggested repetitions
  double expected_angle_deg = -360.0;  ///< calibration turns: imucal's expected angle
  /// Margin removed at each end of a static section by the thesis' peak method, samples.
  int static_margin_samples = 500;
  std::vector<ProtocolStep> steps;
  std::string source_path;  ///< file it was loaded from

  /// Indices of the static steps, in order.
  std::vector<std::size_t> staticSteps() const;
  /// The step with this id, or nullptr.
  const ProtocolStep* step(const std::string& id) const;
};

/// Parses a protocol definition; `where` names the source in messages.
Result<Protocol> parseProtocol(const std::string& json_text, const std::string& where);
/// Loads one protocol file.
Result<Protocol> loadProtocolFile(const std::string& path);
/// Folders searched for protocols, in order: $GIMBALLAB_PROTOCOLS (colon-separated), then
/// core::dataSearchPath("protocols") (the user's $XDG_DATA_HOME/gimballab/protocols, the
/// installed share/gimballab/protocols, ...; core/resource_paths.hpp).
std::vector<std::string> protocolSearchPath();
/// All protocols found on the search path (first definition of a name wins), sorted by name.
/// Files that fail to parse are reported in `problems` and skipped.
std::vector<Protocol> loadAllProtocols(std::vector<std::string>* problems = nullptr);
/// The protocol of this name from the search path, with a message listing the known names.
Result<Protocol> findProtocol(const std::string& name);
/// JSON description of a protocol (name, title, steps with derived fields) for `protocols --json`.
nlohmann::json protocolToJson(const Protocol& p);

}  // namespace gimballab::core::protocols
