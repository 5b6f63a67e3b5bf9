#include "core/gimbal/imu_simulator.hpp"

#include <cmath>

namespace gimballab::core::gimbal {

std::size_t sampleAtOrAfter(double t_s, double rate_hz) {
  if (!(t_s > 0.0)) return 0;
  return static_cast<std::size_t>(std::ceil(t_s * rate_hz - 1e-9));
}

Recording simulateRecording(const MotionTimeline& timeline, const SimulationParams& p) {
  const GimbalModel model(p.gimbal);
  ImuSensorModel sensor(p.imu, p.rate_hz, p.seed);
  const std::size_t n = static_cast<std::size_t>(std::floor(timeline.duration_s() * p.rate_hz + 1e-9)) + 1;
  const double dt = 1.0 / p.rate_hz;

  Recording rec;
  rec.format = "simulated";
  rec.rate_hz = p.rate_hz;
  rec.sensor_id = p.sensor_id;
  rec.t_s.resize(n);
  rec.acc_m_s2.resize(n);
  rec.gyr_rad_s.resize(n);
  rec.true_q_ES.resize(n);
  const Eigen::Vector3d g_E(0.0, 0.0, p.gravity_m_s2);
  Quat prev = model.q_ES(timeline.at(-dt));
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    Quat q = model.q_ES(timeline.at(t));
    if (q.dot(prev) < 0.0) q.coeffs() = -q.coeffs();  // continuous sign along the track
    const Eigen::Vector3d gyr_true = math::quatLog(prev.conjugate() * q) / dt;
    const Eigen::Vector3d acc_true = q.conjugate() * g_E;
    rec.t_s[k] = t;
    sensor.measure(acc_true, gyr_true, rec.acc_m_s2[k], rec.gyr_rad_s[k]);
    rec.true_q_ES[k] = q;
    prev = q;
  }
  rec.metadata["rate_hz"] = std::to_string(p.rate_hz);
  rec.metadata["seed"] = std::to_string(p.seed);
  return rec;
}

}  // namespace gimballab::core::gimbal
