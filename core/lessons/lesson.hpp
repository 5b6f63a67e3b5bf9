#pragma once
/// \file lesson.hpp
/// Lessons for a lecture or a lab course, as data (resources/lessons/*.json): a lesson is a
/// list of slides; a slide has a title, its text, optionally a gimbal setting (the dials the
/// gimbal shows while the slide is up) and optionally a live experiment (lesson_experiments.hpp)
/// with its parameters. The lesson player (ui/lesson_player.hpp) shows them; this loader checks
/// them and names the file and the field of anything wrong.
///
/// Form:
///   {"id": "drift", "title": "...", "summary": "...", "order": 4,
///    "slides": [{"title": "...", "text": "paragraphs, blank line between them",
///                "gimbal": {"bearing_deg": 0, "outer_deg": 90, "inner_deg": 0},
///                "experiment": {"kind": "drift", "params": {"bias_dps": 0.5}}}]}
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/gimbal/gimbal_model.hpp"
#include "core/result.hpp"

namespace gimballab::core::lessons {

/// The live experiments a slide can run.
enum class ExperimentKind {
  Representations,  ///< q_ES, rotation matrix and Euler ZYX side by side as the dials turn
  GimbalLock,       ///< the gimbal's lock margin against the Euler singularity (pitch 90 deg)
  SensorView,       ///< what the accelerometer and the gyroscope read at the dials
  Drift,            ///< gyro integration against Madgwick / Mahony / VQF, with bias and noise
  Ferraris,         ///< Ferraris poses and turns with injected sensor errors, and its calibration
  Steps,            ///< the 18 deg method against defined steps, with gimbal construction errors
};
/// "representations", "gimbal_lock", "sensor_view", "drift", "ferraris", "steps".
const char* experimentName(ExperimentKind k);
std::optional<ExperimentKind> experimentFromName(const std::string& name);

/// A parameter an experiment takes: its default and its range (what the sliders offer).
struct ExperimentParam {
  std::string name;
  std::string unit;
  std::string title;
  double def = 0.0, min = 0.0, max = 1.0;
};
/// The parameters of `k`, in slider order.
const std::vector<ExperimentParam>& experimentParams(ExperimentKind k);

struct Experiment {
  ExperimentKind kind = ExperimentKind::Representations;
  std::map<std::string, double> params;  ///< every parameter of the kind (defaults filled in)
};

struct Slide {
  std::string title;
  std::string text;                          ///< paragraphs separated by blank lines
  std::optional<gimbal::DialAngles> gimbal;  ///< the gimbal setting of the slide
  std::optional<Experiment> experiment;
};

struct Lesson {
  std::string id;
  std::string title;
  std::string summary;
  int order = 0;  ///< position in the course (lessons are listed by order, then id)
  std::vector<Slide> slides;
  std::string file;  ///< where it was read from
};

/// A lesson from its JSON. Errors: ErrorKind::Format with where.file = `file` and where.field
/// the JSON path of the offending field ("slides[2].experiment.params.bias_dps").
Result<Lesson> lessonFromJson(const nlohmann::json& j, const std::string& file);
/// Reads and checks one lesson file (ErrorKind::Io when unreadable, Format when not JSON).
Result<Lesson> loadLesson(const std::string& path);

/// All lessons of a folder (*.json), in course order, and the errors of the files that did not
/// load (each names its file and field).
struct LessonSet {
  std::vector<Lesson> lessons;
  std::vector<Error> errors;
};
LessonSet loadLessons(const std::string& dir);
/// The lessons of every folder of the data search path (resource_paths.hpp, kind "lessons");
/// the first lesson of an id wins, as for protocols.
LessonSet loadCourse();

}  // namespace gimballab::core::lessons
