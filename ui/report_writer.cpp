#include "ui/report_writer.hpp"

#include <QDateTime>
#include <QFile>
#include <QPageLayout>
#include <QPageSize>
#include <QPdfWriter>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>

#include "core/atomic_file.hpp"
#include <map>
#include <set>
#include <sstream>

#include "core/calibration/calibration_report.hpp"
#include "core/evaluation/evaluation.hpp"
#include "core/evaluation/evaluation_tables.hpp"
#include "core/io/recording_loader.hpp"
#include "core/protocols/protocol.hpp"
#include "core/result_table.hpp"
#include "core/session/session_reader.hpp"
#include "ui/report_layout.hpp"

namespace gimballab::ui {

namespace fs = std::filesystem;
namespace cal = core::calibration;
namespace ev = core::evaluation;
namespace ss = core::session;
using nlohmann::json;

namespace {

bool isSqlite(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char head[16] = {};
  f.read(head, 16);
  return f.gcount() == 16 && std::string(head, 15) == "SQLite format 3";
}

bool looksLikeCalibration(const json& j) {
  return j.is_object() && j.contains("K_a") && j.contains("R_g") && j.contains("b_g");
}
bool looksLikeEvaluation(const json& j) {
  return j.is_object() && j.contains("tables") && j.contains("protocol");
}

QString qs(const std::string& s) { return QString::fromStdString(s); }

/// The calibration with its grades: from its stored quality figures when there are some.
cal::CalibrationOutcome outcomeOf(const ReportInputs::Calibration& c,
                                  std::vector<std::string>& notes) {
  if (c.quality.is_object()) {
    cal::FerrarisResult r;
    r.info = c.info;
    if (auto q = cal::qualityFromJson(c.quality, c.name + " quality", r); q)
      return cal::makeCalibrationOutcome(std::move(r), cal::SectionOrigin::Given, {});
    else
      notes.push_back(q.error().message);
  }
  return cal::ungradedOutcome(c.info);
}


/// Sample index -> time, clamped to the recording.
double timeAt(const core::Recording& rec, std::size_t i) {
  if (rec.t_s.empty()) return 0.0;
  return rec.t_s[std::min(i, rec.t_s.size() - 1)];
}

/// The sections of a graded calibration as bands on its recording.
std::vector<TimeBand> sectionBands(const core::Recording& rec, const cal::FerrarisResult& r) {
  std::vector<TimeBand> bands;
  for (const auto& s : r.quality.statics)
    bands.push_back({timeAt(rec, s.range.start), timeAt(rec, s.range.end), s.label, TimeBand::Kind::Static});
  for (const auto& s : r.quality.rotations)
    bands.push_back({timeAt(rec, s.range.start), timeAt(rec, s.range.end), s.label, TimeBand::Kind::Rotation});
  return bands;
}

/// A session's steps as bands: the last outcome of each step and repetition (done, skipped),
/// and every attempt marked for a redo.
std::vector<TimeBand> stepBands(const std::vector<ss::StepRecord>& steps) {
  std::vector<TimeBand> bands;
  std::map<std::pair<int, int>, const ss::StepRecord*> last;
  for (const auto& s : steps) {
    if (!s.start_t_s || !s.end_t_s) continue;
    if (s.status == ss::StepStatus::kRedo)
      bands.push_back({*s.start_t_s, *s.end_t_s, s.step_id + " (redo)", TimeBand::Kind::Redo});
    else if (s.status == ss::StepStatus::kDone || s.status == ss::StepStatus::kSkipped)
      last[{s.repetition, s.step_index}] = &s;
  }
  for (const auto& [key, s] : last)
    bands.push_back({*s->start_t_s, *s->end_t_s, s->step_id,
                     s->status == ss::StepStatus::kSkipped ? TimeBand::Kind::Skipped : TimeBand::Kind::Step});
  std::sort(bands.begin(), bands.end(), [](const TimeBand& a, const TimeBand& b) { return a.t0_s < b.t0_s; });
  return bands;
}

std::string fixed(double v, int d) { return core::formatFixed(v, d); }

/// JSON for print: arrays of plain values on one line (a matrix row per line), two-space indent.
std::string compactJson(const nlohmann::ordered_json& j, int indent) {
  const std::string pad(static_cast<std::size_t>(indent), ' '), in(static_cast<std::size_t>(indent + 2), ' ');
  if (j.is_array()) {
    if (std::all_of(j.begin(), j.end(), [](const auto& e) { return e.is_primitive(); })) return j.dump(-1, ' ', false);
    std::string s = "[\n";
    for (std::size_t k = 0; k < j.size(); ++k)
      s += in + compactJson(j[k], indent + 2) + (k + 1 < j.size() ? ",\n" : "\n");
    return s + pad + "]";
  }
  if (j.is_object()) {
    std::string s = "{\n";
    std::size_t k = 0;
    for (auto it = j.begin(); it != j.end(); ++it, ++k)
      s += in + nlohmann::ordered_json(it.key()).dump() + ": " + compactJson(it.value(), indent + 2) +
           (k + 1 < j.size() ? ",\n" : "\n");
    return s + pad + "}";
  }
  return j.dump();
}

/// A session value that holds a JSON object (the simulated sensor's and gimbal's errors), or
/// nullopt for a plain value.
std::optional<nlohmann::ordered_json> objectValue(const std::string& v) {
  if (v.empty() || v.front() != '{') return std::nullopt;
  auto j = nlohmann::ordered_json::parse(v, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return std::nullopt;
  return j;
}

/// One JSON value for a table cell: "0.21, -0.14, 0.09" for a vector, "[1.01 0 0; 0 0.99 0;
/// 0 0 1]" for a matrix, yes / no, text without quotes.
std::string readableValue(const nlohmann::ordered_json& j) {
  if (j.is_string()) return j.get<std::string>();
  if (j.is_boolean()) return j.get<bool>() ? "yes" : "no";
  if (!j.is_array()) return j.dump();
  const bool matrix = !j.empty() && std::all_of(j.begin(), j.end(), [](const auto& e) { return e.is_array(); });
  std::string out;
  for (std::size_t k = 0; k < j.size(); ++k) {
    if (!matrix) {
      out += (k ? ", " : "") + readableValue(j[k]);
      continue;
    }
    if (k) out += "; ";
    for (std::size_t c = 0; c < j[k].size(); ++c) out += (c ? " " : "") + readableValue(j[k][c]);
  }
  return matrix ? "[" + out + "]" : out;
}

/// The session values that hold JSON objects, each as a key / value table.
std::vector<core::ResultTable> sessionObjectTables(const ReportInputs::Session& s) {
  std::vector<core::ResultTable> out;
  for (const auto& [key, value] : s.meta.values) {
    const auto j = objectValue(value);
    if (!j) continue;
    core::ResultTable t;
    t.title = key == "sim_imu"      ? "Simulated sensor errors (sim_imu)"
              : key == "sim_gimbal" ? "Simulated gimbal errors (sim_gimbal)"
                                    : "Session value " + key;
    t.headers = t.keys = {"field", "value"};
    for (auto it = j->begin(); it != j->end(); ++it)
      t.addRow({core::Cell::label(it.key()), core::Cell::label(readableValue(it.value()))});
    out.push_back(std::move(t));
  }
  return out;
}

core::ResultTable sessionTable(const ReportInputs::Session& s) {
  core::ResultTable t;
  t.title = "Session " + fs::path(s.file).filename().string();
  t.headers = t.keys = {"field", "value"};
  auto row = [&](const std::string& k, const std::string& v) {
    t.addRow({core::Cell::label(k), core::Cell::label(v.empty() ? "-" : v)});
  };
  row("operator", s.meta.operator_name);
  row("sensor", s.meta.sensor_id);
  row("protocol", s.meta.protocol);
  row("created (UTC)", s.meta.created_utc);
  row("closed (UTC)", s.closed_utc);
  row("status", s.status == "open" ? "open (interrupted or still running)" : s.status);
  row("nominal rate (Hz)", s.meta.rate_hz > 0 ? fixed(s.meta.rate_hz, 3) : "");
  row("units", s.meta.units.acc + ", " + s.meta.units.gyr);
  row("written by", "GimbalLab " + s.meta.app_version);
  // Values that are JSON objects get tables of their own (sessionObjectTables).
  for (const auto& [k, v] : s.meta.values) row(k, objectValue(v) ? "see the table '" + k + "' below" : v);
  return t;
}

core::ResultTable stepLogTable(const std::vector<ss::StepRecord>& steps) {
  core::ResultTable t;
  t.title = "Step log: how each step ended (skips and redos with their reasons)";
  t.headers = {"#", "step", "rep.", "status", "start (s)", "end (s)", "length (s)", "logged (UTC)", "reason / note"};
  t.keys = {"step_index", "step", "repetition", "status", "start_s", "end_s", "length_s", "logged_utc", "note"};
  for (const auto& s : steps) {
    if (s.status == ss::StepStatus::kPending || s.status == ss::StepStatus::kActive) continue;
    auto opt = [](const std::optional<double>& v) { return v ? core::Cell::number(*v, 2) : core::Cell::label("-"); };
    t.addRow({core::Cell::integer(s.step_index + 1), core::Cell::label(s.step_id), core::Cell::integer(s.repetition + 1),
              core::Cell::label(std::string(ss::toString(s.status))), opt(s.start_t_s), opt(s.end_t_s),
              s.start_t_s && s.end_t_s ? core::Cell::number(*s.end_t_s - *s.start_t_s, 2) : core::Cell::label("-"),
              core::Cell::label(s.logged_utc.size() >= 19 ? s.logged_utc.substr(11, 8) : s.logged_utc),
              core::Cell::label(s.note)});
  }
  t.notes.push_back("Steps still pending or active are not listed; times are recording times from the first sample.");
  return t;
}

core::ResultTable matrixTable(const ReportInputs::Calibration& c) {
  const auto& i = c.info;
  core::ResultTable t;
  t.title = "Matrices and biases (" + std::string(cal::calTypeName(i.cal_type)) + ", from " +
            i.from_acc_unit.value_or("?") + " / " + i.from_gyr_unit.value_or("?") + " to " + i.acc_unit + " / " +
            i.gyr_unit + ")";
  t.headers = {"", "row", "x", "y", "z"};
  t.keys = {"matrix", "row", "x", "y", "z"};
  const std::pair<const char*, const Eigen::Matrix3d*> ms[] = {
      {"K_a", &i.K_a}, {"R_a", &i.R_a}, {"K_g", &i.K_g}, {"R_g", &i.R_g}, {"K_ga", &i.K_ga}};
  for (const auto& [name, m] : ms)
    for (int r = 0; r < 3; ++r)
      t.addRow({core::Cell::label(r == 0 ? name : ""), core::Cell::integer(r + 1), core::Cell::number((*m)(r, 0), 6),
                core::Cell::number((*m)(r, 1), 6), core::Cell::number((*m)(r, 2), 6)});
  t.addRow({core::Cell::label("b_a"), core::Cell::label(""), core::Cell::number(i.b_a(0), 6),
            core::Cell::number(i.b_a(1), 6), core::Cell::number(i.b_a(2), 6)});
  t.addRow({core::Cell::label("b_g"), core::Cell::label(""), core::Cell::number(i.b_g(0), 6),
            core::Cell::number(i.b_g(1), 6), core::Cell::number(i.b_g(2), 6)});
  if (i.comment) t.notes.push_back("Comment: " + *i.comment);
  return t;
}

core::ResultTable gradeTable(const std::vector<GradeCheck>& checks) {
  core::ResultTable t;
  t.title = "Checks with their limits";
  t.headers = {"section", "figure", "value", "warn above", "fail above", "unit", "grade"};
  t.keys = {"section", "figure", "value", "warn", "fail", "unit", "grade"};
  for (const auto& c : checks)
    t.addRow({core::Cell::label(c.section), core::Cell::label(c.figure), core::Cell::number(c.value, 3),
              core::Cell::number(c.warn, 3), core::Cell::number(c.fail, 3), core::Cell::label(c.unit),
              core::Cell::label(cal::gradeName(c.grade))});
  t.notes.push_back("Limits of docs/ALGORITHMS.md (calibration grades); a figure at or below its warn limit passes.");
  return t;
}

/// Everything the report shows, built once: the writer lays it out, reportTables lists its tables.
struct Content {
  struct Cal {
    const ReportInputs::Calibration* in;
    cal::CalibrationOutcome outcome;
    std::vector<std::string> problems;
    std::vector<GradeCheck> checks;
  };
  struct Eval {
    const ReportInputs::Evaluation* in;
    std::optional<ev::EvaluationResult> result;
    std::string error;
  };
  std::vector<Cal> cals;
  std::vector<Eval> evals;
};

Content contentOf(const ReportInputs& in) {
  Content c;
  for (const auto& k : in.calibrations) {
    Content::Cal x{&k, {}, {}, {}};
    x.outcome = outcomeOf(k, x.problems);
    x.checks = gradeChecks(x.outcome);
    c.cals.push_back(std::move(x));
  }
  for (const auto& e : in.evaluations) {
    Content::Eval x{&e, std::nullopt, {}};
    if (auto r = ev::resultFromJson(e.summary, e.name); r) x.result = std::move(*r);
    else x.error = r.error().message;
    c.evals.push_back(std::move(x));
  }
  return c;
}

bool hasSeries(const ev::EvaluationResult& r) {
  for (const auto& row : r.table)
    if (!row.pitch.per_step_rmse_deg.empty() || !row.roll.per_step_rmse_deg.empty()) return true;
  return false;
}

}  // namespace

core::ResultTable deviceGapTable(const core::Recording& rec) {
  core::ResultTable t;
  t.title = "Device gaps (sample times more than 1.5 sample periods apart)";
  t.headers = {"after (s)", "gap (s)", "samples missing"};
  t.keys = {"t_s", "gap_s", "missing"};
  const double rate = rec.rate_hz > 0 ? rec.rate_hz : 0.0;
  if (rate <= 0 || rec.t_s.size() < 2) {
    t.notes.push_back("No nominal rate: gaps not looked for.");
    return t;
  }
  for (std::size_t i = 1; i < rec.t_s.size(); ++i) {
    const double dt = rec.t_s[i] - rec.t_s[i - 1];
    if (dt > 1.5 / rate)
      t.addRow({core::Cell::number(rec.t_s[i - 1], 3), core::Cell::number(dt, 3),
                core::Cell::integer(std::max(0LL, std::llround(dt * rate) - 1))});
  }
  if (t.rows.empty()) t.notes.push_back("No gaps in the sample times.");
  return t;
}

std::vector<core::ResultTable> reportTables(const ReportInputs& in) {
  std::vector<core::ResultTable> out;
  if (in.session) {
    out.push_back(sessionTable(*in.session));
    for (auto& t : sessionObjectTables(*in.session)) out.push_back(std::move(t));
    out.push_back(stepLogTable(in.session->steps));
  }
  for (const auto& r : in.raw)
    if (in.session) out.push_back(deviceGapTable(r.recording));
  const Content c = contentOf(in);
  for (const auto& k : c.cals) {
    out.push_back(matrixTable(*k.in));
    out.push_back(cal::calibrationTable(k.outcome));
    if (!k.checks.empty()) out.push_back(gradeTable(k.checks));
    if (k.outcome.graded && !k.outcome.result.quality.statics.empty())
      out.push_back(cal::sectionQualityTable(k.outcome));
  }
  for (const auto& e : c.evals)
    if (e.result)
      for (auto& t : evaluationReportTables(*e.result, e.in->summary)) out.push_back(std::move(t));
  return out;
}

core::Result<ReportInputs> collectReportInputs(const std::string& src) {
  ReportInputs in;
  in.source = src;
  std::error_code ec;
  if (!fs::exists(src, ec)) return core::fail(src + ": no such file or folder");
  if (fs::is_regular_file(src, ec)) {
    if (!isSqlite(src)) return core::fail(src + ": not a session file (expected a *.gimbal session or a folder of results)");
    auto reader = core::session::SessionReader::open(src);
    if (!reader) return std::unexpected(reader.error());
    const auto& meta = reader->meta();
    in.title = "GimbalLab session report";
    ReportInputs::Session session;
    session.file = src;
    session.meta = meta;
    session.status = std::string(ss::toString(reader->status()));
    session.closed_utc = reader->closedUtc();
    session.steps = reader->steps();
    session.notes = reader->notes();
    in.session = std::move(session);
    if (auto rec = reader->recording(); !rec)
      in.notes.push_back("The samples were not read: " + rec.error().message);
    else if (rec->n() > 0)
      in.raw.push_back({fs::path(src).filename().string(), *rec, stepBands(reader->steps())});
    for (const auto& r : reader->results()) {
      json j;
      try {
        j = json::parse(r.json);
      } catch (const std::exception&) {
        in.notes.push_back("result '" + r.name + "' is not valid JSON; left out");
        continue;
      }
      if (r.kind == "calibration" || looksLikeCalibration(j)) {
        const json cal = j.contains("calibration") ? j.at("calibration") : j;
        auto c = core::calibration::calibrationFromJson(cal, src + " result " + r.name);
        if (!c) {
          in.notes.push_back(c.error().message);
          continue;
        }
        in.calibrations.push_back({r.name, c->info, j.contains("quality") ? j.at("quality") : json()});
      } else if (r.kind == "evaluation" || looksLikeEvaluation(j)) {
        if (auto e = ev::resultFromJson(j, src + " result " + r.name); e)
          in.evaluations.push_back({r.name, j});
        else
          in.notes.push_back(e.error().message + "; left out");
      }
    }
  } else {
    std::vector<fs::path> files;
    for (auto it = fs::recursive_directory_iterator(src, ec); it != fs::recursive_directory_iterator(); it.increment(ec)) {
      if (ec) break;
      if (it->is_regular_file() && it->path().extension() == ".json") files.push_back(it->path());
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      std::ifstream s(f);
      json j;
      try {
        s >> j;
      } catch (const std::exception&) {
        continue;  // not JSON: not ours
      }
      const std::string rel = fs::relative(f, src, ec).string();
      if (looksLikeCalibration(j)) {
        auto c = core::calibration::calibrationFromJson(j, f.string());
        if (!c) {
          in.notes.push_back(c.error().message);
          continue;
        }
        json quality;
        fs::path q = f;
        q.replace_extension(".quality.json");
        if (fs::exists(q, ec)) {
          std::ifstream qs(q);
          try {
            qs >> quality;
          } catch (const std::exception&) {
            quality = json();
            in.notes.push_back(
                q.string() +
                ": not valid JSON; the calibration is shown without its quality figures");
          }
        }
        in.calibrations.push_back({rel, c->info, quality});
        // The recording it was computed from, when it lies beside it, with the sections used.
        if (quality.is_object()) {
          cal::FerrarisResult r;
          r.info = c->info;
          if (cal::qualityFromJson(quality, q.string(), r))
            for (const auto& e : fs::directory_iterator(f.parent_path(), ec)) {
              const auto ext = e.path().extension().string();
              if (!e.is_regular_file() || (ext != ".csv" && ext != ".bin")) continue;
              auto rec = core::io::loadRecording(e.path().string());
              if (!rec || rec->n() == 0) continue;
              in.raw.push_back({fs::relative(e.path(), src, ec).string(), *rec, sectionBands(*rec, r)});
              break;
            }
        }
      } else if (looksLikeEvaluation(j)) {
        if (auto e = ev::resultFromJson(j, f.string()); e)
          in.evaluations.push_back({rel, j});
        else
          in.notes.push_back(e.error().message + "; left out");
      }
    }
  }
  if (in.calibrations.empty() && in.evaluations.empty())
    return core::fail(src + ": no calibration or evaluation results found (expected imucal calibration JSON or "
                            "summary.json files)");
  return in;
}

core::Result<ReportOutput> writeReportPdf(const ReportInputs& in, const std::string& pdf_path) {
  ReportOutput out;
  const Content content = contentOf(in);
  ReportDocument doc(qs(in.title));

  // Title page: what the report holds and the verdicts at a glance.
  QStringList summary;
  summary << QObject::tr("Source: %1").arg(qs(in.source));
  summary << QObject::tr("Created %1 UTC by GimbalLab %2")
                 .arg(QDateTime::currentDateTimeUtc().toString(QStringLiteral("yyyy-MM-dd HH:mm")),
                      QStringLiteral(GIMBALLAB_VERSION));
  if (in.session) {
    const auto& m = in.session->meta;
    summary << QObject::tr("Session of sensor %1 by %2, protocol %3, started %4 UTC (%5)")
                   .arg(qs(m.sensor_id.empty() ? "-" : m.sensor_id), qs(m.operator_name.empty() ? "-" : m.operator_name),
                        qs(m.protocol), qs(m.created_utc.substr(0, 19)).replace(QLatin1Char('T'), QLatin1Char(' ')),
                        qs(in.session->status));
  }
  for (const auto& k : content.cals)
    summary << QObject::tr("Calibration %1: %2")
                   .arg(qs(k.in->name),
                        k.outcome.graded ? QObject::tr("grade %1").arg(QString::fromLatin1(cal::gradeName(k.outcome.grades.overall.grade)))
                                         : QObject::tr("no quality figures (not graded)"));
  for (const auto& e : content.evals) {
    if (!e.result) continue;
    double best = std::numeric_limits<double>::infinity();
    std::string who;
    for (const auto& row : e.result->table) {
      const double v = e.result->axis == "roll" ? row.roll.rmse_mean_deg : row.pitch.rmse_mean_deg;
      if (std::isfinite(v) && v < best) best = v, who = row.sensor + " / " + row.filter;
    }
    if (std::isfinite(best))
      summary << QObject::tr("Evaluation %1: lowest %2 RMSE %3° (%4)")
                     .arg(qs(e.result->protocol), qs(e.result->axis), qs(fixed(best, 3)), qs(who));
    else
      summary << QObject::tr("Evaluation %1").arg(qs(e.result->protocol));
  }
  doc.titleBlock(qs(in.title), summary);
  const std::size_t items = content.cals.size() + content.evals.size() + in.raw.size() + (in.session ? 1 : 0);
  if (items > 1) doc.contents();
  if (!in.notes.empty()) {
    doc.heading(2, QObject::tr("Notes"), false);
    for (const auto& n : in.notes) doc.paragraph(qs(n), true);
  }
  doc.pageBreak();

  if (in.session) {
    out.items.push_back({"session", in.session->file});
    doc.heading(1, QObject::tr("Session"));
    doc.table(sessionTable(*in.session));
    for (const auto& t : sessionObjectTables(*in.session)) doc.table(t);
    doc.table(stepLogTable(in.session->steps));
    if (!in.session->notes.empty()) {
      doc.heading(2, QObject::tr("Operator notes"), false);
      for (const auto& n : in.session->notes)
        doc.paragraph((n.t_s ? QStringLiteral("t = %1 s: ").arg(qs(fixed(*n.t_s, 1))) : QString()) + qs(n.text));
    }
  }
  for (const auto& r : in.raw) {
    out.items.push_back({"recording", r.name});
    doc.heading(1, QObject::tr("Raw data: %1").arg(qs(r.name)));
    doc.paragraph(QObject::tr("%1 samples at %2 Hz over %3 s; bands: the %4.")
                      .arg(r.recording.n())
                      .arg(qs(fixed(r.recording.rate_hz, 1)))
                      .arg(qs(fixed(r.recording.t_s.empty() ? 0.0 : r.recording.t_s.back(), 1)))
                      .arg(in.session ? QObject::tr("steps of the step log (grey: done, red: skipped, amber: marked for a redo)")
                                      : QObject::tr("calibration's sections (blue: static, orange: rotation)")),
                  true);
    const core::Recording* rec = &r.recording;
    const std::vector<TimeBand>* bands = &r.bands;
    doc.chart([rec, bands](QCustomPlot* p, const ChartStyle& s) { plotRawData(p, *rec, *bands, s); }, 290);
    for (const auto& w : r.recording.warnings) doc.paragraph(qs(w.message), true);
    if (in.session) doc.table(deviceGapTable(r.recording));
  }
  for (const auto& k : content.cals) {
    out.items.push_back({"calibration", k.in->name});
    doc.heading(1, QObject::tr("Calibration: %1").arg(qs(k.in->name)));
    for (const auto& n : k.problems) doc.paragraph(qs(n), true);
    doc.table(matrixTable(*k.in));
    doc.table(cal::calibrationTable(k.outcome));
    if (!k.checks.empty()) {
      doc.heading(2, QObject::tr("Grades: %1").arg(QString::fromLatin1(cal::gradeName(k.outcome.grades.overall.grade))), false);
      const std::vector<GradeCheck>* checks = &k.checks;
      doc.chart([checks](QCustomPlot* p, const ChartStyle& s) { plotGrades(p, *checks, s); },
                60.0 + 9.5 * static_cast<double>(k.checks.size()));
      doc.table(gradeTable(k.checks));
    }
    if (k.outcome.graded && !k.outcome.result.quality.statics.empty()) {
      doc.heading(2, QObject::tr("Sections"), false);
      doc.table(cal::sectionQualityTable(k.outcome));
    }
  }
  for (const auto& e : content.evals) {
    out.items.push_back({"evaluation", e.in->name});
    if (!e.result) {
      doc.heading(1, QObject::tr("Evaluation: %1").arg(qs(e.in->name)));
      doc.paragraph(qs(e.error), true);
      continue;
    }
    const std::vector<core::ResultTable> tables = evaluationReportTables(*e.result, e.in->summary);
    doc.heading(1, QObject::tr("Evaluation: %1").arg(qs(e.result->protocol)));
    doc.paragraph(QObject::tr("From %1").arg(qs(e.in->name)), true);
    if (hasSeries(*e.result)) {
      const ev::EvaluationResult* r = &*e.result;
      doc.chart([r](QCustomPlot* p, const ChartStyle& s) { plotStepErrors(p, *r, s); }, 230);
    }
    for (const auto& t : tables) doc.table(t);
  }
  // Appendix: the calibration files as they are.
  std::vector<std::pair<std::string, std::string>> files;
  for (const auto& c : in.calibrations)
    if (auto text = cal::calibrationToJsonString(c.info)) files.emplace_back(c.name, *text);
  std::vector<std::string> printed;
  for (const auto& [name, text] : files) {
    try {
      printed.push_back(compactJson(nlohmann::ordered_json::parse(text), 0));
    } catch (const std::exception&) {
      printed.push_back(text);
    }
  }
  if (!files.empty()) {
    doc.pageBreak();
    doc.heading(1, QObject::tr("Appendix: calibration files"));
    doc.paragraph(QObject::tr("The calibration JSON as written (imucal form); the same files are attached to this PDF."), true);
    for (std::size_t k = 0; k < files.size(); ++k) {
      doc.heading(2, qs(files[k].first));
      doc.monospace(qs(printed[k]));
    }
  }

  // Drawn into a temporary file beside the target and renamed when complete (core/atomic_file):
  // a failure or a kill half-way leaves the old report, never a cut PDF.
  auto written = core::writeFileAtomicVia(pdf_path, [&](const std::string& temp) -> core::Result<void> {
    QPdfWriter writer(QString::fromStdString(temp));
    writer.setPageSize(QPageSize(QPageSize::A4));
    writer.setPageMargins(QMarginsF(18, 14, 18, 12), QPageLayout::Millimeter);
    writer.setResolution(300);
    writer.setTitle(qs(in.title));
    writer.setCreator(QStringLiteral("GimbalLab " GIMBALLAB_VERSION));
    for (const auto& [name, text] : files)
      writer.addFileAttachment(qs(fs::path(name).filename().string()), QByteArray::fromStdString(text),
                               QStringLiteral("application/json"));
    auto pages = doc.write(writer, pdf_path);
    if (!pages) return std::unexpected(pages.error());
    out.pages = *pages;
    return {};
  });
  if (!written) return std::unexpected(written.error());
  if (!QFile::exists(qs(pdf_path)))
    return core::fail(core::ErrorKind::Io, pdf_path + ": the PDF was not written", {pdf_path});
  return out;
}

core::Result<void> writeReportCsv(const ReportInputs& in, const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    return core::fail(core::ErrorKind::Io, dir + ": cannot create folder (" + ec.message() + ")",
                      {dir});
  core::ResultTable entries;
  entries.title = "Calibration matrices and biases, one row per entry";
  entries.headers = entries.keys = {"calibration", "matrix", "row", "col", "value"};
  for (const auto& c : in.calibrations) {
    const auto& i = c.info;
    const std::pair<const char*, const Eigen::Matrix3d*> ms[] = {
        {"K_a", &i.K_a}, {"R_a", &i.R_a}, {"K_g", &i.K_g}, {"R_g", &i.R_g}, {"K_ga", &i.K_ga}};
    for (const auto& [name, m] : ms)
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k)
          entries.addRow({core::Cell::label(c.name), core::Cell::label(name), core::Cell::integer(r),
                          core::Cell::integer(k), core::Cell::number((*m)(r, k), 6)});
    for (const auto& [name, v] : {std::pair{"b_a", &i.b_a}, std::pair{"b_g", &i.b_g}})
      for (int r = 0; r < 3; ++r)
        entries.addRow({core::Cell::label(c.name), core::Cell::label(name), core::Cell::integer(r),
                        core::Cell::integer(0), core::Cell::number((*v)(r), 6)});
  }
  if (auto w = core::writeCsv(entries, (fs::path(dir) / "calibrations.csv").string()); !w) return w;
  std::set<std::string> written;
  for (const auto& e : in.evaluations) {
    auto r = ev::resultFromJson(e.summary, e.name);
    if (!r) return std::unexpected(r.error());
    std::string stem = r->protocol.empty() ? std::string("evaluation") : r->protocol;
    for (char& ch : stem)
      if (ch == '/' || ch == '\\') ch = '_';
    std::string name = stem + "_summary.csv";
    for (int k = 2; !written.insert(name).second; ++k)
      name = stem + "_" + std::to_string(k) + "_summary.csv";
    if (auto w = core::writeCsv(ev::summaryTable(*r), (fs::path(dir) / name).string()); !w) return w;
  }
  return {};
}

}  // namespace gimballab::ui
