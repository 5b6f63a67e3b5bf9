#include "core/lessons/lesson_experiments.hpp"

#include <algorithm>
#include <cmath>

#include "core/calibration/calibrate_recording.hpp"
#include "core/calibration/calibration_report.hpp"
#include "core/calibration/ferraris_calibration.hpp"
#include "core/calibration/section_source.hpp"
#include "core/evaluation/evaluation.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/gimbal/imu_simulator.hpp"
#include "core/gimbal/motion_timeline.hpp"
#include "core/protocols/protocol.hpp"
#include "core/protocols/protocol_simulator.hpp"

namespace gimballab::core::lessons {

namespace gb = gimbal;
namespace cal = calibration;
namespace ev = evaluation;
using math::kDegPerRad;

namespace {

double param(const std::map<std::string, double>& p, ExperimentKind k, const std::string& name) {
  if (auto it = p.find(name); it != p.end()) return it->second;
  for (const auto& spec : experimentParams(k))
    if (spec.name == name) return spec.def;
  return 0.0;
}

/// A misalignment matrix with unit-norm rows, each axis tilted by `deg` towards the next one.
Eigen::Matrix3d misalignment(double deg, double sign) {
  const double s = std::sin(deg / kDegPerRad);
  Eigen::Matrix3d R;
  R << 1.0, sign * s, -0.5 * s, 0.5 * s, 1.0, sign * s, -sign * s, 0.5 * s, 1.0;
  for (int r = 0; r < 3; ++r) R.row(r).normalize();
  return R;
}

}  // namespace

PoseReadout poseReadout(const gb::DialAngles& d, const gb::GimbalErrors& errors) {
  const gb::GimbalModel model(errors);
  PoseReadout r;
  r.q_ES = model.q_ES(d);
  r.R_ES = r.q_ES.toRotationMatrix();
  r.euler = math::toEulerZyxDeg(r.q_ES);
  r.lock_margin_deg = model.lockMargin_deg(d);
  r.euler_margin_deg = 90.0 - std::abs(r.euler.pitch_deg);
  // At rest the accelerometer measures the reaction to gravity: +g along the up direction.
  r.acc_m_s2 = r.q_ES.conjugate() * Eigen::Vector3d(0, 0, math::kGravity_m_s2);
  r.tilt_deg = math::angleBetween_deg(r.acc_m_s2, Eigen::Vector3d::UnitZ());
  r.up = gb::axisUp(r.q_ES).axis;
  return r;
}

Eigen::Vector3d gyroReading(const gb::DialAngles& d, gb::Joint joint, double rate_dps) {
  const gb::GimbalModel model;
  const auto axes = model.axes(d);
  const Eigen::Vector3d axis_E = joint == gb::Joint::Bearing
                                     ? axes.bearing_E
                                     : (joint == gb::Joint::Outer ? axes.outer_E : axes.inner_E);
  return (model.q_ES(d).conjugate() * axis_E) * rate_dps;
}

Result<DriftRun> runDrift(const std::map<std::string, double>& params, uint64_t seed,
                          const std::vector<std::string>& filters) {
  const double bias = param(params, ExperimentKind::Drift, "bias_dps");
  const double noise = param(params, ExperimentKind::Drift, "noise");
  const double duration = param(params, ExperimentKind::Drift, "duration_s");
  const double swing = param(params, ExperimentKind::Drift, "swing_deg");
  gb::MotionTimeline tl;
  tl.hold(3.0);
  for (int k = 0; tl.duration_s() < duration; ++k) {
    const double sign = (k % 2 == 0) ? 1.0 : -1.0;
    if (swing > 0) tl.rotate(gb::Joint::Outer, sign * swing, 2.0);
    tl.hold(2.0);
    tl.rotate(gb::Joint::Inner, sign * 90.0, 2.5);
    tl.hold(2.0);
    tl.rotate(gb::Joint::Bearing, 72.0, 3.0);
    tl.hold(2.0);
  }
  gb::SimulationParams p;
  p.rate_hz = 100.0;
  p.seed = seed;
  p.imu.b_g = Eigen::Vector3d(bias, -0.6 * bias, 0.8 * bias);
  p.imu.acc_noise_ug_rtHz = 180.0 * noise;
  p.imu.gyr_noise_dps_rtHz = 0.007 * noise;
  p.sensor_id = "lesson";
  const Recording rec = gb::simulateRecording(tl, p);
  if (rec.n() < 2 || rec.true_q_ES.size() != rec.n())
    return fail(ErrorKind::Other, "drift: the simulation gave no samples");
  DriftRun run;
  run.filters = filters;
  const std::size_t stride = 10;  // 10 Hz error samples
  for (std::size_t i = 0; i < rec.n(); i += stride) {
    run.t_s.push_back(rec.t_s[i]);
    run.dials.push_back(tl.at(rec.t_s[i]));
    run.true_q_ES.push_back(rec.true_q_ES[i]);
  }
  for (const auto& f : filters) {
    auto q = filters::runFilter(f, {}, rec, filters::InitMode::First);
    if (!q) return std::unexpected(q.error());
    auto& e = run.error_deg[f];
    auto& est = run.q_ES[f];
    for (std::size_t i = 0; i < rec.n(); i += stride) {
      est.push_back((*q)[i]);
      const math::Quat err = (*q)[i] * rec.true_q_ES[i].conjugate();
      e.push_back(math::inclinationHeading(err).inclination_rad * kDegPerRad);
    }
    const std::size_t from = e.size() - std::max<std::size_t>(1, e.size() / 10);
    double sum = 0;
    for (std::size_t i = from; i < e.size(); ++i) sum += e[i];
    run.final_deg[f] = sum / static_cast<double>(e.size() - from);
  }
  return run;
}

Result<FerrarisRun> runFerraris(const std::map<std::string, double>& params, uint64_t seed) {
  const double scale = param(params, ExperimentKind::Ferraris, "scale_pct") / 100.0;
  const double mis = param(params, ExperimentKind::Ferraris, "misalignment_deg");
  const double ba = param(params, ExperimentKind::Ferraris, "acc_bias_m_s2");
  const double bg = param(params, ExperimentKind::Ferraris, "gyr_bias_dps");
  auto protocol = protocols::findProtocol("ferraris-gimbal");
  if (!protocol) return std::unexpected(protocol.error());
  gb::SimulationParams ideal;
  ideal.seed = seed;
  ideal.sensor_id = "ideal";
  gb::SimulationParams injected = ideal;
  injected.sensor_id = "lesson";
  auto& e = injected.imu;
  e.K_a = Eigen::Vector3d(1 + scale, 1 - 0.5 * scale, 1 + 0.7 * scale).asDiagonal();
  e.K_g = Eigen::Vector3d(1 - 0.6 * scale, 1 + scale, 1 + 0.4 * scale).asDiagonal();
  e.R_a = misalignment(mis, 1.0);
  e.R_g = misalignment(mis, -1.0);
  e.b_a = Eigen::Vector3d(ba, -0.7 * ba, 0.5 * ba);
  e.b_g = Eigen::Vector3d(bg, 0.5 * bg, -0.8 * bg);
  e.acc_noise_ug_rtHz = 180.0;
  e.gyr_noise_dps_rtHz = 0.007;
  const auto simIdeal = protocols::simulateProtocol(*protocol, ideal);
  const auto sim = protocols::simulateProtocol(*protocol, injected);

  FerrarisRun run;
  run.session_s = sim.recording.t_s.empty() ? 0.0 : sim.recording.t_s.back();
  run.readings.title =
      "What each pose and turn measures: ideal sensor against the sensor with errors";
  run.readings.headers = {"step",          "kind",          "ideal x",       "ideal y", "ideal z",
                          "with errors x", "with errors y", "with errors z", "unit"};
  for (std::size_t s = 0; s < sim.spans.size() && s < simIdeal.spans.size(); ++s) {
    const auto& span = sim.spans[s];
    if (span.end <= span.start) continue;
    auto measure = [&](const Recording& r, const protocols::StepSpan& sp) {
      Eigen::Vector3d v = Eigen::Vector3d::Zero();
      const std::size_t a = std::min(sp.start, r.n()), b = std::min(sp.end, r.n());
      if (sp.kind == protocols::StepKind::Rotation) {
        for (std::size_t i = a; i < b; ++i)
          v += r.gyr_rad_s[i] * kDegPerRad / r.rate_hz;  // integral, deg
      } else {
        const std::size_t skip =
            std::min<std::size_t>((b - a) / 3, static_cast<std::size_t>(r.rate_hz));
        for (std::size_t i = a + skip; i < b; ++i) v += r.acc_m_s2[i];
        v /= static_cast<double>(std::max<std::size_t>(1, b - a - skip));
      }
      return v;
    };
    const bool rot = span.kind == protocols::StepKind::Rotation;
    const Eigen::Vector3d vi = measure(simIdeal.recording, simIdeal.spans[s]),
                          ve = measure(sim.recording, span);
    const int d = rot ? 1 : 3;
    run.readings.addRow({Cell::label(span.section.empty() ? span.id : span.section),
                         Cell::label(rot ? "turn: gyro integral" : "pose: mean acc"),
                         Cell::number(vi.x(), d), Cell::number(vi.y(), d), Cell::number(vi.z(), d),
                         Cell::number(ve.x(), d), Cell::number(ve.y(), d), Cell::number(ve.z(), d),
                         Cell::label(rot ? "deg" : "m/s^2")});
    const auto& step = protocol->steps[std::min(span.step, protocol->steps.size() - 1)];
    run.poses.push_back({step.dials, rot ? step.joint : std::nullopt, rot ? step.angle_deg : 0.0});
  }
  run.readings.notes.push_back(
      "A pose sees gravity: scale and misalignment change the size and direction of the reading, "
      "the bias shifts it. "
      "A turn integrates the gyro: its scale and misalignment change the angle and axis, a gyro "
      "bias adds bias x time.");

  cal::CalibrationRequest request;
  request.sections.use_annotated = false;
  request.sections.expected_turn_deg = std::abs(protocol->expected_angle_deg);
  auto calibrated = cal::calibrateRecording(sim.recording, request);
  if (!calibrated) return std::unexpected(calibrated.error());
  const cal::CalibrationOutcome& outcome = calibrated->outcome;
  run.grade = cal::gradeName(outcome.grades.overall.grade);
  const auto& c = outcome.result.info;
  run.recovered.title = "Injected errors against what the calibration found";
  run.recovered.headers = {"error",        "injected x",   "injected y",   "injected z",
                           "calibrated x", "calibrated y", "calibrated z", "unit"};
  auto row = [&](const char* name, const Eigen::Vector3d& a, const Eigen::Vector3d& b, int d,
                 const char* unit) {
    run.recovered.addRow({Cell::label(name), Cell::number(a.x(), d), Cell::number(a.y(), d),
                          Cell::number(a.z(), d), Cell::number(b.x(), d), Cell::number(b.y(), d),
                          Cell::number(b.z(), d), Cell::label(unit)});
  };
  // The explicit return type evaluates the product (an Eigen expression would refer to the
  // destroyed temporary).
  auto offdiag = [](const Eigen::Matrix3d& R) -> Eigen::Vector3d {
    return Eigen::Vector3d(std::asin(std::clamp(R(0, 1), -1.0, 1.0)),
                           std::asin(std::clamp(R(1, 2), -1.0, 1.0)),
                           std::asin(std::clamp(R(2, 0), -1.0, 1.0))) *
           kDegPerRad;
  };
  row("acc scale - 1", (e.K_a.diagonal().array() - 1.0) * 100.0,
      (c.K_a.diagonal().array() - 1.0) * 100.0, 3, "%");
  row("gyro scale - 1", (e.K_g.diagonal().array() - 1.0) * 100.0,
      (c.K_g.diagonal().array() - 1.0) * 100.0, 3, "%");
  row("acc misalignment (xy, yz, zx)", offdiag(e.R_a), offdiag(c.R_a), 3, "deg");
  row("gyro misalignment (xy, yz, zx)", offdiag(e.R_g), offdiag(c.R_g), 3, "deg");
  row("acc bias", e.b_a, c.b_a, 4, "m/s^2");
  row("gyro bias", e.b_g, c.b_g, 4, "deg/s");
  run.recovered.notes.push_back("Calibrated from one simulated session of " +
                                formatFixed(run.session_s, 0) +
                                " s (six poses, three turns); grade: " + run.grade + ".");
  return run;
}

gb::GimbalErrors scaledErrors(gb::GimbalErrors g, double factor) {
  for (double* v : {&g.bearing_tilt_x_deg, &g.bearing_tilt_y_deg, &g.outer_tilt_x_deg,
                    &g.outer_tilt_z_deg, &g.inner_tilt_x_deg, &g.inner_tilt_y_deg,
                    &g.bearing_zero_deg, &g.outer_zero_deg, &g.inner_zero_deg,
                    &g.bearing_wobble_deg, &g.mount_roll_deg, &g.mount_pitch_deg, &g.mount_yaw_deg})
    *v *= factor;
  return g;
}

Result<StepsRun> runSteps(const std::map<std::string, double>& params, uint64_t seed) {
  const double factor = param(params, ExperimentKind::Steps, "gimbal_error");
  const int reps =
      static_cast<int>(std::lround(param(params, ExperimentKind::Steps, "repetitions")));
  const gb::GimbalErrors g = scaledErrors(gb::GimbalErrors::typical(seed), factor);
  StepsRun run;
  run.gimbal = g;
  run.table.title = "RMSE of madgwick on an ideal gimbal and on one with construction errors";
  run.table.headers = {"method", "gimbal", "RMSE pitch (deg)", "worst |error| (deg)"};
  for (const char* name : {"steps18-pitch", "defined-steps-pitch"}) {
    auto protocol = protocols::findProtocol(name);
    if (!protocol) return std::unexpected(protocol.error());
    for (int withErrors = 0; withErrors < 2; ++withErrors) {
      std::vector<ev::EvaluationInput> inputs;
      for (int r = 0; r < reps; ++r) {
        gb::SimulationParams p;
        p.seed = seed * 100 + static_cast<uint64_t>(r + 1);
        p.rate_hz = 102.4;
        p.imu.acc_noise_ug_rtHz = 180.0;
        p.imu.gyr_noise_dps_rtHz = 0.007;
        if (withErrors) p.gimbal = g;
        p.sensor_id = "lesson";
        auto sim = protocols::simulateProtocol(*protocol, p);
        inputs.push_back({std::move(sim.recording), "lesson", r + 1});
      }
      ev::EvaluationOptions o;
      o.filters = {{"madgwick", {}}};
      o.threads = 1;
      auto res = ev::evaluate(inputs, *protocol, o);
      if (!res) return std::unexpected(res.error());
      if (res->table.empty())
        return fail(ErrorKind::Other, std::string(name) + ": the evaluation gave no table");
      const auto& row = res->table.front();
      (withErrors ? run.rmse_errors_deg : run.rmse_ideal_deg)[name] = row.pitch.rmse_mean_deg;
      run.table.addRow(
          {Cell::label(name), Cell::label(withErrors ? "with construction errors" : "ideal"),
           Cell::number(row.pitch.rmse_mean_deg, 3), Cell::number(row.angle.max_abs_deg, 3)});
    }
  }
  run.table.notes.push_back(
      "The 18 deg method compares each step with the one before, so a tilted axis or a dial zero "
      "offset adds little; "
      "defined steps compare with absolute expected orientations, so the gimbal's own errors "
      "appear in the filter's RMSE.");
  return run;
}

}  // namespace gimballab::core::lessons
