#include "core/protocols/protocol.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/io/file_util.hpp"
#include "core/resource_paths.hpp"

namespace gimballab::core::protocols {

namespace fs = std::filesystem;
using nlohmann::json;

std::string stepKindName(StepKind k) {
  switch (k) {
    case StepKind::Static: return "static";
    case StepKind::Rotation: return "rotation";
    case StepKind::Move: return "move";
  }
  return "?";
}

std::vector<std::size_t> Protocol::staticSteps() const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < steps.size(); ++i)
    if (steps[i].kind == StepKind::Static) out.push_back(i);
  return out;
}

const ProtocolStep* Protocol::step(const std::string& id) const {
  for (const auto& s : steps)
    if (s.id == id) return &s;
  return nullptr;
}

namespace {

Result<double> number(const json& obj, const char* key, const std::string& where, std::optional<double> dflt) {
  if (!obj.contains(key)) {
    if (dflt) return *dflt;
    return fail(where + ": missing field '" + key + "'");
  }
  const json& v = obj.at(key);
  if (!v.is_number()) return fail(where + ": field '" + key + "' must be a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) return fail(where + ": field '" + key + "' is not finite");
  return d;
}

Result<std::string> text(const json& obj, const char* key, const std::string& where, std::optional<std::string> dflt) {
  if (!obj.contains(key)) {
    if (dflt) return *dflt;
    return fail(where + ": missing field '" + key + "'");
  }
  if (!obj.at(key).is_string()) return fail(where + ": field '" + key + "' must be a string");
  return obj.at(key).get<std::string>();
}

#define GL_TRY(var, expr)                              \
  auto var##_r = (expr);                               \
  if (!var##_r) return std::unexpected(var##_r.error()); \
  auto var = *var##_r

Result<DialAngles> parseDials(const json& obj, const std::string& where, const DialAngles& dflt) {
  if (!obj.contains("dials")) return dflt;
  const json& d = obj.at("dials");
  if (!d.is_object()) return fail(where + ": 'dials' must be an object {bearing, outer, inner}");
  for (const auto& [key, v] : d.items())
    if (key != "bearing" && key != "outer" && key != "inner")
      return fail(where + ": unknown dial '" + key + "' (expected bearing, outer, inner)");
  DialAngles out = dflt;
  GL_TRY(b, number(d, "bearing", where + " dials", dflt.bearing_deg));
  GL_TRY(o, number(d, "outer", where + " dials", dflt.outer_deg));
  GL_TRY(i, number(d, "inner", where + " dials", dflt.inner_deg));
  out.bearing_deg = b;
  out.outer_deg = o;
  out.inner_deg = i;
  return out;
}

const std::set<std::string> kSections{"x_p", "x_a", "y_p", "y_a", "z_p", "z_a", "x_rot", "y_rot", "z_rot"};

void deriveStep(ProtocolStep& s) {
  s.expected_q_ES = gimbal::GimbalModel::idealQ_ES(s.dials);
  s.up_axis = gimbal::axisUp(s.expected_q_ES).axis;
  s.end_dials = s.dials;
  if (s.kind == StepKind::Rotation && s.joint) {
    gimbal::dial(s.end_dials, *s.joint) += s.angle_deg;
    // The joint axis in the sensor frame at the start setting. A positive dial angle is a
    // clockwise turn seen from the axis tip: a right-handed rotation by -angle about the axis.
    const gimbal::GimbalModel ideal;
    const auto axes = ideal.axes(s.dials);
    const Vec3 axis_E = *s.joint == Joint::Bearing ? axes.bearing_E : *s.joint == Joint::Outer ? axes.outer_E : axes.inner_E;
    Vec3 axis_S = s.expected_q_ES.conjugate() * axis_E;
    // Snap tiny numerical residue so axes read as exact unit vectors.
    for (int k = 0; k < 3; ++k)
      if (std::abs(axis_S(k)) < 1e-12) axis_S(k) = 0.0;
    s.rotation_axis_S = axis_S.normalized();
    s.rotation_angle_deg = -s.angle_deg;
  }
}

}  // namespace

namespace {
Result<Protocol> parseProtocolText(const std::string& json_text, const std::string& where);
}  // namespace

Result<Protocol> parseProtocol(const std::string& json_text, const std::string& where) {
  auto p = parseProtocolText(json_text, where);
  if (!p) {
    // Every problem of the definition is a Protocol error of its file (JSON syntax: Format).
    Error e = p.error();
    if (e.kind == ErrorKind::Other) e.kind = ErrorKind::Protocol;
    if (e.where.file.empty()) e.where.file = where;
    return std::unexpected(std::move(e));
  }
  return p;
}

namespace {
Result<Protocol> parseProtocolText(const std::string& json_text, const std::string& where) {
  json j;
  try {
    j = json::parse(json_text);
  } catch (const json::exception& e) {  // syntax, and numbers beyond double range
    return fail(ErrorKind::Format, where + ": not valid JSON (" + std::string(e.what()) + ")",
                {where});
  }
  if (!j.is_object()) return fail(where + ": a protocol must be a JSON object");
  if (j.contains("format") && j.at("format") != "gimballab-protocol")
    return fail(where + ": 'format' must be \"gimballab-protocol\"");
  if (j.contains("version")) {
    if (!j.at("version").is_number_integer()) return fail(where + ": 'version' must be an integer");
    if (j.at("version").get<int>() > 1)
      return fail(where + ": protocol format version " + std::to_string(j.at("version").get<int>()) + " is newer than this GimbalLab understands (1)");
  }
  Protocol p;
  GL_TRY(name, text(j, "name", where, std::nullopt));
  if (name.empty()) return fail(where + ": 'name' must not be empty");
  p.name = name;
  GL_TRY(title, text(j, "title", where, name));
  p.title = title;
  GL_TRY(desc, text(j, "description", where, std::string()));
  p.description = desc;
  GL_TRY(purpose, text(j, "purpose", where, std::nullopt));
  if (purpose != "calibration" && purpose != "evaluation" && purpose != "construction-check")
    return fail(where + ": 'purpose' must be calibration, evaluation or construction-check, not '" + purpose + "'");
  p.purpose = purpose;
  GL_TRY(method, text(j, "method", where, std::nullopt));
  p.method = method;
  GL_TRY(device, text(j, "device", where, std::string("gimbal")));
  if (device != "gimbal" && device != "cube" && device != "turntable")
    return fail(where + ": 'device' must be gimbal, cube or turntable, not '" + device + "'");
  p.device = device;
  GL_TRY(axis, text(j, "axis", where, std::string()));
  if (!axis.empty() && axis != "pitch" && axis != "roll")
    return fail(where + ": 'axis' must be pitch or roll, not '" + axis + "'");
  p.axis = axis;
  GL_TRY(reps, number(j, "repetitions", where, 1.0));
  if (reps < 1 || reps != std::floor(reps)) return fail(where + ": 'repetitions' must be a positive integer");
  p.repetitions = static_cast<int>(reps);
  GL_TRY(expected, number(j, "expected_angle_deg", where, -360.0));
  p.expected_angle_deg = expected;
  GL_TRY(margin, number(j, "static_margin_samples", where, 500.0));
  if (margin < 0) return fail(where + ": 'static_margin_samples' must not be negative");
  p.static_margin_samples = static_cast<int>(margin);

  if (!j.contains("steps") || !j.at("steps").is_array() || j.at("steps").empty())
    return fail(where + ": 'steps' must be a non-empty list");
  DialAngles current;
  std::set<std::string> ids, sections;
  std::size_t index = 0;
  for (const json& js : j.at("steps")) {
    ++index;
    const std::string sw = where + " step " + std::to_string(index);
    if (!js.is_object()) return fail(sw + ": a step must be an object");
    ProtocolStep s;
    GL_TRY(id, text(js, "id", sw, std::nullopt));
    if (id.empty() || !ids.insert(id).second) return fail(sw + ": id '" + id + "' is empty or repeated");
    s.id = id;
    const std::string sid = where + " step '" + id + "'";
    GL_TRY(kind, text(js, "kind", sid, std::nullopt));
    if (kind == "static") s.kind = StepKind::Static;
    else if (kind == "rotation") s.kind = StepKind::Rotation;
    else if (kind == "move") s.kind = StepKind::Move;
    else return fail(sid + ": kind must be static, rotation or move, not '" + kind + "'");
    // Rotations start where the previous step left the dials unless they say otherwise.
    GL_TRY(dials, parseDials(js, sid, current));
    s.dials = dials;
    GL_TRY(hold, number(js, "hold_s", sid, s.kind == StepKind::Static ? std::nullopt : std::optional<double>(0.0)));
    if (hold < 0) return fail(sid + ": hold_s must not be negative");
    s.hold_s = hold;
    GL_TRY(dur, number(js, "duration_s", sid, s.kind == StepKind::Rotation ? std::nullopt : std::optional<double>(0.0)));
    if (dur < 0 || (s.kind == StepKind::Rotation && dur <= 0)) return fail(sid + ": duration_s must be positive");
    s.duration_s = dur;
    GL_TRY(instr, text(js, "instruction", sid, std::nullopt));
    s.instruction = instr;
    GL_TRY(section, text(js, "section", sid, std::string()));
    if (!section.empty()) {
      if (!kSections.count(section)) return fail(sid + ": unknown section label '" + section + "' (x_p, x_a, y_p, y_a, z_p, z_a, x_rot, y_rot, z_rot)");
      if (!sections.insert(section).second) return fail(sid + ": section '" + section + "' is used twice");
    }
    s.section = section;
    if (s.kind == StepKind::Rotation) {
      GL_TRY(jname, text(js, "joint", sid, std::nullopt));
      auto joint = gimbal::jointFromName(jname);
      if (!joint) return fail(sid + ": " + joint.error().message);
      s.joint = *joint;
      GL_TRY(angle, number(js, "angle_deg", sid, std::nullopt));
      if (angle == 0.0) return fail(sid + ": angle_deg must not be 0");
      s.angle_deg = angle;
    }
    deriveStep(s);
    current = s.end_dials;
    p.steps.push_back(std::move(s));
  }
  if (p.purpose == "calibration" && p.method == "ferraris") {
    for (const auto& label : kSections)
      if (!sections.count(label)) return fail(where + ": a Ferraris protocol needs a step for section '" + label + "'");
  }
  p.source_path = where;
  return p;
}

/// Protocol definitions are a few KiB; anything this big is not one (and is not read whole).
constexpr std::uint64_t kMaxProtocolBytes = std::uint64_t{16} << 20;
}  // namespace

Result<Protocol> loadProtocolFile(const std::string& path) {
  auto text = io::readSmallFile(path, kMaxProtocolBytes, "a protocol file");
  if (!text) return std::unexpected(text.error());
  return parseProtocol(*text, path);
}

std::vector<std::string> protocolSearchPath() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("GIMBALLAB_PROTOCOLS")) {
    std::string s(env);
    std::size_t start = 0;
    while (start <= s.size()) {
      const std::size_t colon = s.find(':', start);
      const std::string part = s.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
      if (!part.empty()) dirs.push_back(part);
      if (colon == std::string::npos) break;
      start = colon + 1;
    }
  }
  for (auto& dir : dataSearchPath("protocols")) dirs.push_back(std::move(dir));
  return dirs;
}

std::vector<Protocol> loadAllProtocols(std::vector<std::string>* problems) {
  std::map<std::string, Protocol> byName;
  for (const auto& dir : protocolSearchPath()) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir, ec))
      if (entry.path().extension() == ".json") files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      auto p = loadProtocolFile(f.string());
      if (!p) {
        if (problems) problems->push_back(p.error().message);
        continue;
      }
      byName.emplace(p->name, std::move(*p));
    }
  }
  std::vector<Protocol> out;
  for (auto& [name, p] : byName) out.push_back(std::move(p));
  return out;
}

Result<Protocol> findProtocol(const std::string& name) {
  std::vector<std::string> problems;
  auto all = loadAllProtocols(&problems);
  for (auto& p : all)
    if (p.name == name) return p;
  // A path to a protocol file works too.
  std::error_code ec;
  if (fs::is_regular_file(name, ec)) return loadProtocolFile(name);
  std::string known;
  for (const auto& p : all) known += (known.empty() ? "" : ", ") + p.name;
  std::string msg = "unknown protocol '" + name + "' (known: " + (known.empty() ? "none found" : known) + ")";
  if (!problems.empty()) msg += "; also: " + problems.front();
  return fail(msg);
}

json protocolToJson(const Protocol& p) {
  json steps = json::array();
  for (const auto& s : p.steps) {
    json js = {{"id", s.id},
               {"kind", stepKindName(s.kind)},
               {"dials", {{"bearing", s.dials.bearing_deg}, {"outer", s.dials.outer_deg}, {"inner", s.dials.inner_deg}}},
               {"hold_s", s.hold_s},
               {"duration_s", s.duration_s},
               {"instruction", s.instruction},
               {"up_axis", s.up_axis},
               {"expected_q_ES", {s.expected_q_ES.w(), s.expected_q_ES.x(), s.expected_q_ES.y(), s.expected_q_ES.z()}}};
    if (!s.section.empty()) js["section"] = s.section;
    if (s.kind == StepKind::Rotation) {
      js["joint"] = gimbal::jointName(*s.joint);
      js["angle_deg"] = s.angle_deg;
      js["rotation_axis_S"] = {s.rotation_axis_S.x(), s.rotation_axis_S.y(), s.rotation_axis_S.z()};
      js["rotation_angle_deg"] = s.rotation_angle_deg;
    }
    steps.push_back(std::move(js));
  }
  return {{"name", p.name},           {"title", p.title},     {"description", p.description},
          {"purpose", p.purpose},     {"method", p.method},   {"device", p.device},
          {"axis", p.axis},           {"repetitions", p.repetitions},
          {"expected_angle_deg", p.expected_angle_deg},
          {"static_margin_samples", p.static_margin_samples},
          {"n_steps", p.steps.size()}, {"n_static", p.staticSteps().size()},
          {"source", p.source_path},  {"steps", steps}};
}

}  // namespace gimballab::core::protocols
