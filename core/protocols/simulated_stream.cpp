#include "core/protocols/simulated_stream.hpp"

#include <algorithm>
#include <cmath>

namespace gimballab::core::protocols {

std::vector<std::string> ManualStreamParams::validate() const {
  std::vector<std::string> p;
  if (!std::isfinite(max_dial_rate_deg_s) || max_dial_rate_deg_s <= 0.0)
    p.push_back("max_dial_rate_deg_s must be a positive number");
  if (!std::isfinite(start.bearing_deg) || !std::isfinite(start.outer_deg) || !std::isfinite(start.inner_deg))
    p.push_back("start dials must be finite");
  return p;
}

namespace {
Result<void> checkSim(const gimbal::SimulationParams& params) {
  if (!std::isfinite(params.rate_hz) || params.rate_hz <= 0.0)
    return fail("simulated stream: rate_hz must be positive");
  std::vector<std::string> problems = params.imu.validate();
  for (auto& g : params.gimbal.validate()) problems.push_back(std::move(g));
  if (!problems.empty()) return fail("simulated stream: " + problems.front());
  return {};
}
}  // namespace

SimulatedStream::SimulatedStream(const gimbal::SimulationParams& params)
    : m_params(params), m_model(params.gimbal), m_sensor(params.imu, params.rate_hz, params.seed) {}

Result<SimulatedStream> SimulatedStream::autoOperator(const Protocol& protocol, const gimbal::SimulationParams& params,
                                                      const OperatorTiming& timing, int repetitions) {
  if (auto ok = checkSim(params); !ok) return std::unexpected(ok.error());
  if (protocol.steps.empty()) return fail("simulated stream: protocol '" + protocol.name + "' has no steps");
  if (repetitions < 1) return fail("simulated stream: repetitions must be at least 1");
  SimulatedStream s(params);
  std::size_t first = 0;
  for (int r = 0; r < repetitions; ++r) {
    std::vector<std::pair<double, double>> step_t;
    s.m_runs.push_back(buildTimeline(protocol, timing, params.seed + static_cast<uint64_t>(r), &step_t));
    const gimbal::MotionTimeline& tl = s.m_runs.back();
    // Same sample count and span rule as simulateRecording / simulateProtocol.
    const auto n = static_cast<std::size_t>(std::floor(tl.duration_s() * params.rate_hz + 1e-9)) + 1;
    s.m_spans.push_back(stepSpans(protocol, step_t, params.rate_hz, n, first));
    s.m_runStart.push_back(first);
    first += n;
  }
  s.m_runStart.push_back(first);
  return s;
}

Result<SimulatedStream> SimulatedStream::manual(const gimbal::SimulationParams& params, const ManualStreamParams& manual) {
  if (auto ok = checkSim(params); !ok) return std::unexpected(ok.error());
  if (auto problems = manual.validate(); !problems.empty()) return fail("simulated stream: " + problems.front());
  SimulatedStream s(params);
  s.m_manual = true;
  s.m_manualParams = manual;
  s.m_dials = s.m_target = manual.start;
  return s;
}

void SimulatedStream::setSpeed(double factor) {
  if (std::isfinite(factor) && factor > 0.0) m_speed = factor;
}

bool SimulatedStream::setTargetDials(const DialAngles& d) {
  if (!m_manual || !std::isfinite(d.bearing_deg) || !std::isfinite(d.outer_deg) || !std::isfinite(d.inner_deg))
    return false;
  m_target = d;
  return true;
}

DialAngles SimulatedStream::currentDials() const {
  if (m_manual) return m_dials;
  if (m_k == 0) return m_runs.front().at(0.0);
  const std::size_t k = std::min(m_k - 1, m_runStart.back() - 1);
  const auto run = static_cast<std::size_t>(std::upper_bound(m_runStart.begin(), m_runStart.end() - 1, k) - m_runStart.begin()) - 1;
  return m_runs[run].at(static_cast<double>(k - m_runStart[run]) / m_params.rate_hz);
}

bool SimulatedStream::finished() const { return !m_manual && m_k >= m_runStart.back(); }

std::size_t SimulatedStream::totalSamples() const { return m_manual ? 0 : m_runStart.back(); }

Recording SimulatedStream::advance(double wall_dt_s) {
  if (!std::isfinite(wall_dt_s) || wall_dt_s <= 0.0) return nextSamples(0);
  m_owed_s += wall_dt_s * m_speed;
  const double n = std::floor(m_owed_s * m_params.rate_hz + 1e-9);
  m_owed_s -= n / m_params.rate_hz;
  return nextSamples(static_cast<std::size_t>(n));
}

Recording SimulatedStream::nextSamples(std::size_t n) {
  Recording out;
  out.format = "simulated";
  out.rate_hz = m_params.rate_hz;
  out.sensor_id = m_params.sensor_id;
  if (!m_manual) n = std::min(n, m_runStart.back() - m_k);
  out.t_s.reserve(n);
  out.acc_m_s2.reserve(n);
  out.gyr_rad_s.reserve(n);
  out.true_q_ES.reserve(n);
  for (std::size_t i = 0; i < n; ++i) produceOne(out);
  return out;
}

void SimulatedStream::produceOne(Recording& out) {
  const double dt = 1.0 / m_params.rate_hz;
  DialAngles d;
  if (m_manual) {
    const double step = m_manualParams.max_dial_rate_deg_s * dt;
    auto approach = [step](double cur, double target) {
      const double diff = target - cur;
      return std::abs(diff) <= step ? target : cur + std::copysign(step, diff);
    };
    if (m_k > 0) {
      m_dials.bearing_deg = approach(m_dials.bearing_deg, m_target.bearing_deg);
      m_dials.outer_deg = approach(m_dials.outer_deg, m_target.outer_deg);
      m_dials.inner_deg = approach(m_dials.inner_deg, m_target.inner_deg);
    }
    d = m_dials;
    if (!m_prev) m_prev = m_model.q_ES(d);
  } else {
    const auto run = static_cast<std::size_t>(std::upper_bound(m_runStart.begin(), m_runStart.end() - 1, m_k) - m_runStart.begin()) - 1;
    const std::size_t local = m_k - m_runStart[run];
    // Same time arithmetic as simulateRecording, so repetition 0 is bit-identical.
    d = m_runs[run].at(static_cast<double>(local) * dt);
    if (!m_prev) m_prev = m_model.q_ES(m_runs[run].at(-dt));
  }
  Quat q = m_model.q_ES(d);
  if (q.dot(*m_prev) < 0.0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d gyr_true = math::quatLog(m_prev->conjugate() * q) / dt;
  const Eigen::Vector3d acc_true = q.conjugate() * Eigen::Vector3d(0.0, 0.0, m_params.gravity_m_s2);
  Eigen::Vector3d acc, gyr;
  m_sensor.measure(acc_true, gyr_true, acc, gyr);
  out.t_s.push_back(static_cast<double>(m_k) * dt);
  out.acc_m_s2.push_back(acc);
  out.gyr_rad_s.push_back(gyr);
  out.true_q_ES.push_back(q);
  m_prev = q;
  ++m_k;
}

}  // namespace gimballab::core::protocols
