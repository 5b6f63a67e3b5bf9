#pragma once
/// \file section_source.hpp
/// Where the nine Ferraris sections of a calibration come from: the one policy used by the
/// guided session, the calibration workspace and `gimballab-cli calibrate`
/// (docs/ARCHITECTURE.md, "Calibration flow"). In order of preference:
///   1. an explicit section list (a file the user chose, or sections the caller already has:
///      the guided session's steps),
///   2. sections annotated in the recording itself (imucal annotated CSV, session results),
///   3. a section list next to the recording (`FILE.sections.json`, `FILE_sections.json`),
///   4. automatic detection (autoSections).
/// A source that is present but malformed is an error naming it, never silently skipped.
#include <optional>
#include <string>
#include <vector>

#include "core/calibration/ferraris_sections.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::calibration {

/// Where a section list came from.
enum class SectionOrigin {
  Given,      ///< passed in by the caller (guided steps, sections the user edited)
  File,       ///< read from a section list file the user named
  Annotated,  ///< stored in the recording (imucal CSV sections, session)
  Sidecar,    ///< a section list file next to the recording
  Automatic   ///< found by autoSections
};
/// "given", "file", "annotated", "sidecar", "auto" (the CLI's `source` values).
const char* toString(SectionOrigin o);

/// What to look for.
struct SectionRequest {
  std::optional<FerrarisSections> given;  ///< sections the caller has (preferred when valid)
  std::string given_description;          ///< how they were made, for the text
  std::string file;                       ///< a section list file to read (error if unreadable)
  bool use_annotated = true;              ///< take sections stored in the recording
  bool use_sidecar = false;               ///< look for a section list next to rec.source_path
  bool allow_automatic = true;            ///< fall back to autoSections
  double expected_turn_deg = 360.0;       ///< |expected rotation angle| for autoSections, deg
};

/// The sections chosen and why.
struct SectionChoice {
  FerrarisSections sections;
  SectionOrigin origin = SectionOrigin::Automatic;
  std::string description;         ///< "sections from the guided steps", "sections from x.json"
  std::string path;                ///< the file they came from (File, Sidecar)
  std::vector<std::string> notes;  ///< automatic detection's notes, why a source was passed over
};

/// Applies the policy above. Errors: ErrorKind::Sections when no source gives nine valid
/// sections (the message names why each one failed), Io / Format for an unreadable file.
Result<SectionChoice> chooseSections(const Recording& rec, const SectionRequest& request);

}  // namespace gimballab::core::calibration
