#include "core/gimbal/gimbal_identification.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

namespace gimballab::core::gimbal {

namespace {

// Internal parameters: the GimbalErrors keys, except that the wobble enters as its two
// Cartesian components (amplitude * cos / sin of the phase), which are smooth at amplitude 0.
enum Param {
  kBearingTiltX, kBearingTiltY, kOuterTiltX, kOuterTiltZ, kInnerTiltX, kInnerTiltY,
  kBearingZero, kOuterZero, kInnerZero, kWobbleX, kWobbleY, kMountRoll, kMountPitch, kMountYaw,
  kNumParams
};
constexpr const char* kParamNames[kNumParams] = {
    "bearing_tilt_x_deg", "bearing_tilt_y_deg", "outer_tilt_x_deg", "outer_tilt_z_deg",
    "inner_tilt_x_deg",   "inner_tilt_y_deg",   "bearing_zero_deg", "outer_zero_deg",
    "inner_zero_deg",     "bearing_wobble_x_deg", "bearing_wobble_y_deg", "mount_roll_deg",
    "mount_pitch_deg",    "mount_yaw_deg"};
// Which parameters are held at 0 first when the data leave directions undetermined: the ones
// that are substitutes for others by construction (heading, wobble, dial zeros, the outer
// axis's turn about the vertical), then the rest from the sensor end backwards.
constexpr Param kGaugeOrder[kNumParams] = {
    kBearingZero, kWobbleX,  kWobbleY,    kInnerZero,  kOuterZero,  kOuterTiltZ,  kMountYaw,
    kMountPitch,  kMountRoll, kInnerTiltY, kInnerTiltX, kOuterTiltX, kBearingTiltY, kBearingTiltX};

using Params = Eigen::Matrix<double, kNumParams, 1>;

GimbalErrors toErrors(const Params& p) {
  GimbalErrors e;
  e.bearing_tilt_x_deg = p(kBearingTiltX);
  e.bearing_tilt_y_deg = p(kBearingTiltY);
  e.outer_tilt_x_deg = p(kOuterTiltX);
  e.outer_tilt_z_deg = p(kOuterTiltZ);
  e.inner_tilt_x_deg = p(kInnerTiltX);
  e.inner_tilt_y_deg = p(kInnerTiltY);
  e.bearing_zero_deg = p(kBearingZero);
  e.outer_zero_deg = p(kOuterZero);
  e.inner_zero_deg = p(kInnerZero);
  e.bearing_wobble_deg = std::hypot(p(kWobbleX), p(kWobbleY));
  e.bearing_wobble_phase_deg =
      e.bearing_wobble_deg > 0.0 ? std::atan2(p(kWobbleY), p(kWobbleX)) * math::kDegPerRad : 0.0;
  e.mount_roll_deg = p(kMountRoll);
  e.mount_pitch_deg = p(kMountPitch);
  e.mount_yaw_deg = p(kMountYaw);
  return e;
}

Vec3 predictedUp(const GimbalModel& m, const DialAngles& d) {
  return m.q_ES(d).conjugate() * Vec3::UnitZ();
}
// The axis as the gyro sees it: the sensor-frame rotation of a small positive turn of the joint
// (GimbalModel::axes gives the bearing axis without the wobble, which also tilts it).
Vec3 predictedAxis(const GimbalModel& m, Joint j, const DialAngles& d) {
  constexpr double kStep_deg = 0.1;
  DialAngles e = d;
  dial(e, j) += kStep_deg;
  const Vec3 turn = math::quatLog(m.q_ES(d).conjugate() * m.q_ES(e));
  return -turn.normalized();  // a positive dial turn is right-handed about -axis
}

// Two unit vectors across `v`.
std::pair<Vec3, Vec3> crossBasis(const Vec3& v) {
  const Vec3 helper = std::abs(v.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 e1 = v.cross(helper).normalized();
  return {e1, v.cross(e1).normalized()};
}

struct Problem {
  const IdentificationData* data = nullptr;
  std::vector<std::pair<Vec3, Vec3>> gravityBasis, axisBasis;
  std::vector<double> gravityWeight, axisWeight;  // 1 / sigma
  bool weighted = true;

  Eigen::Index rows() const {
    return 2 * static_cast<Eigen::Index>(data->gravity.size() + data->axes.size());
  }
  // Weighted residuals (or plain angles in rad when !weighted).
  Eigen::VectorXd residuals(const Params& p) const {
    const GimbalModel m(toErrors(p));
    Eigen::VectorXd r(rows());
    Eigen::Index k = 0;
    for (std::size_t i = 0; i < data->gravity.size(); ++i) {
      const Vec3 up = predictedUp(m, data->gravity[i].dials);
      const double w = weighted ? gravityWeight[i] : 1.0;
      r(k++) = w * gravityBasis[i].first.dot(up);
      r(k++) = w * gravityBasis[i].second.dot(up);
    }
    for (std::size_t i = 0; i < data->axes.size(); ++i) {
      const AxisObservation& o = data->axes[i];
      const Vec3 ax = predictedAxis(m, o.joint, o.dials);
      const double w = weighted ? axisWeight[i] : 1.0;
      r(k++) = w * axisBasis[i].first.dot(ax);
      r(k++) = w * axisBasis[i].second.dot(ax);
    }
    return r;
  }
  // Central-difference Jacobian with respect to the parameters in `free`, per degree.
  Eigen::MatrixXd jacobian(const Params& p, const std::vector<int>& free) const {
    constexpr double h = 1e-4;
    Eigen::MatrixXd J(rows(), static_cast<Eigen::Index>(free.size()));
    for (std::size_t c = 0; c < free.size(); ++c) {
      Params a = p, b = p;
      a(free[c]) += h;
      b(free[c]) -= h;
      J.col(static_cast<Eigen::Index>(c)) = (residuals(a) - residuals(b)) / (2.0 * h);
    }
    return J;
  }
};

double rmsAngle_deg(const Eigen::VectorXd& plain, Eigen::Index from, Eigen::Index count) {
  if (count == 0) return 0.0;
  double s = 0.0;
  for (Eigen::Index i = 0; i < count; ++i) {
    const double a = plain(from + 2 * i), b = plain(from + 2 * i + 1);
    s += a * a + b * b;
  }
  return std::sqrt(s / static_cast<double>(count)) * math::kDegPerRad;
}

int rankOf(const Eigen::MatrixXd& m, double tol) {
  if (m.size() == 0) return 0;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(m);
  const auto& s = svd.singularValues();
  int r = 0;
  for (Eigen::Index i = 0; i < s.size(); ++i)
    if (s(i) > tol) ++r;
  return r;
}

}  // namespace

const std::vector<std::string>& gimbalErrorKeys() {
  static const std::vector<std::string> keys = {
      "bearing_tilt_x_deg", "bearing_tilt_y_deg", "outer_tilt_x_deg", "outer_tilt_z_deg",
      "inner_tilt_x_deg",   "inner_tilt_y_deg",   "bearing_zero_deg", "outer_zero_deg",
      "inner_zero_deg",     "bearing_wobble_deg", "bearing_wobble_phase_deg", "mount_roll_deg",
      "mount_pitch_deg",    "mount_yaw_deg"};
  return keys;
}

std::vector<std::string> IdentificationOptions::validate() const {
  std::vector<std::string> p;
  if (max_iterations < 1) p.push_back("max_iterations must be at least 1");
  if (!(tolerance_deg > 0.0)) p.push_back("tolerance_deg must be positive");
  if (!(null_tolerance > 0.0 && null_tolerance < 1.0)) p.push_back("null_tolerance must be in (0, 1)");
  if (!(min_sigma_rad > 0.0)) p.push_back("min_sigma_rad must be positive");
  return p;
}

IdentificationData predictObservations(const GimbalErrors& errors, const IdentificationData& layout) {
  const GimbalModel m(errors);
  IdentificationData out = layout;
  for (auto& g : out.gravity) g.up_S = predictedUp(m, g.dials);
  for (auto& a : out.axes) a.axis_S = predictedAxis(m, a.joint, a.dials);
  return out;
}

Result<GimbalIdentification> identifyGimbal(const IdentificationData& data,
                                            const IdentificationOptions& options) {
  if (const auto bad = options.validate(); !bad.empty())
    return fail("gimbal identification options: " + bad.front());
  for (const auto& g : data.gravity)
    if (!g.up_S.allFinite() || g.up_S.norm() < 0.5 || !(g.sigma_rad >= 0.0))
      return fail(g.where + ": gravity direction is not a finite unit vector with a standard error >= 0");
  for (const auto& a : data.axes)
    if (!a.axis_S.allFinite() || a.axis_S.norm() < 0.5 || !(a.sigma_rad >= 0.0))
      return fail(a.where + ": joint axis is not a finite unit vector with a standard error >= 0");
  if (data.gravity.size() + data.axes.size() < 3)
    return fail("gimbal identification: " + std::to_string(data.gravity.size()) + " holds and " +
                std::to_string(data.axes.size()) + " turns are too few (need at least 3 observations)");

  Problem prob;
  prob.data = &data;
  for (const auto& g : data.gravity) {
    prob.gravityBasis.push_back(crossBasis(g.up_S.normalized()));
    prob.gravityWeight.push_back(1.0 / std::max(g.sigma_rad, options.min_sigma_rad));
  }
  for (const auto& a : data.axes) {
    prob.axisBasis.push_back(crossBasis(a.axis_S.normalized()));
    prob.axisWeight.push_back(1.0 / std::max(a.sigma_rad, options.min_sigma_rad));
  }

  GimbalIdentification out;
  out.n_gravity = data.gravity.size();
  out.n_axes = data.axes.size();

  // 1. What the observations can determine: the null space of the unweighted Jacobian of all
  //    parameters at the ideal gimbal, where the substitutions between parameters are exact.
  std::vector<int> all(kNumParams);
  for (int i = 0; i < kNumParams; ++i) all[static_cast<std::size_t>(i)] = i;
  Problem plain = prob;
  plain.weighted = false;
  const Eigen::MatrixXd J0 = plain.jacobian(Params::Zero(), all);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd0(J0, Eigen::ComputeFullV);
  const Eigen::VectorXd s0 = svd0.singularValues();
  const double smax = s0.size() ? s0(0) : 0.0;
  if (!(smax > 0.0)) return fail("gimbal identification: the observations do not depend on the gimbal parameters");
  int rank = 0;
  for (Eigen::Index i = 0; i < s0.size(); ++i) {
    out.singular_values.push_back(s0(i));
    if (s0(i) > options.null_tolerance * smax) ++rank;
  }
  out.null_dimension = kNumParams - rank;
  const Eigen::MatrixXd N = svd0.matrixV().rightCols(out.null_dimension);  // 14 x k basis

  // 2. Hold parameters at 0 in the preferred order until they pin down every null direction.
  std::vector<bool> fixed(kNumParams, false);
  {
    std::vector<int> chosen;
    int have = 0;
    for (Param cand : kGaugeOrder) {
      if (have == out.null_dimension) break;
      std::vector<int> trial = chosen;
      trial.push_back(cand);
      Eigen::MatrixXd rowsN(static_cast<Eigen::Index>(trial.size()), N.cols());
      for (std::size_t r = 0; r < trial.size(); ++r) rowsN.row(static_cast<Eigen::Index>(r)) = N.row(trial[r]);
      const int rk = rankOf(rowsN, 1e-6);
      if (rk > have) {
        chosen = trial;
        have = rk;
        fixed[static_cast<std::size_t>(cand)] = true;
      }
    }
  }
  std::vector<int> free;
  for (int i = 0; i < kNumParams; ++i)
    if (!fixed[static_cast<std::size_t>(i)]) free.push_back(i);

  // 3. Levenberg-Marquardt over the free parameters, from the ideal gimbal.
  Params p = Params::Zero();
  Eigen::VectorXd r = prob.residuals(p);
  double cost = r.squaredNorm();
  double lambda = 1e-3;
  for (int it = 0; it < options.max_iterations; ++it) {
    out.iterations = it + 1;
    const Eigen::MatrixXd J = prob.jacobian(p, free);
    const Eigen::MatrixXd A = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    bool improved = false;
    double stepMax = 0.0;
    for (int tries = 0; tries < 12 && !improved; ++tries) {
      Eigen::MatrixXd Ad = A;
      for (Eigen::Index i = 0; i < Ad.rows(); ++i) Ad(i, i) += lambda * std::max(A(i, i), 1e-12);
      const Eigen::VectorXd delta = Ad.ldlt().solve(-g);
      Params trial = p;
      for (std::size_t c = 0; c < free.size(); ++c) trial(free[c]) += delta(static_cast<Eigen::Index>(c));
      const Eigen::VectorXd rt = prob.residuals(trial);
      const double ct = rt.squaredNorm();
      if (std::isfinite(ct) && ct <= cost) {
        p = trial;
        r = rt;
        cost = ct;
        lambda = std::max(lambda / 10.0, 1e-12);
        improved = true;
        stepMax = delta.cwiseAbs().maxCoeff();
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved || stepMax < options.tolerance_deg) {
      out.converged = true;
      break;
    }
  }

  // 4. Covariance from the normal matrix and the residual variance factor.
  const Eigen::MatrixXd J = prob.jacobian(p, free);
  const Eigen::MatrixXd A = J.transpose() * J;
  const Eigen::Index dof = J.rows() - J.cols();
  const double s2 = dof > 0 ? cost / static_cast<double>(dof) : 1.0;
  out.sigma0 = std::sqrt(s2);
  const Eigen::MatrixXd C = s2 * A.ldlt().solve(Eigen::MatrixXd::Identity(A.rows(), A.cols()));
  out.covariance = C;
  for (int f : free) out.covariance_keys.push_back(kParamNames[f]);

  out.errors = toErrors(p);
  const Eigen::VectorXd plainRes = plain.residuals(p);
  out.rms_gravity_deg = rmsAngle_deg(plainRes, 0, static_cast<Eigen::Index>(data.gravity.size()));
  out.rms_axes_deg = rmsAngle_deg(plainRes, 2 * static_cast<Eigen::Index>(data.gravity.size()),
                                  static_cast<Eigen::Index>(data.axes.size()));

  // Per key: the wobble amplitude and phase come from its two components.
  auto col = [&](int param) -> Eigen::Index {
    for (std::size_t c = 0; c < free.size(); ++c)
      if (free[c] == param) return static_cast<Eigen::Index>(c);
    return -1;
  };
  for (const std::string& key : gimbalErrorKeys()) {
    if (key == "bearing_wobble_deg" || key == "bearing_wobble_phase_deg") {
      const Eigen::Index cx = col(kWobbleX), cy = col(kWobbleY);
      if (cx < 0 || cy < 0) {
        out.not_identifiable.push_back(key);
        continue;
      }
      const double wx = p(kWobbleX), wy = p(kWobbleY), a = std::hypot(wx, wy);
      Eigen::Vector2d grad;
      if (key == "bearing_wobble_deg")
        grad = a > 0 ? Eigen::Vector2d(wx / a, wy / a) : Eigen::Vector2d(1.0, 0.0);
      else
        grad = a > 0 ? Eigen::Vector2d(-wy, wx) / (a * a) * math::kDegPerRad : Eigen::Vector2d(0.0, 0.0);
      Eigen::Matrix2d c2;
      c2 << C(cx, cx), C(cx, cy), C(cy, cx), C(cy, cy);
      out.estimated.push_back(key);
      out.std_deg[key] = a > 0 || key == "bearing_wobble_deg" ? std::sqrt(grad.dot(c2 * grad))
                                                              : std::numeric_limits<double>::infinity();
      continue;
    }
    int param = -1;
    for (int i = 0; i < kNumParams; ++i)
      if (key == kParamNames[i]) param = i;
    const Eigen::Index c = param >= 0 ? col(param) : -1;
    if (c < 0) {
      out.not_identifiable.push_back(key);
      continue;
    }
    out.estimated.push_back(key);
    out.std_deg[key] = std::sqrt(std::max(0.0, C(c, c)));
  }
  return out;
}

nlohmann::json GimbalIdentification::toJson() const {
  nlohmann::json stds = nlohmann::json::object();
  for (const std::string& key : gimbalErrorKeys()) {
    auto it = std_deg.find(key);
    stds[key] = it != std_deg.end() && std::isfinite(it->second) ? nlohmann::json(it->second) : nlohmann::json(nullptr);
  }
  return {{"gimbal_errors", errors.toJson()},
          {"gimbal_errors_std", stds},
          {"not_identifiable", not_identifiable},
          {"n_gravity", n_gravity},
          {"n_axes", n_axes},
          {"null_dimension", null_dimension},
          {"sigma0", sigma0},
          {"rms_gravity_deg", rms_gravity_deg},
          {"rms_axes_deg", rms_axes_deg},
          {"iterations", iterations},
          {"converged", converged}};
}

Result<GimbalErrors> gimbalErrorsFromFileJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) return fail(ErrorKind::Format, where + ": a gimbal model must be a JSON object", {where});
  if (j.contains("gimbal_errors")) {
    auto e = GimbalErrors::fromJson(j.at("gimbal_errors"), where + " gimbal_errors");
    if (!e) return fail(ErrorKind::Format, e.error().message, {where, {}, "gimbal_errors", {}});
    return e;
  }
  auto e = GimbalErrors::fromJson(j, where);
  if (!e) return fail(ErrorKind::Format, e.error().message, {where});
  return e;
}

Result<GimbalErrors> readGimbalFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(ErrorKind::Io, path + ": cannot open the gimbal model", {path});
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    return fail(ErrorKind::Format, path + ": not valid JSON (" + e.what() + ")", {path});
  }
  return gimbalErrorsFromFileJson(j, path);
}

}  // namespace gimballab::core::gimbal
