#include "core/calibration/section_source.hpp"

#include <cmath>
#include <filesystem>

#include "core/calibration/auto_sections.hpp"

namespace gimballab::core::calibration {

const char* toString(SectionOrigin o) {
  switch (o) {
    case SectionOrigin::Given: return "given";
    case SectionOrigin::File: return "file";
    case SectionOrigin::Annotated: return "annotated";
    case SectionOrigin::Sidecar: return "sidecar";
    case SectionOrigin::Automatic: break;
  }
  return "auto";
}

namespace {

/// First problem of a section list on `n` samples, empty when all nine are usable.
std::string firstProblem(const FerrarisSections& s, std::size_t n) {
  const auto problems = s.validate(n);
  return problems.empty() ? std::string() : problems.front();
}

}  // namespace

Result<SectionChoice> chooseSections(const Recording& rec, const SectionRequest& req) {
  SectionChoice out;
  std::string passedOver;  // why earlier sources were not taken
  const auto note = [&](const std::string& what) {
    out.notes.push_back(what);
    passedOver += (passedOver.empty() ? "" : "; ") + what;
  };

  if (req.given) {
    const std::string why = firstProblem(*req.given, rec.n());
    if (why.empty()) {
      out.sections = *req.given;
      out.origin = SectionOrigin::Given;
      out.description = req.given_description.empty() ? "sections given" : req.given_description;
      return out;
    }
    note((req.given_description.empty() ? std::string("given sections") : req.given_description) + ": " + why);
  }
  if (!req.file.empty()) {
    auto s = readSectionsFile(req.file);
    if (!s) return std::unexpected(s.error());
    const std::string why = firstProblem(*s, rec.n());
    if (!why.empty())
      return fail(ErrorKind::Sections, req.file + ": " + why, {req.file, {}, {}, {}});
    out.sections = *s;
    out.origin = SectionOrigin::File;
    out.path = req.file;
    out.description = "sections from " + std::filesystem::path(req.file).filename().string();
    return out;
  }
  if (req.use_annotated) {
    auto a = sectionsFromRecording(rec);
    if (!a) return std::unexpected(a.error());
    if (*a) {
      const std::string why = firstProblem(**a, rec.n());
      if (why.empty()) {
        out.sections = **a;
        out.origin = SectionOrigin::Annotated;
        out.description = "sections annotated in the recording";
        return out;
      }
      note("sections annotated in the recording: " + why);
    }
  }
  if (req.use_sidecar && !rec.source_path.empty()) {
    const std::filesystem::path src(rec.source_path);
    for (const auto& cand : {std::filesystem::path(rec.source_path + ".sections.json"),
                             src.parent_path() / (src.stem().string() + "_sections.json")}) {
      std::error_code ec;
      if (!std::filesystem::exists(cand, ec)) continue;
      auto s = readSectionsFile(cand.string());
      if (!s) return std::unexpected(s.error());
      const std::string why = firstProblem(*s, rec.n());
      if (why.empty()) {
        out.sections = *s;
        out.origin = SectionOrigin::Sidecar;
        out.path = cand.string();
        out.description = "sections from " + cand.filename().string();
        return out;
      }
      note(cand.filename().string() + ": " + why);
      break;
    }
  }
  if (!req.allow_automatic)
    return fail(ErrorKind::Sections,
                rec.source_path + ": no usable sections" + (passedOver.empty() ? "" : " (" + passedOver + ")"),
                {rec.source_path, {}, {}, {}});
  AutoSectionParams ap;
  ap.rate_hz = rec.rate_hz;
  ap.expected_turn_deg = std::abs(req.expected_turn_deg) > 0 ? std::abs(req.expected_turn_deg) : 360.0;
  auto a = autoSections(rec, ap);
  if (!a) {
    Error e = a.error();
    e.kind = ErrorKind::Sections;
    if (!passedOver.empty()) e.message = passedOver + "; automatic sections: " + e.message;
    return std::unexpected(std::move(e));
  }
  out.sections = a->sections;
  out.origin = SectionOrigin::Automatic;
  out.description = "sections detected automatically";
  out.notes.insert(out.notes.end(), a->notes.begin(), a->notes.end());
  return out;
}

}  // namespace gimballab::core::calibration
