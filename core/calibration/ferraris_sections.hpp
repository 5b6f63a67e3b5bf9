#pragma once
/// \file ferraris_sections.hpp
/// The nine sections of a Ferraris calibration session in imucal's section-list form
/// (docs/FORMATS.md, "imucal section list"): `{label: {start, end}}`, sample indices, end
/// exclusive. `_p` = that sensor axis points up (+g on it), `_a` = it points down; `_rot` = a
/// full turn about that axis.
#include <array>
#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::calibration {

/// Section labels in imucal's order: the six static positions, then the three rotations.
inline constexpr std::array<std::string_view, 9> kFerrarisLabels = {
    "x_p", "x_a", "y_p", "y_a", "z_p", "z_a", "x_rot", "y_rot", "z_rot"};
/// Number of static sections (the first six labels).
inline constexpr std::size_t kStaticSections = 6;

/// Index of a label in kFerrarisLabels, or nullopt.
std::optional<std::size_t> ferrarisLabelIndex(std::string_view label);

/// Samples [start, end) of a recording.
struct SampleRange {
  std::size_t start = 0;  ///< first sample
  std::size_t end = 0;    ///< one past the last sample
  /// Number of samples.
  std::size_t size() const { return end > start ? end - start : 0; }
  /// Number of samples shared with `o`.
  std::size_t overlap(const SampleRange& o) const;
  /// Same start and end.
  bool operator==(const SampleRange&) const = default;
};

/// The nine sections; any may be missing while being edited.
struct FerrarisSections {
  std::array<std::optional<SampleRange>, 9> ranges;  ///< in kFerrarisLabels order

  /// Range of a label (nullopt if missing or the label is unknown).
  std::optional<SampleRange> get(std::string_view label) const;
  /// Sets a label's range; false if the label is unknown.
  bool set(std::string_view label, SampleRange range);
  /// Labels that have no range, in kFerrarisLabels order.
  std::vector<std::string> missing() const;
  /// Problems for a recording of n samples: missing labels, empty ranges, ranges past the end.
  /// Empty when the sections can be used.
  std::vector<std::string> validate(std::size_t n) const;
};

/// Parses a section list. Accepts `{label: {start, end}}` (docs/FORMATS.md) and the column-major
/// form pandas writes for imucal's section-list DataFrame (`{"start": {label: i}, "end": {...}}`).
/// Unknown labels are an error naming them; missing labels are allowed (see validate()).
Result<FerrarisSections> sectionsFromJson(const nlohmann::json& j, const std::string& where);
/// Reads a section-list JSON file.
Result<FerrarisSections> readSectionsFile(const std::string& path);
/// `{label: {start, end}}` in kFerrarisLabels order, present labels only.
nlohmann::ordered_json sectionsToJson(const FerrarisSections& s);
/// The Ferraris sections annotated in the file (rec.sections, filled by a loader from imucal's
/// `part` column); nullopt when there are none, an Error of kind Sections naming the label when
/// one is not a Ferraris label, appears twice or is empty.
Result<std::optional<FerrarisSections>> sectionsFromRecording(const Recording& rec);

}  // namespace gimballab::core::calibration
