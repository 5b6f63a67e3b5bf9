#include "core/gimbal/imu_model.hpp"

#include <algorithm>
#include <cmath>

#include "core/math/rotation.hpp"

namespace gimballab::core::gimbal {

namespace {
nlohmann::json matJson(const Eigen::Matrix3d& m) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) j.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return j;
}
nlohmann::json vecJson(const Eigen::Vector3d& v) { return {v(0), v(1), v(2)}; }

Result<Eigen::Matrix3d> matFrom(const nlohmann::json& j, const std::string& key, const std::string& where) {
  const auto& m = j.at(key);
  if (!m.is_array() || m.size() != 3) return fail(where + ": '" + key + "' must be a 3x3 nested list");
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r) {
    const auto& row = m.at(static_cast<std::size_t>(r));
    if (!row.is_array() || row.size() != 3) return fail(where + ": '" + key + "' row " + std::to_string(r) + " must have 3 numbers");
    for (int c = 0; c < 3; ++c) {
      if (!row.at(static_cast<std::size_t>(c)).is_number()) return fail(where + ": '" + key + "' has a non-number");
      out(r, c) = row.at(static_cast<std::size_t>(c)).get<double>();
    }
  }
  return out;
}
Result<Eigen::Vector3d> vecFrom(const nlohmann::json& j, const std::string& key, const std::string& where) {
  const auto& v = j.at(key);
  if (!v.is_array() || v.size() != 3) return fail(where + ": '" + key + "' must be a list of 3 numbers");
  Eigen::Vector3d out;
  for (int k = 0; k < 3; ++k) {
    if (!v.at(static_cast<std::size_t>(k)).is_number()) return fail(where + ": '" + key + "' has a non-number");
    out(k) = v.at(static_cast<std::size_t>(k)).get<double>();
  }
  return out;
}

Eigen::Matrix3d misalignment(std::mt19937_64& rng, double max_off) {
  std::uniform_real_distribution<double> u(-max_off, max_off);
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k)
      if (i != k) r(i, k) = u(rng);
  for (int i = 0; i < 3; ++i) r.row(i).normalize();
  return r;
}
Eigen::Matrix3d scale(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  std::bernoulli_distribution sign(0.5);
  Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
  for (int i = 0; i < 3; ++i) k(i, i) = 1.0 + (sign(rng) ? 1.0 : -1.0) * u(rng);
  return k;
}
}  // namespace

std::vector<std::string> ImuErrors::validate() const {
  std::vector<std::string> p;
  auto finite = [&](const auto& m, const char* name) {
    if (!m.allFinite()) p.push_back(std::string(name) + " has non-finite entries");
  };
  finite(K_a, "K_a"); finite(R_a, "R_a"); finite(b_a, "b_a"); finite(K_g, "K_g");
  finite(R_g, "R_g"); finite(K_ga, "K_ga"); finite(b_g, "b_g");
  for (const auto& [k, name] : {std::pair{&K_a, "K_a"}, std::pair{&K_g, "K_g"}}) {
    const Eigen::Matrix3d off = *k - Eigen::Matrix3d(k->diagonal().asDiagonal());
    if (off.norm() > 0.0 || (k->diagonal().array() <= 0.0).any())
      p.push_back(std::string(name) + " must be diagonal with positive entries");
  }
  for (const auto& [r, name] : {std::pair{&R_a, "R_a"}, std::pair{&R_g, "R_g"}})
    for (int i = 0; i < 3; ++i)
      if (std::abs(r->row(i).norm() - 1.0) > 1e-6)
        p.push_back(std::string(name) + " row " + std::to_string(i) + " must have unit norm");
  if (acc_noise_ug_rtHz < 0 || gyr_noise_dps_rtHz < 0 || gyr_bias_walk_dps_rts < 0 ||
      acc_bias_walk_m_s2_rts < 0)
    p.push_back("noise densities must not be negative");
  if (!(acc_range_g > 0) || !(gyr_range_dps > 0)) p.push_back("ranges must be positive");
  return p;
}

ImuErrors ImuErrors::typical(uint64_t seed) {
  std::mt19937_64 rng(seed * 0x2545F4914F6CDD1DULL + 1);
  ImuErrors e;
  e.K_a = scale(rng, 0.003, 0.025);
  e.R_a = misalignment(rng, 0.015);
  std::uniform_real_distribution<double> ba(-0.6, 0.6), bg(-0.6, 0.6), kga(-5e-4, 5e-4);
  for (int i = 0; i < 3; ++i) e.b_a(i) = ba(rng);
  e.K_g = scale(rng, 0.0, 0.03);
  e.R_g = misalignment(rng, 0.015);
  for (int i = 0; i < 3; ++i) e.b_g(i) = bg(rng);
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) e.K_ga(i, k) = kga(rng);
  e.acc_noise_ug_rtHz = 180.0;
  e.gyr_noise_dps_rtHz = 0.007;
  e.gyr_bias_walk_dps_rts = 2e-4;
  e.quantise = true;
  return e;
}

nlohmann::json ImuErrors::toJson() const {
  return {{"K_a", matJson(K_a)}, {"R_a", matJson(R_a)}, {"b_a", vecJson(b_a)},
          {"K_g", matJson(K_g)}, {"R_g", matJson(R_g)}, {"K_ga", matJson(K_ga)},
          {"b_g", vecJson(b_g)}, {"acc_unit", "m/s^2"}, {"gyr_unit", "deg/s"},
          {"acc_noise_ug_rtHz", acc_noise_ug_rtHz}, {"gyr_noise_dps_rtHz", gyr_noise_dps_rtHz},
          {"gyr_bias_walk_dps_rts", gyr_bias_walk_dps_rts},
          {"acc_bias_walk_m_s2_rts", acc_bias_walk_m_s2_rts}, {"quantise", quantise},
          {"acc_range_g", acc_range_g}, {"gyr_range_dps", gyr_range_dps}};
}

Result<ImuErrors> ImuErrors::fromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) return fail(where + ": IMU errors must be a JSON object");
  ImuErrors e;
  static const char* kKnown[] = {"K_a", "R_a", "b_a", "K_g", "R_g", "K_ga", "b_g", "acc_unit", "gyr_unit",
                                 "acc_noise_ug_rtHz", "gyr_noise_dps_rtHz", "gyr_bias_walk_dps_rts",
                                 "acc_bias_walk_m_s2_rts",
                                 "quantise", "acc_range_g", "gyr_range_dps"};
  for (const auto& [key, value] : j.items()) {
    if (std::find(std::begin(kKnown), std::end(kKnown), key) == std::end(kKnown))
      return fail(where + ": unknown IMU error field '" + key + "'");
  }
  if (j.contains("acc_unit") && j.at("acc_unit") != "m/s^2") return fail(where + ": acc_unit must be \"m/s^2\"");
  if (j.contains("gyr_unit") && j.at("gyr_unit") != "deg/s") return fail(where + ": gyr_unit must be \"deg/s\"");
  for (const auto& [key, target] : {std::pair{"K_a", &e.K_a}, std::pair{"R_a", &e.R_a}, std::pair{"K_g", &e.K_g},
                                    std::pair{"R_g", &e.R_g}, std::pair{"K_ga", &e.K_ga}}) {
    if (!j.contains(key)) continue;
    auto m = matFrom(j, key, where);
    if (!m) return std::unexpected(m.error());
    *target = *m;
  }
  for (const auto& [key, target] : {std::pair{"b_a", &e.b_a}, std::pair{"b_g", &e.b_g}}) {
    if (!j.contains(key)) continue;
    auto v = vecFrom(j, key, where);
    if (!v) return std::unexpected(v.error());
    *target = *v;
  }
  for (const auto& [key, target] : {std::pair{"acc_noise_ug_rtHz", &e.acc_noise_ug_rtHz},
                                    std::pair{"gyr_noise_dps_rtHz", &e.gyr_noise_dps_rtHz},
                                    std::pair{"gyr_bias_walk_dps_rts", &e.gyr_bias_walk_dps_rts},
                                    std::pair{"acc_bias_walk_m_s2_rts", &e.acc_bias_walk_m_s2_rts},
                                    std::pair{"acc_range_g", &e.acc_range_g},
                                    std::pair{"gyr_range_dps", &e.gyr_range_dps}}) {
    if (!j.contains(key)) continue;
    if (!j.at(key).is_number()) return fail(where + ": '" + key + "' must be a number");
    *target = j.at(key).get<double>();
  }
  if (j.contains("quantise")) {
    if (!j.at("quantise").is_boolean()) return fail(where + ": 'quantise' must be true or false");
    e.quantise = j.at("quantise").get<bool>();
  }
  const auto problems = e.validate();
  if (!problems.empty()) return fail(where + ": " + problems.front());
  return e;
}

ImuSensorModel::ImuSensorModel(const ImuErrors& errors, double rate_hz, uint64_t seed)
    : m_e(errors), m_rng(seed) {
  m_accMatrix = errors.K_a * errors.R_a;
  m_gyrMatrix = errors.K_g * errors.R_g;
  // White noise of a density over the Nyquist band: sigma = density * sqrt(fs / 2).
  const double band = std::sqrt(rate_hz / 2.0);
  m_accSigma = errors.acc_noise_ug_rtHz * 1e-6 * math::kGravity_m_s2 * band;
  m_gyrSigma = errors.gyr_noise_dps_rtHz * band;
  m_walkSigma = errors.gyr_bias_walk_dps_rts * std::sqrt(1.0 / rate_hz);
  m_accWalkSigma = errors.acc_bias_walk_m_s2_rts * std::sqrt(1.0 / rate_hz);
}

void ImuSensorModel::measure(const Eigen::Vector3d& acc_true, const Eigen::Vector3d& gyr_true_rad_s,
                             Eigen::Vector3d& acc_out, Eigen::Vector3d& gyr_out) {
  Eigen::Vector3d acc = m_accMatrix * acc_true + m_e.b_a;
  // Drawn only when set, so that sensors without it keep their noise sequence.
  if (m_accWalkSigma > 0.0) {
    for (int k = 0; k < 3; ++k) m_accBiasWalk(k) += m_accWalkSigma * m_normal(m_rng);
    acc += m_accBiasWalk;
  }
  const Eigen::Vector3d gyr_true_dps = gyr_true_rad_s * math::kDegPerRad;
  if (m_walkSigma > 0.0)
    for (int k = 0; k < 3; ++k) m_biasWalk(k) += m_walkSigma * m_normal(m_rng);
  Eigen::Vector3d gyr = m_gyrMatrix * gyr_true_dps + m_e.K_ga * acc_true + m_e.b_g + m_biasWalk;
  if (m_accSigma > 0.0)
    for (int k = 0; k < 3; ++k) acc(k) += m_accSigma * m_normal(m_rng);
  if (m_gyrSigma > 0.0)
    for (int k = 0; k < 3; ++k) gyr(k) += m_gyrSigma * m_normal(m_rng);
  if (m_e.quantise) {
    const double accLsb = m_e.acc_range_g * math::kGravity_m_s2 / 32768.0;
    const double gyrLsb = m_e.gyr_range_dps / 32768.0;
    for (int k = 0; k < 3; ++k) {
      acc(k) = std::clamp(std::round(acc(k) / accLsb), -32768.0, 32767.0) * accLsb;
      gyr(k) = std::clamp(std::round(gyr(k) / gyrLsb), -32768.0, 32767.0) * gyrLsb;
    }
  }
  acc_out = acc;
  gyr_out = gyr * math::kRadPerDeg;
}

}  // namespace gimballab::core::gimbal
