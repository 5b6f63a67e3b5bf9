#include "core/protocols/session_engine.hpp"

#include "core/math/rotation.hpp"
#include "core/math/stillness.hpp"
#include "core/protocols/step_log_alignment.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace gimballab::core::protocols {

namespace {

std::string fmt1(double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

std::string axisName(const Vec3& up_S) {
  int best = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(up_S(k)) > std::abs(up_S(best))) best = k;
  return std::string(up_S(best) >= 0 ? "+" : "-") + "XYZ"[best];
}

/// Dial difference modulo 360, in [0, 180].
double dialDistance(double a_deg, double b_deg) {
  const double d = std::fmod(std::abs(a_deg - b_deg), 360.0);
  return std::min(d, 360.0 - d);
}

std::string sense(double angle_deg) { return angle_deg < 0 ? "clockwise" : "counter-clockwise"; }

}  // namespace

std::vector<std::string> EngineParams::validate() const {
  std::vector<std::string> p;
  auto positive = [&](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0) p.push_back(std::string(name) + " must be a positive number");
  };
  auto nonNegative = [&](double v, const char* name) {
    if (!std::isfinite(v) || v < 0.0) p.push_back(std::string(name) + " must not be negative");
  };
  positive(still_window_s, "still_window_s");
  positive(still_gyr_rad_s, "still_gyr_rad_s");
  positive(still_acc_std_m_s2, "still_acc_std_m_s2");
  positive(motion_gyr_rad_s, "motion_gyr_rad_s");
  positive(onset_gyr_rad_s, "onset_gyr_rad_s");
  positive(pose_tolerance_deg, "pose_tolerance_deg");
  positive(same_pose_deg, "same_pose_deg");
  positive(rotation_start_deg, "rotation_start_deg");
  positive(rotation_tolerance_deg, "rotation_tolerance_deg");
  positive(wrong_sense_deg, "wrong_sense_deg");
  positive(wrong_axis_deg, "wrong_axis_deg");
  nonNegative(rotation_tolerance_fraction, "rotation_tolerance_fraction");
  nonNegative(rotation_pad_s, "rotation_pad_s");
  positive(gap_s, "gap_s");
  nonNegative(section_settle_s, "section_settle_s");
  if (repetitions < 0) p.push_back("repetitions must not be negative (0 = the protocol's)");
  if (std::isfinite(pose_tolerance_deg) && pose_tolerance_deg >= 90.0)
    p.push_back("pose_tolerance_deg must be below 90 deg");
  return p;
}

std::string_view toString(EngineStepStatus s) {
  switch (s) {
    case EngineStepStatus::Pending: return "pending";
    case EngineStepStatus::Active: return "active";
    case EngineStepStatus::Settling: return "settling";
    case EngineStepStatus::Done: return "done";
    case EngineStepStatus::Skipped: return "skipped";
    case EngineStepStatus::Redo: return "redo";
  }
  return "?";
}

std::string_view toString(EngineEventKind k) {
  switch (k) {
    case EngineEventKind::StepStatus: return "step_status";
    case EngineEventKind::HoldRestarted: return "hold_restarted";
    case EngineEventKind::WrongPose: return "wrong_pose";
    case EngineEventKind::RotationStarted: return "rotation_started";
    case EngineEventKind::RotationIncomplete: return "rotation_incomplete";
    case EngineEventKind::WrongSense: return "wrong_sense";
    case EngineEventKind::WrongAxis: return "wrong_axis";
    case EngineEventKind::SpanFinal: return "span_final";
    case EngineEventKind::Paused: return "paused";
    case EngineEventKind::Resumed: return "resumed";
    case EngineEventKind::RepetitionStarted: return "repetition_started";
    case EngineEventKind::Finished: return "finished";
  }
  return "?";
}

SessionEngine::SessionEngine(Protocol protocol, EngineParams params)
    : m_protocol(std::move(protocol)), m_params(params) {
  m_warnings = m_params.validate();
  if (!m_warnings.empty()) m_params = EngineParams{};
  m_repetitions = m_params.repetitions > 0 ? m_params.repetitions : std::max(1, m_protocol.repetitions);
  for (int o = 0; o < 20; ++o)
    for (int i = 0; i < 20; ++i) {
      const double outer = o * gimbal::kDetent_deg, inner = i * gimbal::kDetent_deg;
      m_detentPoses.push_back({outer, inner, math::upInSensor(gimbal::GimbalModel::idealQ_ES({0.0, outer, inner}))});
    }
  for (const auto& st : m_protocol.steps) {
    m_stepUps.push_back(math::upInSensor(st.expected_q_ES));
    m_stepUps.push_back(math::upInSensor(gimbal::GimbalModel::idealQ_ES(st.end_dials)));
  }
  if (m_protocol.steps.empty()) {
    m_finished = true;
    m_warnings.push_back("protocol '" + m_protocol.name + "' has no steps");
    return;
  }
  activate(0, 0, 0.0);
}

// ---------------------------------------------------------------------------------------------
// Input

Result<void> SessionEngine::push(const Recording& chunk) {
  if (!chunk.units.isSi())
    return fail("session engine: chunk in " + chunk.units.acc + " / " + chunk.units.gyr +
                " refused (needs m/s^2 and rad/s)");
  if (chunk.acc_m_s2.size() != chunk.n() || chunk.gyr_rad_s.size() != chunk.n())
    return fail("session engine: chunk has " + std::to_string(chunk.n()) + " times but " +
                std::to_string(chunk.acc_m_s2.size()) + " acc and " + std::to_string(chunk.gyr_rad_s.size()) +
                " gyro samples");
  std::optional<Error> first;
  for (std::size_t i = 0; i < chunk.n(); ++i) {
    auto r = push(chunk.t_s[i], chunk.acc_m_s2[i], chunk.gyr_rad_s[i]);
    if (!r && !first) first = r.error();
  }
  if (first) return std::unexpected(*first);
  return {};
}

Result<void> SessionEngine::push(double t, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyr) {
  const std::size_t k = m_n++;
  if (!std::isfinite(t) || !acc.allFinite() || !gyr.allFinite())
    return fail("session engine: sample " + std::to_string(k) + " has a non-finite time or value; ignored");
  double dt = 0.0;
  if (m_lastT) {
    dt = t - *m_lastT;
    if (dt < 0.0 || dt > m_params.gap_s) {
      // A jump in time: whatever happened in between is unknown. Pause and resume at once,
      // with this sample as the first one after the gap.
      // A gap that dataTimeout() paused learns its end only now: the Resumed event carries it.
      std::optional<EngineGap> open;
      if (!m_gapPaused)
        enterPause(k, *m_lastT, "data gap: timestamp jumps by " + fmt1(dt) + " s at sample " + std::to_string(k),
                   EngineGap{*m_lastT, t});
      else
        open = EngineGap{m_gapFrom_s, t};
      m_gapPaused = true;
      m_lastT = t;
      leavePause(k, t, open);
      dt = 0.0;
    } else if (m_gapPaused) {
      // dataTimeout() paused, but the timestamps show nothing was lost.
      m_gapPaused = false;
      if (!m_userPaused) {
        m_paused = false;
        emitEvent(EngineEventKind::Resumed, k, t, "data is back (no samples lost): running again");
      }
    }
    if (dt > 0.0) m_dtNominal = m_dtNominal > 0.0 ? 0.99 * m_dtNominal + 0.01 * dt : dt;
  }
  m_lastT = t;
  if (m_paused) return {};
  evaluate(k, t, acc, gyr, dt);
  return {};
}

void SessionEngine::dataTimeout(double silent_s) {
  if (!(silent_s > m_params.gap_s) || m_gapPaused || m_finished) return;
  m_gapPaused = true;
  m_gapFrom_s = m_lastT.value_or(0.0);
  const std::size_t k = m_n == 0 ? 0 : m_n - 1;
  enterPause(k, m_gapFrom_s, "no data for " + fmt1(silent_s) + " s: paused until data returns",
             EngineGap{m_gapFrom_s, std::nullopt});
}

// ---------------------------------------------------------------------------------------------
// Operator commands

Result<void> SessionEngine::next() {
  if (m_finished) return fail("next: the protocol is finished");
  const ProtocolStep& s = m_protocol.steps[m_step];
  const std::size_t k = m_n == 0 ? 0 : m_n - 1;
  const double t = m_lastT.value_or(0.0);
  StepMarker& m = current();
  if (m.status == EngineStepStatus::Done) {
    advance(k, t);
    return {};
  }
  if (s.kind == StepKind::Move) {
    setStatus(EngineStepStatus::Done, k, t, "step '" + s.id + "': move confirmed by the operator");
    m.span_final = true;
    advance(k, t);
    return {};
  }
  if (s.kind == StepKind::Static)
    return fail("next: step '" + s.id + "' is not done: hold still in the pose for " + fmt1(s.hold_s) +
                " s (" + fmt1(progress().held_s) + " s held), or skip it with a reason");
  return fail("next: step '" + s.id + "' is not done: the rotation has " + fmt1(m.angle_deg) + " of " +
              fmt1(s.rotation_angle_deg) + " deg, or skip it with a reason");
}

void SessionEngine::redo() {
  if (m_finished) return;
  const std::size_t k = m_n == 0 ? 0 : m_n - 1;
  const double t = m_lastT.value_or(0.0);
  if (m_trailingMarker && *m_trailingMarker == m_markerIndex) m_trailingMarker.reset();
  current().span_final = true;
  setStatus(EngineStepStatus::Redo, k, t, "step '" + m_protocol.steps[m_step].id + "': redo requested by the operator");
  activate(m_step, k, t);
}

Result<void> SessionEngine::redo(std::size_t index) {
  if (index >= m_protocol.steps.size())
    return fail("redo: step index " + std::to_string(index) + " is out of range (protocol has " +
                std::to_string(m_protocol.steps.size()) + " steps)");
  if (m_finished) return fail("redo: the protocol is finished");
  if (index > m_step) return fail("redo: step '" + m_protocol.steps[index].id + "' has not been reached yet");
  const std::size_t k = m_n == 0 ? 0 : m_n - 1;
  const double t = m_lastT.value_or(0.0);
  if (m_trailingMarker) m_markers[*m_trailingMarker].span_final = true;
  m_trailingMarker.reset();
  // Discard the current attempt and the attempts of the steps from `index` on.
  for (auto& m : m_markers) {
    if (m.repetition != m_rep || m.step < index || m.status == EngineStepStatus::Redo) continue;
    m.span_final = true;
    m.status = EngineStepStatus::Redo;
    EngineEvent e{EngineEventKind::StepStatus, m.step, m.step_id, m_rep, k, t, EngineStepStatus::Redo,
                  "step '" + m.step_id + "': redo from step '" + m_protocol.steps[index].id + "' requested"};
    m_events.push_back(std::move(e));
  }
  activate(index, k, t);
  return {};
}

Result<void> SessionEngine::skip(const std::string& reason) {
  if (m_finished) return fail("skip: the protocol is finished");
  if (reason.empty()) return fail("skip: step '" + m_protocol.steps[m_step].id + "' needs a reason to be skipped");
  const std::size_t k = m_n == 0 ? 0 : m_n - 1;
  const double t = m_lastT.value_or(0.0);
  StepMarker& m = current();
  if (m_trailingMarker && *m_trailingMarker == m_markerIndex) m_trailingMarker.reset();
  m.note = reason;
  m.span_final = true;
  setStatus(EngineStepStatus::Skipped, k, t, "step '" + m.step_id + "' skipped: " + reason);
  advance(k, t);
  return {};
}

void SessionEngine::endOfData() {
  if (!m_trailingMarker) return;
  StepMarker& tm = m_markers[*m_trailingMarker];
  tm.span_final = true;
  emitEvent(EngineEventKind::SpanFinal, m_n == 0 ? 0 : m_n - 1, m_lastT.value_or(0.0),
       "step '" + tm.step_id + "': span closed at the end of the data", &tm);
  m_trailingMarker.reset();
}

void SessionEngine::pause() {
  if (m_userPaused || m_finished) return;
  m_userPaused = true;
  enterPause(m_n == 0 ? 0 : m_n - 1, m_lastT.value_or(0.0), "paused by the operator");
}

void SessionEngine::resume() {
  if (!m_userPaused) return;
  m_userPaused = false;
  leavePause(m_n == 0 ? 0 : m_n - 1, m_lastT.value_or(0.0));
}

// ---------------------------------------------------------------------------------------------
// Pause and gap handling

void SessionEngine::enterPause(std::size_t k, double t, const std::string& why, std::optional<EngineGap> gap) {
  const bool wasPaused = m_paused;
  m_paused = true;
  if (!wasPaused && !m_finished) {
    if (m_phase == Phase::Holding) {
      // Keep what was held; the hold continues if the pose is unchanged afterwards.
      m_heldBefore_s += t - m_holdStartT;
      m_phase = Phase::Waiting;
    }
    if (m_trailingMarker) {
      StepMarker& tm = m_markers[*m_trailingMarker];
      tm.span_final = true;
      emitEvent(EngineEventKind::SpanFinal, k, t,
           "step '" + tm.step_id + "': span closed at the pause (" + std::to_string(tm.end.value_or(0) - tm.start.value_or(0)) + " samples)",
           &tm);
      m_trailingMarker.reset();
    }
  }
  emitEvent(EngineEventKind::Paused, k, t, why, nullptr, gap);
}

void SessionEngine::leavePause(std::size_t k, double t, std::optional<EngineGap> gap) {
  if (m_userPaused) return;  // a gap ended, but the operator still pauses
  m_paused = false;
  m_gapPaused = false;
  m_winAcc.clear();
  m_winGyr.clear();
  m_winT.clear();
  m_history.clear();
  m_win = {};
  m_inMotionRun = false;
  m_floorStart = k;
  if (m_finished) {
    emitEvent(EngineEventKind::Resumed, k, t, "running again", nullptr, gap);
    return;
  }
  const ProtocolStep& s = m_protocol.steps[m_step];
  std::string msg = "running again";
  if (s.kind == StepKind::Rotation && m_rotStarted) {
    current().span_final = true;
    current().note = "interrupted by a pause or data gap during the rotation";
    emitEvent(EngineEventKind::Resumed, k, t, msg, nullptr, gap);
    setStatus(EngineStepStatus::Redo, k, t,
              "step '" + s.id + "': the rotation was interrupted and cannot be verified; redo the turn from the start pose");
    activate(m_step, k, t);
    return;
  }
  if (s.kind == StepKind::Static && m_heldBefore_s > 0.0)
    msg += ": " + fmt1(m_heldBefore_s) + " s of the hold kept if the pose is unchanged";
  emitEvent(EngineEventKind::Resumed, k, t, msg, nullptr, gap);
}

// ---------------------------------------------------------------------------------------------
// Per-sample evaluation

void SessionEngine::evaluate(std::size_t k, double t, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyr, double dt) {
  if (m_windowN <= 1 && m_dtNominal > 0.0)
    m_windowN = std::max<std::size_t>(2, static_cast<std::size_t>(std::lround(m_params.still_window_s / m_dtNominal)));
  m_winAcc.push_back(acc);
  m_winGyr.push_back(gyr);
  m_winT.push_back(t);
  while (m_winAcc.size() > std::max<std::size_t>(m_windowN, 2)) {
    m_winAcc.pop_front();
    m_winGyr.pop_front();
    m_winT.pop_front();
  }
  m_win.full = m_windowN > 1 && m_winAcc.size() >= m_windowN;
  if (m_win.full) {
    // The stillness measure of core/math/stillness.hpp on the raw gyro (the bias is not known
    // yet when the first window decides; still_gyr_rad_s lies above any BMI160 bias). The
    // limits are looser than the evaluation's rest sections (0.035 rad/s, 0.1 m/s^2): the
    // engine must accept a hold live while the operator waits, and its static spans are
    // shortened by section_settle_s afterwards.
    const math::WindowStillness ws = math::windowStillness(m_winAcc, m_winGyr);
    const math::StillnessLimits limits{m_params.still_gyr_rad_s, m_params.still_acc_std_m_s2};
    Eigen::Vector3d gsum = Eigen::Vector3d::Zero(), gfirst = Eigen::Vector3d::Zero();
    const std::size_t half = m_winGyr.size() / 2;
    for (std::size_t i = 0; i < m_winGyr.size(); ++i) {
      gsum += m_winGyr[i];
      if (i < half) gfirst += m_winGyr[i];
    }
    const double n = static_cast<double>(m_winGyr.size());
    m_win.acc_mean = ws.acc_mean;
    m_win.gyr_mean_vec = gsum / n;
    // Difference of the mean rate between the two halves: a slow start of a motion shows as a
    // trend long before it crosses the stillness threshold.
    const double nh = static_cast<double>(half), n2 = n - nh;
    m_win.gyr_trend = half > 0 ? (gfirst / nh - (gsum - gfirst) / n2).norm() : 0.0;
    m_win.gyr_mean = ws.gyr_norm_mean;
    m_win.acc_std = ws.acc_std;
    // An all-zero accelerometer (sensor not enabled) measures as perfectly still: not a rest.
    m_win.still = limits.still(ws) && m_win.acc_mean.norm() > 1e-6;
  } else {
    m_win.still = false;
  }
  // The gyro bias is estimated on rest windows that hold no moving sample, and removed before
  // the motion test and the rotation integration (an uncalibrated gyro has up to ~0.6 deg/s).
  const bool moving = (gyr - m_bias).norm() > m_params.motion_gyr_rad_s;
  const std::size_t winStart = k + 1 - std::min(k + 1, m_winAcc.size());
  if (m_win.still && !moving && m_win.gyr_trend < m_params.onset_gyr_rad_s && (!m_anyMoving || m_lastMoving < winStart))
    m_bias = m_win.gyr_mean_vec;
  m_history.push_back({k, dt, gyr});
  const std::size_t historyN = 8 * std::max<std::size_t>(m_windowN, 2);
  while (m_history.size() > historyN) m_history.pop_front();
  if (moving) {
    if (!m_inMotionRun) m_motionRunStart = k;
    m_inMotionRun = true;
    m_lastMoving = k;
    m_anyMoving = true;
  } else {
    m_inMotionRun = false;
  }
  if (m_win.full && !m_win.still) m_movedSinceActivation = true;

  if (m_trailingMarker) trailing(k, t);
  if (m_finished) return;
  switch (m_protocol.steps[m_step].kind) {
    case StepKind::Static: stepStatic(k, t); break;
    case StepKind::Rotation: stepRotation(k, t, gyr, dt); break;
    case StepKind::Move: stepMove(k, t); break;
  }
}

void SessionEngine::trailing(std::size_t k, double t) {
  StepMarker& tm = m_markers[*m_trailingMarker];
  if (m_win.still && !m_inMotionRun) {
    tm.end = k + 1;
    tm.t1_s = t;
    return;
  }
  if (m_win.still) return;  // a short bump: do not extend over it, but wait for the window
  // The sensor moves on: the span ends where that motion began.
  if (tm.end) tm.end = std::max(tm.start.value_or(0) + 1, std::min(*tm.end, motionOnsetAfter(tm.end.value_or(0) - 1)));
  tm.span_final = true;
  emitEvent(EngineEventKind::SpanFinal, k, t,
       "step '" + tm.step_id + "': span closed, " + std::to_string(tm.end.value_or(0) - tm.start.value_or(0)) +
           " samples recorded",
       &tm);
  m_trailingMarker.reset();
  m_floorStart = std::max(m_floorStart, tm.end.value_or(0));
}

const SessionEngine::HistorySample* SessionEngine::history(std::size_t index) const {
  if (m_history.empty() || index < m_history.front().index || index > m_history.back().index) return nullptr;
  const HistorySample& h = m_history[index - m_history.front().index];
  return h.index == index ? &h : nullptr;
}

bool SessionEngine::quiet(const HistorySample& h) const {
  return (h.gyr - m_bias).norm() <= m_params.onset_gyr_rad_s;
}

std::size_t SessionEngine::motionOnsetAfter(std::size_t from) const {
  // First clearly moving sample at or after `from` ...
  std::size_t j = from;
  const HistorySample* h = history(j);
  while (h && (h->gyr - m_bias).norm() <= m_params.motion_gyr_rad_s) h = history(++j);
  if (!h) return m_n;  // no motion recorded after `from`
  // ... then back to where the rate left the noise floor.
  while (j > 0) {
    const HistorySample* prev = history(j - 1);
    if (!prev || quiet(*prev)) break;
    --j;
  }
  return j;
}

std::size_t SessionEngine::settledAfter(std::size_t lastMoving) const {
  std::size_t j = lastMoving + 1;
  for (const HistorySample* h = history(j); h && !quiet(*h); h = history(++j)) {
  }
  return j;
}

void SessionEngine::reintegrateFrom(std::size_t onset, const Vec3& axis) {
  // Bias: mean gyro over the window before the onset, if that stretch is in the history.
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (std::size_t j = onset >= m_windowN ? onset - m_windowN : 0; j < onset; ++j)
    if (const HistorySample* h = history(j)) {
      sum += h->gyr;
      ++n;
    }
  if (n >= m_windowN / 2 && n > 0) m_bias = sum / static_cast<double>(n);
  m_angle_rad = 0.0;
  m_restAngle_rad = 0.0;
  m_rotvec.setZero();
  for (const auto& h : m_history) {
    if (h.index < onset) continue;
    const Eigen::Vector3d g = h.gyr - m_bias;
    m_angle_rad += g.dot(axis) * h.dt;
    m_rotvec += g * h.dt;
  }
}

double SessionEngine::rotationTolerance_deg(double target_deg) const {
  return std::max(m_params.rotation_tolerance_deg, m_params.rotation_tolerance_fraction * std::abs(target_deg));
}

bool SessionEngine::poseMatches(const Vec3& up_expected_S, std::size_t k, double t, bool report) {
  const Vec3 up_now = m_win.acc_mean.normalized();
  const double off = math::angleBetween_deg(up_now, up_expected_S);
  bool match = off <= m_params.pose_tolerance_deg;
  if (match) {
    // The measured up must also be nearer to the expected one than to that of any other step
    // of the protocol (neighbouring 18 deg steps differ by less than twice the tolerance).
    const double cosOff = up_now.dot(up_expected_S.normalized());
    const double cosDistinct = std::cos(2.0 * math::kRadPerDeg);
    for (const auto& other : m_stepUps)
      if (other.dot(up_expected_S.normalized()) < cosDistinct && up_now.dot(other) > cosOff) {
        match = false;
        break;
      }
  }
  if (match) {
    m_lastWrongAxis.clear();
    return true;
  }
  if (!report) return false;
  const ProtocolStep& s = m_protocol.steps[m_step];
  const DialAngles expected = s.kind == StepKind::Move ? s.end_dials : s.dials;
  std::string dialKey;
  const std::string diag = poseDiagnosis(up_now, expected, &dialKey);
  // Report again only when the axis or the suspected dial changes, not for every degree.
  const std::string key = axisName(up_now) + "|" + dialKey;
  if (key == m_lastWrongAxis) return false;
  m_lastWrongAxis = key;
  const std::string msg = "step '" + s.id + "': wrong pose, " + axisName(up_now) + " is up (" + fmt1(off) +
                          " deg from the expected " + axisName(up_expected_S) + " up); " + diag;
  current().note = msg;
  emitEvent(EngineEventKind::WrongPose, k, t, msg);
  return false;
}

std::string SessionEngine::poseDiagnosis(const Vec3& up_now, const DialAngles& expected, std::string* key) const {
  if (m_protocol.device != "gimbal") return "turn the " + m_protocol.device + " so that the expected axis points up";
  double best = 1e9;
  for (const auto& d : m_detentPoses) best = std::min(best, math::angleBetween_deg(up_now, d.up_S));
  // Among the detent settings that explain the measured gravity (within 1 deg of the best),
  // the one closest to the expected dials names the dial that is probably wrong.
  const DetentPose* pick = nullptr;
  int pickWrong = 3;
  double pickTravel = 1e9;
  for (const auto& d : m_detentPoses) {
    if (math::angleBetween_deg(up_now, d.up_S) > best + 1.0) continue;
    const double dOuter = dialDistance(d.outer_deg, expected.outer_deg);
    const double dInner = dialDistance(d.inner_deg, expected.inner_deg);
    const int wrong = (dOuter > 1e-6 ? 1 : 0) + (dInner > 1e-6 ? 1 : 0);
    const double travel = dOuter + dInner;
    if (wrong < pickWrong || (wrong == pickWrong && travel < pickTravel)) {
      pick = &d;
      pickWrong = wrong;
      pickTravel = travel;
    }
  }
  std::string out;
  if (best > m_params.pose_tolerance_deg)
    out = "no detent setting fits (nearest " + fmt1(best) + " deg off): is a dial between detents or the sensor loose?";
  if (!pick || pickWrong == 0) {
    if (out.empty()) out = "the dials look right: check the sensor mounting";
    return out;
  }
  auto norm360 = [](double a) {
    double r = std::fmod(a, 360.0);
    return r < 0 ? r + 360.0 : r;
  };
  std::string dials;
  if (dialDistance(pick->outer_deg, expected.outer_deg) > 1e-6)
    dials += "the outer dial is probably at " + fmt1(pick->outer_deg) + " deg instead of " +
             fmt1(norm360(expected.outer_deg)) + " deg";
  if (dialDistance(pick->inner_deg, expected.inner_deg) > 1e-6)
    dials += std::string(dials.empty() ? "" : " and ") + "the inner dial is probably at " + fmt1(pick->inner_deg) +
             " deg instead of " + fmt1(norm360(expected.inner_deg)) + " deg";
  if (key) *key = dials;
  return out.empty() ? "check the dials: " + dials : out + "; " + dials;
}

void SessionEngine::stepStatic(std::size_t k, double t) {
  const ProtocolStep& s = m_protocol.steps[m_step];
  StepMarker& m = current();
  if (m.status == EngineStepStatus::Done) return;  // waiting for next() (auto_advance off)
  const Vec3 up_exp = math::upInSensor(s.expected_q_ES);
  if (m_phase == Phase::Waiting) {
    if (!m_win.still) return;
    if (m_requireMotion && !m_movedSinceActivation) return;  // the new setting is not reached yet
    const Vec3 up_now = m_win.acc_mean.normalized();
    // First sample of the still run inside the window.
    std::size_t start = k + 1 - m_winAcc.size();
    if (m_anyMoving && m_lastMoving + 1 > start && m_lastMoving < k) start = std::min(k, settledAfter(m_lastMoving));
    start = std::max(start, m_floorStart);
    const double start_t = m_winT[m_winT.size() - 1 - (k - std::min(start, k))];
    if (m_heldBefore_s > 0.0 && m_holdUp_S && math::angleBetween_deg(up_now, *m_holdUp_S) <= m_params.same_pose_deg) {
      m_phase = Phase::Holding;
      m_holdStartT = start_t;
      setStatus(EngineStepStatus::Settling, k, t,
                "step '" + s.id + "': still in the same pose, hold continues (" + fmt1(m_heldBefore_s) + " of " +
                    fmt1(s.hold_s) + " s held)");
    } else {
      m_heldBefore_s = 0.0;
      if (!poseMatches(up_exp, k, t)) return;
      m_phase = Phase::Holding;
      m_holdStartT = start_t;
      m_holdUp_S = up_now;
      m.start = start;
      m.t0_s = start_t;
      setStatus(EngineStepStatus::Settling, k, t,
                "step '" + s.id + "': still with " + s.up_axis + " up, holding for " + fmt1(s.hold_s) + " s");
    }
  }
  if (m_phase != Phase::Holding) return;
  if (!m_win.still) {
    const double held = m_heldBefore_s + (t - m_holdStartT);
    m_phase = Phase::Waiting;
    m_heldBefore_s = 0.0;
    m_holdUp_S.reset();
    m.start.reset();
    m.end.reset();
    emitEvent(EngineEventKind::HoldRestarted, k, t,
         "step '" + s.id + "': movement after " + fmt1(held) + " of " + fmt1(s.hold_s) + " s; the countdown starts again");
    setStatus(EngineStepStatus::Active, k, t, "step '" + s.id + "': keep still for " + fmt1(s.hold_s) + " s");
    return;
  }
  m.end = k + 1;
  m.t1_s = t;
  if (m_heldBefore_s + (t - m_holdStartT) >= s.hold_s - 1e-9) complete(k, t);
}

void SessionEngine::restartRotation() {
  m_rotStarted = false;
  m_waitRest = true;
  m_incompleteReported = false;
  m_restAngle_rad = m_angle_rad;
  m_rotvec.setZero();
  StepMarker& m = current();
  m.start.reset();
  m.end.reset();
  m.angle_deg = 0.0;
}

void SessionEngine::stepRotation(std::size_t k, double t, const Eigen::Vector3d& gyr, double dt) {
  const ProtocolStep& s = m_protocol.steps[m_step];
  StepMarker& m = current();
  if (m.status == EngineStepStatus::Done) return;
  const Vec3& axis = s.rotation_axis_S;
  const Eigen::Vector3d g = gyr - m_bias;
  if (dt > 0.0) {
    m_angle_rad += g.dot(axis) * dt;
    m_rotvec += g * dt;
  }
  const bool atRest = m_win.still && !m_inMotionRun;
  const double target = s.rotation_angle_deg;
  if (m_needStartPose) {
    // The dials must first be set to the rotation's start: wait for that pose, at rest.
    // Before the operator has moved, the sensor still rests where the last step left it: not
    // a wrong pose yet.
    if (!atRest) return;
    if (!poseMatches(math::upInSensor(s.expected_q_ES), k, t, m_movedSinceActivation)) return;
    m_needStartPose = false;
    m_restAngle_rad = m_angle_rad;
    m_rotvec.setZero();
    m_restIndex = k;
    m_floorStart = std::max(m_floorStart, k + 1 - std::min(k + 1, m_winAcc.size()));
    emitEvent(EngineEventKind::StepStatus, k, t,
         "step '" + s.id + "': start pose reached (" + s.up_axis + " up); now turn the " +
             (s.joint ? gimbal::jointName(*s.joint) : std::string("joint")) + " by " + fmt1(s.angle_deg) + " deg");
    return;
  }
  if (!m_rotStarted) {
    if (m_waitRest) {
      // After a rejected turn, watch for a new one only once the sensor rests again.
      if (!atRest) return;
      m_waitRest = false;
    }
    if (atRest) {
      m_restAngle_rad = m_angle_rad;
      m_rotvec.setZero();
      m_restIndex = k;
      poseMatches(math::upInSensor(s.expected_q_ES), k, t);  // reported only: the axis check catches the rest
    }
    // Any rotation counts as a start, so that one about the wrong axis is caught too.
    const double rel = (m_angle_rad - m_restAngle_rad) * math::kDegPerRad;
    if (m_rotvec.norm() * math::kDegPerRad <= m_params.rotation_start_deg) return;
    m_rotStarted = true;
    m_incompleteReported = false;
    const std::size_t onset = std::max(motionOnsetAfter(m_restIndex), m_floorStart);
    // Close a still-growing span of the previous step where the motion began.
    if (m_trailingMarker) {
      StepMarker& tm = m_markers[*m_trailingMarker];
      if (tm.end) tm.end = std::max(tm.start.value_or(0) + 1, std::min(*tm.end, onset));
      tm.span_final = true;
      m_floorStart = std::max(m_floorStart, tm.end.value_or(0));
      emitEvent(EngineEventKind::SpanFinal, k, t, "step '" + tm.step_id + "': span closed at the rotation start", &tm);
      m_trailingMarker.reset();
    }
    // Integrate again from the onset with the bias of the rest just before it: the running
    // estimate may already hold the first, slow part of the turn.
    reintegrateFrom(onset, axis);
    const std::size_t pad = m_dtNominal > 0 ? static_cast<std::size_t>(std::lround(m_params.rotation_pad_s / m_dtNominal)) : 0;
    m.start = std::max(onset > pad ? onset - pad : 0, m_floorStart);
    m.t0_s = t;
    emitEvent(EngineEventKind::RotationStarted, k, t,
         "step '" + s.id + "': rotation started (" + sense(rel) + "), target " + fmt1(target) + " deg about " +
             axisName(axis));
  }
  const double rel = (m_angle_rad - m_restAngle_rad) * math::kDegPerRad;
  m.angle_deg = rel;
  m.end = k + 1;
  m.t1_s = t;
  const double sign = target < 0 ? -1.0 : 1.0;
  if (rel * sign < -m_params.wrong_sense_deg) {
    const std::string msg = "step '" + s.id + "': turning " + sense(rel) + " (" + fmt1(rel) +
                            " deg so far) but the step needs " + fmt1(target) + " deg (" + sense(target) +
                            " about " + axisName(axis) + "); return to the start and turn the other way";
    m.note = msg;
    emitEvent(EngineEventKind::WrongSense, k, t, msg);
    restartRotation();
    setStatus(EngineStepStatus::Active, k, t, "step '" + s.id + "': waiting for the rotation");
    return;
  }
  const double along = m_rotvec.dot(axis);
  const Eigen::Vector3d perp = m_rotvec - along * axis;
  const double perp_deg = perp.norm() * math::kDegPerRad;
  if (perp_deg > m_params.wrong_axis_deg && perp_deg > std::abs(along) * math::kDegPerRad) {
    const std::string msg = "step '" + s.id + "': rotating about " + axisName(perp) + " instead of " +
                            axisName(axis) + " (" + fmt1(perp_deg) + " deg off-axis): check which joint is turned";
    m.note = msg;
    emitEvent(EngineEventKind::WrongAxis, k, t, msg);
    restartRotation();
    setStatus(EngineStepStatus::Active, k, t, "step '" + s.id + "': waiting for the rotation");
    return;
  }
  const double tol = rotationTolerance_deg(target);
  const bool within = std::abs(rel - target) <= tol;
  if (within && m.status == EngineStepStatus::Active)
    setStatus(EngineStepStatus::Settling, k, t,
              "step '" + s.id + "': angle reached (" + fmt1(rel) + " of " + fmt1(target) + " deg), hold still");
  else if (!within && m.status == EngineStepStatus::Settling)
    setStatus(EngineStepStatus::Active, k, t,
              "step '" + s.id + "': angle " + fmt1(rel) + " deg is outside " + fmt1(target) + " +- " + fmt1(tol) + " deg");
  if (!m_win.still) {
    m_incompleteReported = false;
    return;
  }
  if (within) {
    const std::size_t pad = m_dtNominal > 0 ? static_cast<std::size_t>(std::lround(m_params.rotation_pad_s / m_dtNominal)) : 0;
    m.end = std::min(k + 1, settledAfter(m_lastMoving) + pad);
    complete(k, t);
    return;
  }
  if (m_incompleteReported) return;
  m_incompleteReported = true;
  const std::string msg = std::abs(rel) > std::abs(target) + tol
                              ? "step '" + s.id + "': over-rotated, " + fmt1(rel) + " of " + fmt1(target) +
                                    " deg: turn back to the target or redo the step"
                              : "step '" + s.id + "': rotation incomplete, stopped at " + fmt1(rel) + " of " +
                                    fmt1(target) + " deg (" + fmt1(100.0 * rel / target) + " %): continue the turn";
  m.note = msg;
  emitEvent(EngineEventKind::RotationIncomplete, k, t, msg);
}

void SessionEngine::stepMove(std::size_t k, double t) {
  const ProtocolStep& s = m_protocol.steps[m_step];
  StepMarker& m = current();
  if (m.status == EngineStepStatus::Done) return;
  if (!m_win.still) return;
  if (m_requireMotion && !m_movedSinceActivation) return;
  if (!poseMatches(math::upInSensor(gimbal::GimbalModel::idealQ_ES(s.end_dials)), k, t)) return;
  m.start = m_floorStart;
  m.end = k + 1;
  m.t1_s = t;
  complete(k, t);
}

// ---------------------------------------------------------------------------------------------
// Transitions

void SessionEngine::activate(std::size_t step, std::size_t k, double t) {
  const ProtocolStep& s = m_protocol.steps[step];
  // Which dials the operator leaves: those of the previous step of this sequence.
  std::optional<DialAngles> prevDials;
  std::optional<Vec3> prevUp;
  if (step > 0) {
    prevDials = m_protocol.steps[step - 1].end_dials;
  } else if (m_rep > 0) {
    const auto& last = m_protocol.steps.back();
    prevUp = math::upInSensor(gimbal::GimbalModel::idealQ_ES(last.end_dials));
  }
  const DialAngles target = s.kind == StepKind::Move ? s.end_dials : s.dials;
  if (prevDials && m_protocol.steps[step - 1].kind == StepKind::Rotation) {
    // A rotation step turns its device through full turns: its end dials are physical only
    // modulo 360 deg (the inner device at -1080 deg is at 0), and the operator does not turn
    // it back. Between static settings the protocol's travel counts (a defined step of 360 deg
    // is a turn, not a no-op).
    m_requireMotion = false;
    for (Joint j : {Joint::Bearing, Joint::Outer, Joint::Inner})
      if (dialDistance(gimbal::dial(*prevDials, j), gimbal::dial(target, j)) > 1e-6) m_requireMotion = true;
  } else if (prevDials) {
    m_requireMotion = !(*prevDials == target);
  } else if (prevUp) {
    m_requireMotion = math::angleBetween_deg(*prevUp, math::upInSensor(gimbal::GimbalModel::idealQ_ES(target))) > m_params.pose_tolerance_deg;
  } else {
    m_requireMotion = false;
  }
  // A rotation starts from its start dials; if the last step left other dials (modulo a
  // full turn, as a dial at 360 is physically at 0) the operator first moves there.
  m_needStartPose = false;
  if (s.kind == StepKind::Rotation) {
    const DialAngles from = prevDials ? *prevDials : (m_rep > 0 ? m_protocol.steps.back().end_dials : s.dials);
    for (Joint j : {Joint::Bearing, Joint::Outer, Joint::Inner})
      if (dialDistance(gimbal::dial(from, j), gimbal::dial(s.dials, j)) > 1e-6) m_needStartPose = true;
    // No motion required: the start pose is recognised from gravity alone (after a skip the
    // operator may already be there).
    m_requireMotion = false;
  }

  m_step = step;
  m_phase = Phase::Waiting;
  m_heldBefore_s = 0.0;
  m_holdUp_S.reset();
  m_lastWrongAxis.clear();
  m_movedSinceActivation = false;
  m_rotStarted = false;
  m_waitRest = false;
  m_incompleteReported = false;
  m_restAngle_rad = m_angle_rad;
  m_rotvec.setZero();
  m_restIndex = k;
  // No step's span begins before this sample; a done static step at the same setting stops
  // growing here, because the new step takes over the same still data.
  m_floorStart = m_n;
  if (m_trailingMarker && !m_requireMotion && s.kind != StepKind::Rotation) {
    StepMarker& tm = m_markers[*m_trailingMarker];
    tm.span_final = true;
    emitEvent(EngineEventKind::SpanFinal, k, t, "step '" + tm.step_id + "': span closed, the next step continues at the same setting", &tm);
    m_trailingMarker.reset();
  } else if (m_trailingMarker) {
    m_floorStart = 0;  // raised when the trailing span closes
  }

  StepMarker m;
  m.step = step;
  m.step_id = s.id;
  m.repetition = m_rep;
  m.kind = s.kind;
  m.section = s.section;
  m_markers.push_back(m);
  m_markerIndex = m_markers.size() - 1;
  std::string msg = stepLabel() + ": " + s.instruction;
  setStatus(EngineStepStatus::Active, k, t, msg);
}

void SessionEngine::complete(std::size_t k, double t) {
  const ProtocolStep& s = m_protocol.steps[m_step];
  StepMarker& m = current();
  std::string msg;
  if (s.kind == StepKind::Static) {
    msg = "step '" + s.id + "': hold complete (" + fmt1(s.hold_s) + " s with " + s.up_axis + " up)";
    m.span_final = false;
    m_trailingMarker = m_markerIndex;
  } else if (s.kind == StepKind::Rotation) {
    msg = "step '" + s.id + "': rotation complete (" + fmt1(m.angle_deg) + " of " + fmt1(s.rotation_angle_deg) + " deg)";
    m.span_final = true;
    m_floorStart = std::max(m_floorStart, m.end.value_or(0));
  } else {
    msg = "step '" + s.id + "': new pose reached and still";
    m.span_final = true;
  }
  setStatus(EngineStepStatus::Done, k, t, msg);
  if (m_params.auto_advance) advance(k, t);
}

void SessionEngine::advance(std::size_t k, double t) {
  if (m_step + 1 < m_protocol.steps.size()) {
    activate(m_step + 1, k, t);
    return;
  }
  if (m_rep + 1 < m_repetitions) {
    ++m_rep;
    EngineEvent e{EngineEventKind::RepetitionStarted, 0, m_protocol.steps.front().id, m_rep, k, t,
                  EngineStepStatus::Pending,
                  "repetition " + std::to_string(m_rep + 1) + " of " + std::to_string(m_repetitions)};
    m_events.push_back(std::move(e));
    activate(0, k, t);
    return;
  }
  m_finished = true;
  m_step = m_protocol.steps.size() - 1;
  emitEvent(EngineEventKind::Finished, k, t,
       "protocol '" + m_protocol.name + "' finished (" + std::to_string(m_repetitions) + " repetition" +
           (m_repetitions == 1 ? "" : "s") + ")");
}

void SessionEngine::setStatus(EngineStepStatus s, std::size_t k, double t, const std::string& msg) {
  current().status = s;
  EngineEvent e{EngineEventKind::StepStatus, m_step, m_protocol.steps[m_step].id, m_rep, k, t, s, msg};
  m_events.push_back(std::move(e));
}

void SessionEngine::emitEvent(EngineEventKind kind, std::size_t k, double t, const std::string& msg, const StepMarker* about,
                              std::optional<EngineGap> gap) {
  if (about) {
    m_events.push_back({kind, about->step, about->step_id, about->repetition, k, t, about->status, msg, gap});
    return;
  }
  const std::size_t step = std::min(m_step, m_protocol.steps.empty() ? 0 : m_protocol.steps.size() - 1);
  EngineEvent e{kind, step, m_protocol.steps.empty() ? std::string() : m_protocol.steps[step].id, m_rep, k, t,
                m_markers.empty() ? EngineStepStatus::Pending : m_markers[m_markerIndex].status, msg, gap};
  m_events.push_back(std::move(e));
}

StepMarker& SessionEngine::current() { return m_markers[m_markerIndex]; }

std::string SessionEngine::stepLabel() const {
  std::string out;
  if (m_repetitions > 1) out = "repetition " + std::to_string(m_rep + 1) + " of " + std::to_string(m_repetitions) + ", ";
  return out + "step " + std::to_string(m_step + 1) + " of " + std::to_string(m_protocol.steps.size()) + " ('" +
         m_protocol.steps[m_step].id + "')";
}

// ---------------------------------------------------------------------------------------------
// Queries

std::vector<EngineEvent> SessionEngine::takeEvents() {
  std::vector<EngineEvent> out(m_events.begin() + static_cast<std::ptrdiff_t>(m_eventsTaken), m_events.end());
  m_eventsTaken = m_events.size();
  return out;
}

const StepMarker* SessionEngine::marker(std::size_t step, int repetition) const {
  return findMarker(m_markers, step, repetition);
}

EngineProgress SessionEngine::progress() const {
  EngineProgress p;
  p.repetitions = m_repetitions;
  p.repetition = m_rep;
  p.finished = m_finished;
  p.paused = m_paused;
  p.still = m_win.still;
  p.step = m_finished ? m_protocol.steps.size() : m_step;
  if (m_win.full) p.up_axis_now = axisName(m_win.acc_mean);
  if (m_protocol.steps.empty()) return p;
  if (m_finished) {
    p.status = EngineStepStatus::Done;
    p.fraction = 1.0;
    p.text = "protocol '" + m_protocol.name + "' finished";
    return p;
  }
  const ProtocolStep& s = m_protocol.steps[m_step];
  const StepMarker& m = m_markers[m_markerIndex];
  p.status = m.status;
  if (s.kind == StepKind::Static) {
    p.held_s = m_heldBefore_s;
    if (m_phase == Phase::Holding && m_lastT) p.held_s += *m_lastT - m_holdStartT;
    if (m.status == EngineStepStatus::Done) p.held_s = std::max(p.held_s, s.hold_s);
    p.hold_remaining_s = std::max(0.0, s.hold_s - p.held_s);
    p.fraction = s.hold_s > 0 ? std::clamp(p.held_s / s.hold_s, 0.0, 1.0) : (m.status == EngineStepStatus::Done ? 1.0 : 0.0);
  } else if (s.kind == StepKind::Rotation) {
    p.angle_deg = m.angle_deg;
    p.target_deg = s.rotation_angle_deg;
    p.fraction = std::clamp(m.angle_deg / s.rotation_angle_deg, 0.0, 1.0);
  } else {
    p.fraction = m.status == EngineStepStatus::Done ? 1.0 : 0.0;
  }
  p.text = stepLabel() + ": " + std::string(toString(m.status));
  if (s.kind == StepKind::Static && m.status == EngineStepStatus::Settling)
    p.text += ", " + fmt1(p.hold_remaining_s) + " s to go";
  if (s.kind == StepKind::Rotation && m_rotStarted)
    p.text += ", " + fmt1(p.angle_deg) + " of " + fmt1(p.target_deg) + " deg";
  return p;
}

Result<nlohmann::json> SessionEngine::imucalSections(int repetition, double rate_hz) const {
  if (m_protocol.purpose != "calibration")
    return fail("imucal sections: protocol '" + m_protocol.name + "' is a " + m_protocol.purpose + " protocol, not a calibration");
  const double rate = rate_hz > 0 ? rate_hz : (m_dtNominal > 0 ? 1.0 / m_dtNominal : 0.0);
  if (!(rate > 0)) return fail("imucal sections: sampling rate unknown (no samples seen)");
  const auto settle = static_cast<std::size_t>(std::lround(m_params.section_settle_s * rate));
  return imucalSectionsFromMarkers(m_protocol, m_markers, repetition, settle);
}

}  // namespace gimballab::core::protocols
