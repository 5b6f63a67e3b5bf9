// `info FILE [--json] [--from-units ACC,GYR] [--rate-hz HZ]`: what a recording file is.
#include <charconv>
#include <cmath>
#include <iomanip>

#include "cli/command.hpp"
#include "core/io/recording_loader.hpp"
#include "core/sample_timing.hpp"

namespace gimballab::cli {

namespace {
struct InfoOptions {
  std::string file;
  bool json = false;
  std::string from_units;
  double rate_hz = 0.0;
};

double metaNumber(const core::Recording& r, const std::string& key) {
  auto it = r.metadata.find(key);
  double v = std::nan("");
  if (it == r.metadata.end()) return v;
  const std::string& t = it->second;
  const auto res = std::from_chars(t.data(), t.data() + t.size(), v);  // '.' decimal in any locale
  return res.ec == std::errc() ? v : std::nan("");
}

std::string meta(const core::Recording& r, const std::string& key) {
  auto it = r.metadata.find(key);
  return it == r.metadata.end() ? std::string() : it->second;
}

std::vector<std::string> sensorsOf(const core::Recording& r) {
  std::vector<std::string> s;
  if (r.format == "nilspod") {
    std::string list = meta(r, "enabled_sensors");
    std::size_t pos = 0;
    while (pos < list.size()) {
      std::size_t e = list.find(", ", pos);
      if (e == std::string::npos) e = list.size();
      s.push_back(list.substr(pos, e - pos));
      pos = e + 2;
    }
    return s;
  }
  s = {"gyro", "acc"};
  if (!r.mag_uT.empty()) s.push_back("mag");
  if (!r.ref_q_ES.empty())
    s.push_back(r.format == "hdf5-broad" ? "optical_reference" : "reference_orientation");
  if (!r.true_q_ES.empty()) s.push_back("ground_truth");
  for (const auto& [name, v] : r.extra) s.push_back(name);
  return s;
}

int runInfo(const InfoOptions& o) {
  int failed = kExitOk;
  auto rec = loadInput(o.file, o.from_units, o.rate_hz, failed);
  if (!rec) return failed;
  core::Recording& r = *rec;
  nlohmann::ordered_json j;
  j["file"] = o.file;
  j["format"] = r.format;
  j["n_samples"] = r.n();
  j["sampling_rate_hz"] = r.rate_hz;
  j["duration_s"] = r.duration_s();
  j["sensors"] = sensorsOf(r);
  j["units"] = {{"acc", r.units.acc}, {"gyr", r.units.gyr}};
  if (r.format == "nilspod") {
    j["firmware"] = meta(r, "firmware");
    j["sensor_id"] = r.sensor_id;
    j["acc_range_g"] = metaNumber(r, "acc_range_g");
    j["gyro_range_dps"] = metaNumber(r, "gyro_range_dps");
    j["start_time_utc"] = r.start_time_utc;
    j["hardware_version"] = meta(r, "hardware_version");
    j["mac_address"] = meta(r, "mac_address");
    j["header_n_samples"] = static_cast<long long>(metaNumber(r, "header_n_samples"));
    j["lost_samples"] = static_cast<long long>(metaNumber(r, "lost_samples"));
  } else if (!r.sensor_id.empty()) {
    j["sensor_id"] = r.sensor_id;
  }
  if (r.format == "csv") j["csv_dialect"] = meta(r, "csv_dialect");
  if (r.format == "hdf5-broad") {
    j["reference_nan_rows"] = static_cast<long long>(metaNumber(r, "reference_nan_rows"));
    std::size_t scored = 0;
    for (auto m : r.movement) scored += m;
    j["movement_samples"] = scored;
    j["info"] = meta(r, "info");
  }
  if (!r.sections.empty()) {
    nlohmann::ordered_json sec = nlohmann::ordered_json::object();
    for (const auto& s : r.sections) sec[s.label] = {{"start", s.start}, {"end", s.end}};
    j["imucal_sections"] = std::move(sec);
  }
  const core::SampleTiming tm = core::analyseTiming(r);
  {
    nlohmann::ordered_json t;
    t["nominal_rate_hz"] = tm.nominal_rate_hz;
    t["measured_rate_hz"] = tm.measured_rate_hz;
    t["gaps"] = tm.gaps;
    t["missing_samples"] = tm.missing_samples;
    t["longest_gap_s"] = tm.longest_gap_s;
    t["longest_gap_sample"] = tm.gaps > 0 ? nlohmann::ordered_json(tm.longest_gap_index) : nlohmann::ordered_json(nullptr);
    t["irregular_steps"] = tm.irregular_steps;
    t["non_increasing_steps"] = tm.non_increasing;
    t["uniform"] = tm.uniform;
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    for (std::size_t k = 0; k < tm.gap_list.size() && k < 100; ++k) {
      const auto& g = tm.gap_list[k];
      list.push_back({{"sample", g.index}, {"t_s", g.start_s}, {"span_s", g.span_s}, {"missing", g.missing}});
    }
    t["gap_list"] = std::move(list);
    j["timing"] = std::move(t);
  }
  j["warnings"] = core::warningTexts(r);
  nlohmann::ordered_json details = nlohmann::ordered_json::array();
  for (const auto& w : r.warnings) {
    nlohmann::ordered_json d = {
        {"kind", std::string(core::toString(w.kind))}, {"message", w.message}, {"file", w.where.file}};
    d["line"] = w.where.line ? nlohmann::ordered_json(*w.where.line) : nlohmann::ordered_json(nullptr);
    d["field"] = w.where.field;
    details.push_back(std::move(d));
  }
  j["warning_details"] = std::move(details);
  if (o.json) {
    printJson(j);
    return kExitOk;
  }
  std::cout << o.file << "\n";
  std::cout << "  format:         " << r.format;
  if (r.format == "csv") std::cout << " (" << meta(r, "csv_dialect") << ")";
  std::cout << "\n  samples:        " << r.n() << "\n";
  std::cout << "  sampling rate:  " << r.rate_hz << " Hz\n";
  std::cout << "  duration:       " << std::fixed << std::setprecision(3) << r.duration_s()
            << " s\n"
            << std::defaultfloat;
  std::cout << "  units:          acc " << r.units.acc << ", gyr " << r.units.gyr << "\n";
  std::string sensors;
  for (const auto& s : sensorsOf(r)) sensors += (sensors.empty() ? "" : ", ") + s;
  std::cout << "  sensors:        " << sensors << "\n";
  if (r.format == "nilspod") {
    std::cout << "  firmware:       " << meta(r, "firmware") << "\n";
    std::cout << "  sensor id:      " << r.sensor_id << " (MAC " << meta(r, "mac_address") << ")\n";
    std::cout << "  ranges:         acc +-" << meta(r, "acc_range_g") << " g, gyro +-"
              << meta(r, "gyro_range_dps") << " deg/s\n";
    std::cout << "  start (UTC):    " << r.start_time_utc << "\n";
  }
  if (!r.sections.empty()) {
    std::string sections;
    for (const auto& s : r.sections)
      sections += (sections.empty() ? "" : ", ") + s.label + " " + std::to_string(s.start) + "-" +
                  std::to_string(s.end);
    std::cout << "  sections:       " << sections << "\n";
  }
  if (r.format == "hdf5-broad")
    std::cout << "  reference NaN rows: " << meta(r, "reference_nan_rows") << "\n";
  std::cout << "  timing:         " << core::timingSummary(tm) << "\n";
  if (r.warnings.empty()) std::cout << "  warnings:       none\n";
  for (const auto& w : r.warnings) std::cout << "  warning: " << w.message << "\n";
  return kExitOk;
}
}  // namespace

void addInfo(CLI::App& app) {
  auto o = std::make_shared<InfoOptions>();
  auto* sub = app.add_subcommand(
      "info", "What a recording file is: format, samples, rate, sensors, warnings");
  sub->add_option("file", o->file, "Recording (NilsPod .bin, CSV, BROAD .hdf5, session)")
      ->required();
  sub->add_flag("--json", o->json, "Print one JSON object");
  sub->add_option("--from-units", o->from_units,
                  "Units of CSV columns without units, ACC,GYR (e.g. a.u.,a.u.)");
  sub->add_option("--rate-hz", o->rate_hz, "Sampling rate for CSVs without a time column, Hz");
  sub->callback([o] { exitCode() = runInfo(*o); });
}

}  // namespace gimballab::cli
