#include "core/protocols/step_log_alignment.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/calibration/auto_sections.hpp"
#include "core/math/rotation.hpp"

namespace gimballab::core::protocols {

namespace {

std::string fmt(double v, int prec = 1) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

std::string stepName(const Protocol& p, const TimedStep& s) {
  std::string name = "step " + std::to_string(s.step + 1) + " '" + s.step_id + "'";
  if (s.step < p.steps.size() && !p.steps[s.step].section.empty())
    name += " (" + p.steps[s.step].section + ")";
  if (s.repetition > 0) name += " of repetition " + std::to_string(s.repetition + 1);
  return name;
}

/// Prefix sums over the recording for O(1) window queries.
class WindowSums {
 public:
  WindowSums(const Recording& rec, const std::vector<bool>& rest, const Vec3& gyr_bias) : m_t(rec.t_s) {
    const std::size_t n = rec.n();
    m_rest.assign(n + 1, 0.0);
    m_acc.assign(n + 1, Vec3::Zero());
    m_rot.assign(n + 1, Vec3::Zero());
    const double dt0 = rec.rate_hz > 0 ? 1.0 / rec.rate_hz : 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      m_rest[i + 1] = m_rest[i] + (rest[i] ? 1.0 : 0.0);
      const double an = rec.acc_m_s2[i].norm();
      m_acc[i + 1] = m_acc[i] + (an > 0 ? Vec3(rec.acc_m_s2[i] / an) : Vec3::Zero());
      const double dt = i == 0 ? dt0 : rec.t_s[i] - rec.t_s[i - 1];
      m_rot[i + 1] = m_rot[i] + (rec.gyr_rad_s[i] - gyr_bias) * dt;
    }
  }
  /// Samples with time in [ta, tb).
  calibration::SampleRange range(double ta, double tb) const {
    const auto a = std::lower_bound(m_t.begin(), m_t.end(), ta);
    const auto b = std::lower_bound(a, m_t.end(), tb);
    return {static_cast<std::size_t>(a - m_t.begin()), static_cast<std::size_t>(b - m_t.begin())};
  }
  double restFraction(const calibration::SampleRange& r) const {
    return r.size() == 0 ? 0.0 : (m_rest[r.end] - m_rest[r.start]) / static_cast<double>(r.size());
  }
  Vec3 accDirection(const calibration::SampleRange& r) const {
    const Vec3 s = m_acc[r.end] - m_acc[r.start];
    return s.norm() > 0 ? Vec3(s.normalized()) : Vec3::Zero();
  }
  /// Integrated bias-free rate, rad.
  Vec3 rotation(const calibration::SampleRange& r) const { return m_rot[r.end] - m_rot[r.start]; }

 private:
  const std::vector<double>& m_t;
  std::vector<double> m_rest;
  std::vector<Vec3> m_acc, m_rot;
};

/// Agreement of one logged step with the data when the computer clock maps to recording
/// time by +c, 0..1; negative when the step does not take part in the score.
double stepScore(const Protocol& p, const TimedStep& s, const WindowSums& w, double c, const StepAlignParams& prm) {
  if (s.skipped || s.step >= p.steps.size()) return -1.0;
  const ProtocolStep& ps = p.steps[s.step];
  if (ps.kind == StepKind::Static) {
    const double ta = (s.done_s - s.mark_s > 0.2 ? s.mark_s : s.shown_s) + c;
    const auto r = w.range(ta, s.done_s + c);
    if (r.size() == 0) return 0.0;
    const Vec3 dir = w.accDirection(r);
    if (dir.isZero()) return 0.0;
    const double off = math::angleBetween_deg(dir, math::upInSensor(ps.expected_q_ES)) / prm.pose_width_deg;
    return w.restFraction(r) * std::exp(-off * off);
  }
  if (ps.kind == StepKind::Rotation) {
    const double target = std::abs(ps.rotation_angle_deg);
    if (!(target > 0)) return -1.0;
    const auto r = w.range(s.shown_s + c - prm.slack_s, s.done_s + c + prm.slack_s);
    if (r.size() == 0) return 0.0;
    const double ang = std::abs(w.rotation(r).dot(ps.rotation_axis_S)) * math::kDegPerRad;
    return std::max(0.0, 1.0 - std::abs(ang - target) / target);
  }
  return -1.0;
}

double totalScore(const Protocol& p, const std::vector<TimedStep>& log, const WindowSums& w, double c,
                  const StepAlignParams& prm) {
  double sum = 0.0;
  int n = 0;
  for (const auto& s : log) {
    const double v = stepScore(p, s, w, c, prm);
    if (v < 0) continue;
    sum += v;
    ++n;
  }
  return n > 0 ? sum / n : 0.0;
}

struct Plateau {
  double lo = 0.0, hi = 0.0, score = -1.0;
  double mid() const { return 0.5 * (lo + hi); }
};

/// The best-scoring run of grid offsets in [lo, hi] (step h); among equal runs the one
/// nearest to `prefer`.
Plateau bestPlateau(const std::vector<double>& grid, const std::vector<double>& score, double prefer) {
  const double best = *std::max_element(score.begin(), score.end());
  const double eps = 1e-9 + 1e-6 * std::abs(best);
  Plateau out;
  double bestDist = 0.0;
  for (std::size_t i = 0; i < grid.size();) {
    if (score[i] < best - eps) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < grid.size() && score[j + 1] >= best - eps) ++j;
    Plateau pl{grid[i], grid[j], best};
    const double d = std::abs(pl.mid() - prefer);
    if (out.score < 0 || d < bestDist) {
      out = pl;
      bestDist = d;
    }
    i = j + 1;
  }
  return out;
}

Plateau searchOffsets(const Protocol& p, const std::vector<TimedStep>& log, const WindowSums& w, double lo,
                      double hi, double step, double prefer, const StepAlignParams& prm) {
  std::vector<double> grid, score;
  for (double c = lo; c <= hi + 1e-9; c += step) {
    grid.push_back(c);
    score.push_back(totalScore(p, log, w, c, prm));
  }
  return bestPlateau(grid, score, prefer);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// TimedStepLog

TimedStepLog::TimedStepLog(Protocol protocol, int repetitions)
    : m_protocol(std::move(protocol)), m_reps(std::max(1, repetitions)) {}

void TimedStepLog::begin(double now_s) {
  m_started = true;
  m_step = 0;
  m_rep = 0;
  m_holding = false;
  m_shown_s = now_s;
  m_finished = m_protocol.steps.empty();
}

Result<void> TimedStepLog::mark(double now_s) {
  if (!m_started) return fail("the session has not started");
  if (m_finished) return fail("all steps are done");
  const ProtocolStep& s = m_protocol.steps[m_step];
  if (s.kind == StepKind::Static) {
    m_holding = true;
    m_mark_s = now_s;
    if (s.hold_s <= 0.0) tick(now_s);
    return {};
  }
  complete(now_s, false, "");
  return {};
}

void TimedStepLog::tick(double now_s) {
  if (!m_started || m_finished || !m_holding) return;
  const double hold = m_protocol.steps[m_step].hold_s;
  if (now_s - m_mark_s >= hold) complete(m_mark_s + hold, false, "");
}

void TimedStepLog::redo(double now_s) {
  if (!m_started || m_finished) return;
  m_holding = false;
  m_shown_s = now_s;
}

Result<void> TimedStepLog::skip(const std::string& reason, double now_s) {
  if (reason.empty()) return fail("a skipped step needs a reason");
  if (!m_started) return fail("the session has not started");
  if (m_finished) return fail("all steps are done");
  complete(now_s, true, reason);
  return {};
}

double TimedStepLog::holdRemaining_s(double now_s) const {
  if (!m_started || m_finished) return 0.0;
  const double hold = m_protocol.steps[m_step].hold_s;
  return m_holding ? std::max(0.0, hold - (now_s - m_mark_s)) : hold;
}

std::vector<TimedStep> TimedStepLog::takeCompleted() {
  std::vector<TimedStep> out(m_done.begin() + static_cast<std::ptrdiff_t>(m_taken), m_done.end());
  m_taken = m_done.size();
  return out;
}

void TimedStepLog::complete(double done_s, bool skipped, const std::string& note) {
  const ProtocolStep& s = m_protocol.steps[m_step];
  TimedStep t;
  t.step = m_step;
  t.step_id = s.id;
  t.repetition = m_rep;
  t.kind = s.kind;
  t.shown_s = m_shown_s;
  t.mark_s = (s.kind == StepKind::Static && m_holding) ? m_mark_s : m_shown_s;
  t.done_s = std::max(done_s, t.mark_s);
  t.skipped = skipped;
  t.note = note;
  m_done.push_back(t);
  m_holding = false;
  m_shown_s = t.done_s;
  if (++m_step >= m_protocol.steps.size()) {
    m_step = 0;
    if (++m_rep >= m_reps) {
      m_finished = true;
      m_rep = m_reps - 1;
      m_step = m_protocol.steps.size();
    }
  }
}

session::StepRecord toStepRecord(const TimedStep& t) {
  session::StepRecord r;
  r.step_index = static_cast<int>(t.step);
  r.step_id = t.step_id;
  r.repetition = t.repetition;
  r.status = t.skipped ? session::StepStatus::kSkipped : session::StepStatus::kDone;
  r.start_t_s = t.mark_s;
  r.end_t_s = t.done_s;
  char shown[64];
  std::snprintf(shown, sizeof shown, "%.3f", t.shown_s);
  r.note = t.skipped ? t.note : std::string("logged on the computer clock; shown at ") + shown;
  return r;
}

TimedStepLog rebuildTimedStepLog(const Protocol& protocol, int repetitions, double started_s,
                                 std::span<const session::StepRecord> records) {
  TimedStepLog log(protocol, repetitions);
  log.begin(started_s);
  for (const auto& r : records) {
    if (log.finished()) break;
    if (r.start_sample || !r.start_t_s || !r.end_t_s) continue;
    if (r.step_index != static_cast<int>(log.step()) || r.repetition != log.repetition()) continue;
    if (r.status == session::StepStatus::kSkipped) {
      (void)log.skip(r.note.empty() ? std::string("skipped") : r.note, *r.end_t_s);
    } else if (r.status == session::StepStatus::kDone) {
      if (protocol.steps[log.step()].kind == StepKind::Static) {
        (void)log.mark(*r.start_t_s);
        log.tick(*r.end_t_s);
      } else {
        (void)log.mark(*r.end_t_s);
      }
    }
  }
  (void)log.takeCompleted();  // already in the records
  return log;
}

// ---------------------------------------------------------------------------------------------
// Alignment

std::vector<std::string> StepAlignParams::validate() const {
  std::vector<std::string> p;
  const auto pos = [&](double v, const char* name, bool zeroOk) {
    if (!std::isfinite(v) || v < 0.0 || (!zeroOk && v == 0.0))
      p.push_back(std::string(name) + " must be finite and " + (zeroOk ? ">= 0" : "> 0") + ", got " + fmt(v, 3));
  };
  pos(search_s, "search_s", true);
  pos(search_step_s, "search_step_s", false);
  pos(pose_width_deg, "pose_width_deg", false);
  pos(after_done_s, "after_done_s", true);
  pos(slack_s, "slack_s", true);
  pos(rotation_margin_s, "rotation_margin_s", true);
  pos(turn_tolerance, "turn_tolerance", false);
  return p;
}

Result<StepAlignment> alignStepLog(const Protocol& protocol, const std::vector<TimedStep>& log, const Recording& rec,
                                   std::optional<double> rec_start_clock_s, const StepAlignParams& params) {
  const std::string what = "aligning the step log" + (rec.source_path.empty() ? std::string() : " to " + rec.source_path);
  if (const auto p = params.validate(); !p.empty()) return fail(what + ": " + p.front());
  if (!rec.units.isSi())
    return fail(what + ": the recording is in " + rec.units.acc + " / " + rec.units.gyr +
                "; give its units (m/s^2 and rad/s are needed)");
  if (rec.n() < 2 || !(rec.rate_hz > 0)) return fail(what + ": the recording has no usable samples or rate");
  double clockMin = 0, clockMax = 0;
  bool any = false;
  for (const auto& s : log) {
    if (s.step >= protocol.steps.size())
      return fail(what + ": logged step " + std::to_string(s.step + 1) + " is not in protocol '" + protocol.name + "'");
    if (!std::isfinite(s.shown_s) || !std::isfinite(s.done_s) || s.done_s < s.shown_s)
      return fail(what + ": " + stepName(protocol, s) + " has invalid logged times");
    if (s.skipped) continue;
    clockMin = any ? std::min(clockMin, s.shown_s) : s.shown_s;
    clockMax = any ? std::max(clockMax, s.done_s) : s.done_s;
    any = true;
  }
  if (!any) return fail(what + ": the log has no completed step");

  calibration::AutoSectionParams sp;
  sp.rate_hz = rec.rate_hz;
  auto seg = calibration::segmentRestMotion(rec, sp);
  if (!seg) return fail(what + ": " + seg.error().message);
  std::vector<bool> rest(rec.n(), false);
  for (const auto& s : seg->segments)
    if (s.rest)
      for (std::size_t i = s.range.start; i < std::min(s.range.end, rec.n()); ++i) rest[i] = true;
  const WindowSums w(rec, rest, seg->gyr_bias);

  StepAlignment out;
  if (!rec_start_clock_s) rec_start_clock_s = rec.first_sample_unix_s;
  double lo, hi, prefer;
  if (rec_start_clock_s) {
    out.from_timestamps = true;
    const double c0 = rec.t_s.front() - *rec_start_clock_s;
    lo = c0 - params.search_s;
    hi = c0 + params.search_s;
    prefer = c0;
    const double recEnd = rec.t_s.back();
    if (clockMax + c0 < rec.t_s.front() - params.search_s || clockMin + c0 > recEnd + params.search_s)
      return fail(what + ": by the time stamps the logged steps (" + fmt(clockMax - clockMin) +
                  " s) lie outside the recording (" + fmt(rec.duration_s()) +
                  " s); was the right file imported?");
  } else {
    const double slack = 5.0;
    lo = rec.t_s.front() - clockMin - slack;
    hi = rec.t_s.back() - clockMax + slack;
    if (hi < lo)
      return fail(what + ": the recording (" + fmt(rec.duration_s()) + " s) is shorter than the logged steps (" +
                  fmt(clockMax - clockMin) + " s)");
    prefer = 0.5 * (lo + hi);
  }
  const double h = params.search_step_s;
  Plateau coarse = searchOffsets(protocol, log, w, lo, hi, h, prefer, params);
  Plateau fine = searchOffsets(protocol, log, w, coarse.lo - h, coarse.hi + h, h / 10.0, coarse.mid(), params);
  const double c = fine.mid();
  out.clock_to_recording_s = c;
  out.correction_s = rec_start_clock_s ? c - (rec.t_s.front() - *rec_start_clock_s) : 0.0;
  out.score = fine.score;
  if (!(out.score > 0.05))
    return fail(what + ": none of the logged holds and turns matches the data (best agreement " +
                fmt(100 * out.score, 0) + " %); was the right file imported?");

  const double fs = rec.rate_hz;
  const auto n = rec.n();
  const auto samplesOf = [&](double s) { return static_cast<std::size_t>(std::llround(s * fs)); };
  for (const auto& s : log) {
    const ProtocolStep& ps = protocol.steps[s.step];
    StepMarker m;
    m.step = s.step;
    m.step_id = s.step_id.empty() ? ps.id : s.step_id;
    m.repetition = s.repetition;
    m.kind = ps.kind;
    m.section = ps.section;
    m.span_final = true;
    m.note = s.note;
    if (s.skipped) {
      m.status = EngineStepStatus::Skipped;
      out.markers.push_back(m);
      continue;
    }
    m.status = EngineStepStatus::Done;
    calibration::SampleRange span;
    const std::string name = stepName(protocol, s);
    if (ps.kind == StepKind::Static) {
      const double ta = (s.done_s - s.mark_s > 0.2 ? s.mark_s : s.shown_s) + c;
      const auto hold = w.range(ta, s.done_s + c);
      const auto bound = w.range(s.shown_s + c - params.slack_s, s.done_s + c + params.after_done_s);
      const calibration::AutoSegment* best = nullptr;
      std::size_t bestOverlap = 0;
      for (const auto& g : seg->segments) {
        if (!g.rest) continue;
        const std::size_t ov = g.range.overlap(hold);
        if (ov > bestOverlap) {
          bestOverlap = ov;
          best = &g;
        }
      }
      if (best && hold.size() > 0 && 2 * bestOverlap >= hold.size()) {
        span = {std::max(best->range.start, bound.start), std::min(best->range.end, bound.end)};
        ++out.refined;
        const double off = math::angleBetween_deg(best->acc_dir, math::upInSensor(ps.expected_q_ES));
        if (off > 3.0 * params.pose_width_deg)
          out.warnings.push_back(name + ": held still, but gravity is " + fmt(off) + " deg from the expected " +
                                 ps.up_axis + " up");
        m.note = "rest segment " + fmt(rec.t_s[span.start], 2) + "-" + fmt(rec.t_s[span.end - 1], 2) + " s";
      } else {
        span = hold.size() > 0 ? hold : bound;
        ++out.unrefined;
        out.warnings.push_back(name + ": no rest in its logged hold " + fmt(s.mark_s + c, 1) + "-" +
                               fmt(s.done_s + c, 1) + " s of the recording; the logged span is used");
      }
    } else if (ps.kind == StepKind::Rotation) {
      const auto wide = w.range(s.shown_s + c - params.slack_s, s.done_s + c + params.slack_s);
      // The logged span also holds the move to the start pose: take the run of motion
      // segments whose rotation is nearest to the protocol's turn about its axis.
      std::vector<calibration::SampleRange> moving;
      for (const auto& g : seg->segments)
        if (!g.rest && g.range.size() > 0 && 2 * g.range.overlap(wide) >= g.range.size()) moving.push_back(g.range);
      std::optional<calibration::SampleRange> motion;
      double bestCost = 0.0;
      const double target = std::abs(ps.rotation_angle_deg);
      for (std::size_t i = 0; i < moving.size(); ++i)
        for (std::size_t j = i; j < moving.size(); ++j) {
          const calibration::SampleRange r{moving[i].start, moving[j].end};
          const Vec3 rot = w.rotation(r) * math::kDegPerRad;
          const double on = rot.dot(ps.rotation_axis_S);
          const double cost = std::abs(std::abs(on) - target) + (rot - on * ps.rotation_axis_S).norm();
          if (!motion || cost < bestCost) {
            motion = r;
            bestCost = cost;
          }
        }
      if (motion) {
        const std::size_t mg = samplesOf(params.rotation_margin_s);
        span = {motion->start > mg ? motion->start - mg : 0, std::min(n, motion->end + mg)};
        span = {std::max(span.start, std::min(wide.start, motion->start)), std::min(span.end, std::max(wide.end, motion->end))};
        m.angle_deg = w.rotation(*motion).dot(ps.rotation_axis_S) * math::kDegPerRad;
        ++out.refined;
        const double signedTarget = ps.rotation_angle_deg;
        if (m.angle_deg * signedTarget < 0)
          out.warnings.push_back(name + ": turned " + fmt(m.angle_deg) + " deg, the other way than the protocol's " +
                                 fmt(signedTarget) + " deg");
        else if (std::abs(std::abs(m.angle_deg) - target) > params.turn_tolerance * target)
          out.warnings.push_back(name + ": turned " + fmt(m.angle_deg) + " deg about its axis, expected " +
                                 fmt(signedTarget) + " deg");
        m.note = "turn of " + fmt(m.angle_deg) + " deg";
      } else {
        span = wide;
        ++out.unrefined;
        out.warnings.push_back(name + ": no motion in its logged span " + fmt(s.shown_s + c, 1) + "-" +
                               fmt(s.done_s + c, 1) + " s of the recording; the logged span is used");
      }
    } else {
      span = w.range(s.shown_s + c, s.done_s + c);
    }
    if (span.size() == 0) {
      m.status = EngineStepStatus::Skipped;
      m.note = "outside the recording";
      out.warnings.push_back(name + ": its logged time lies outside the recording");
      out.markers.push_back(m);
      continue;
    }
    m.start = span.start;
    m.end = span.end;
    m.t0_s = rec.t_s[span.start];
    m.t1_s = rec.t_s[span.end - 1];
    out.markers.push_back(m);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Markers

const StepMarker* findMarker(const std::vector<StepMarker>& markers, std::size_t step, int repetition) {
  for (auto it = markers.rbegin(); it != markers.rend(); ++it)
    if (it->step == step && it->repetition == repetition) return &*it;
  return nullptr;
}

Result<nlohmann::json> imucalSectionsFromMarkers(const Protocol& protocol, const std::vector<StepMarker>& markers,
                                                 int repetition, std::size_t settle_samples) {
  nlohmann::json out = nlohmann::json::object();
  for (std::size_t i = 0; i < protocol.steps.size(); ++i) {
    const ProtocolStep& s = protocol.steps[i];
    if (s.section.empty()) continue;
    const StepMarker* m = findMarker(markers, i, repetition);
    if (!m) return fail("imucal sections: section '" + s.section + "': step '" + s.id + "' was not reached");
    if (m->status == EngineStepStatus::Skipped)
      return fail("imucal sections: section '" + s.section + "': step '" + s.id + "' was skipped (" + m->note + ")");
    if (m->status != EngineStepStatus::Done || !m->start || !m->end)
      return fail("imucal sections: section '" + s.section + "': step '" + s.id + "' is not done (" +
                  std::string(toString(m->status)) + ")");
    std::size_t start = *m->start;
    if (s.kind == StepKind::Static) start = std::min(*m->end, start + settle_samples);
    out[s.section] = {{"start", start}, {"end", *m->end}};
  }
  return out;
}

std::optional<std::pair<std::size_t, std::size_t>> repetitionRange(const std::vector<StepMarker>& markers,
                                                                   int repetition) {
  std::optional<std::size_t> b, e;
  for (const auto& mk : markers) {
    if (mk.repetition != repetition || mk.status == EngineStepStatus::Redo || !mk.start || !mk.end) continue;
    b = b ? std::min(*b, *mk.start) : *mk.start;
    e = e ? std::max(*e, *mk.end) : *mk.end;
  }
  if (!b || !e || *e <= *b) return std::nullopt;
  return std::pair{*b, *e};
}

}  // namespace gimballab::core::protocols
