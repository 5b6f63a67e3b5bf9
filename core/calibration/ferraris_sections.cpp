#include "core/calibration/ferraris_sections.hpp"

#include "core/io/file_util.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace gimballab::core::calibration {

std::optional<std::size_t> ferrarisLabelIndex(std::string_view label) {
  for (std::size_t i = 0; i < kFerrarisLabels.size(); ++i)
    if (kFerrarisLabels[i] == label) return i;
  return std::nullopt;
}

std::size_t SampleRange::overlap(const SampleRange& o) const {
  const std::size_t b = std::max(start, o.start), e = std::min(end, o.end);
  return e > b ? e - b : 0;
}

std::optional<SampleRange> FerrarisSections::get(std::string_view label) const {
  const auto i = ferrarisLabelIndex(label);
  return i ? ranges[*i] : std::nullopt;
}

bool FerrarisSections::set(std::string_view label, SampleRange range) {
  const auto i = ferrarisLabelIndex(label);
  if (!i) return false;
  ranges[*i] = range;
  return true;
}

std::vector<std::string> FerrarisSections::missing() const {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < ranges.size(); ++i)
    if (!ranges[i]) out.emplace_back(kFerrarisLabels[i]);
  return out;
}

std::vector<std::string> FerrarisSections::validate(std::size_t n) const {
  std::vector<std::string> problems;
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    const std::string label(kFerrarisLabels[i]);
    if (!ranges[i]) {
      problems.push_back("section " + label + " is missing");
      continue;
    }
    const SampleRange& r = *ranges[i];
    if (r.end <= r.start)
      problems.push_back("section " + label + " is empty (start " + std::to_string(r.start) +
                         ", end " + std::to_string(r.end) + ")");
    else if (r.end > n)
      problems.push_back("section " + label + " ends at sample " + std::to_string(r.end) +
                         " but the recording has " + std::to_string(n) + " samples");
  }
  return problems;
}

namespace {

Result<std::size_t> index(const nlohmann::json& v, const std::string& where) {
  // A float is an index only when it is integral and within long long (casting one outside
  // that range is undefined).
  const auto integralFloat = [](double d) {
    return std::isfinite(d) && std::trunc(d) == d && d >= -0x1p63 && d < 0x1p63;
  };
  if (!v.is_number_integer() && !(v.is_number_float() && integralFloat(v.get<double>())))
    return fail(where + ": expected a sample index (integer)");
  const long long i =
      v.is_number_integer() ? v.get<long long>() : static_cast<long long>(v.get<double>());
  if (i < 0) return fail(where + ": negative sample index " + std::to_string(i));
  return static_cast<std::size_t>(i);
}

}  // namespace

Result<FerrarisSections> sectionsFromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object())
    return fail(where + ": section list must be a JSON object {label: {start, end}}");
  nlohmann::json byLabel = j;
  // pandas' DataFrame.to_json() of imucal's section list is column-major.
  if (j.size() == 2 && j.contains("start") && j.contains("end") && j.at("start").is_object() &&
      j.at("end").is_object()) {
    byLabel = nlohmann::json::object();
    for (const auto& [label, v] : j.at("start").items()) byLabel[label]["start"] = v;
    for (const auto& [label, v] : j.at("end").items()) byLabel[label]["end"] = v;
  }
  FerrarisSections out;
  for (const auto& [label, v] : byLabel.items()) {
    const auto i = ferrarisLabelIndex(label);
    if (!i)
      return fail(where + ": unknown section label '" + label +
                  "' (expected x_p, x_a, y_p, y_a, z_p, z_a, x_rot, y_rot, z_rot)");
    const std::string field = where + ": section " + label;
    SampleRange r;
    if (v.is_object()) {
      if (!v.contains("start") || !v.contains("end"))
        return fail(field + ": needs 'start' and 'end'");
      auto s = index(v.at("start"), field + ".start");
      auto e = index(v.at("end"), field + ".end");
      if (!s) return std::unexpected(s.error());
      if (!e) return std::unexpected(e.error());
      r = {*s, *e};
    } else if (v.is_array() && v.size() == 2) {
      auto s = index(v.at(0), field + "[0]");
      auto e = index(v.at(1), field + "[1]");
      if (!s) return std::unexpected(s.error());
      if (!e) return std::unexpected(e.error());
      r = {*s, *e};
    } else {
      return fail(field + ": expected {\"start\": i, \"end\": j}");
    }
    if (r.end <= r.start)
      return fail(field + ": end " + std::to_string(r.end) + " is not after start " +
                  std::to_string(r.start) + " (end is exclusive)");
    out.ranges[*i] = r;
  }
  return out;
}

Result<FerrarisSections> readSectionsFile(const std::string& path) {
  auto j = io::readJsonFile(path, std::uint64_t{16} << 20, "a section list");
  if (!j) return std::unexpected(j.error());
  auto r = sectionsFromJson(*j, path);
  if (!r) return std::unexpected(io::contentErrorOf(r.error(), path));
  return r;
}

nlohmann::ordered_json sectionsToJson(const FerrarisSections& s) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (std::size_t i = 0; i < s.ranges.size(); ++i)
    if (s.ranges[i])
      j[std::string(kFerrarisLabels[i])] = {{"start", s.ranges[i]->start},
                                            {"end", s.ranges[i]->end}};
  return j;
}

Result<std::optional<FerrarisSections>> sectionsFromRecording(const Recording& rec) {
  if (rec.sections.empty()) return std::optional<FerrarisSections>{};
  const std::string file = rec.source_path.empty() ? std::string("recording") : rec.source_path;
  const std::string where = file + " (annotated sections)";
  FerrarisSections out;
  for (const auto& s : rec.sections) {
    const Where at{file, s.start, "section " + s.label};
    const auto i = ferrarisLabelIndex(s.label);
    if (!i)
      return fail(ErrorKind::Sections,
                  where + ": unknown section label '" + s.label +
                      "' (expected x_p, x_a, y_p, y_a, z_p, z_a, x_rot, y_rot, z_rot)",
                  at);
    if (out.ranges[*i])
      return fail(ErrorKind::Sections, where + ": section " + s.label + " appears twice", at);
    if (s.end <= s.start)
      return fail(ErrorKind::Sections,
                  where + ": section " + s.label + ": end " + std::to_string(s.end) +
                      " is not after start " + std::to_string(s.start) + " (end is exclusive)",
                  at);
    out.ranges[*i] = SampleRange{s.start, s.end};
  }
  return std::optional<FerrarisSections>{out};
}

}  // namespace gimballab::core::calibration
