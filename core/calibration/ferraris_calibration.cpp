#include "core/calibration/ferraris_calibration.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/math/rotation.hpp"
#include "core/sample_timing.hpp"

namespace gimballab::core::calibration {

namespace {

/// Running sum of vectors, added in sample order in double precision: the same operations as
/// numpy's reduction along axis 0 of an (n, 3) array, which imucal uses for every mean and sum
/// (no pairwise summation along that axis), so integer raw data give bit-identical means.
struct VecSum {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  void add(const Eigen::Vector3d& v) { s += v; }
  Eigen::Vector3d value() const { return s; }
  Eigen::Vector3d mean(std::size_t n) const { return s / static_cast<double>(n); }
};

/// Inverse of a positive diagonal matrix as 1 / k (as LAPACK's inverse of a diagonal matrix;
/// Eigen's 3x3 cofactor inverse rounds differently).
Eigen::Matrix3d diagInverse(const Eigen::Matrix3d& k) {
  return k.diagonal().cwiseInverse().asDiagonal();
}

std::string fmt(double v, int precision = 3) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(precision);
  os << v;
  return os.str();
}

Eigen::Vector3d axisOf(std::size_t i) {
  return Eigen::Vector3d::Unit(static_cast<Eigen::Index>(i));
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

}  // namespace

double FerrarisParams::expectedAngleDeg() const {
  if (expected_angle_deg) return *expected_angle_deg;
  return cal_type == CalType::Turntable ? -720.0 : -360.0;
}

std::vector<std::string> FerrarisParams::validate() const {
  std::vector<std::string> p;
  if (!(std::isfinite(gravity_m_s2) && gravity_m_s2 != 0.0))
    p.push_back("gravity must be a non-zero number of m/s^2");
  if (!(std::isfinite(expectedAngleDeg()) && expectedAngleDeg() != 0.0))
    p.push_back("expected angle must be a non-zero number of degrees");
  if (!(std::isfinite(rate_hz) && rate_hz >= 0.0))
    p.push_back("rate_hz must be >= 0 (0 = from the recording)");
  if (!(angle_tolerance > 0.0)) p.push_back("angle_tolerance must be > 0");
  if (!(static_gyro_std_limit_dps > 0.0)) p.push_back("static_gyro_std_limit_dps must be > 0");
  if (!(static_gyro_std_ratio > 1.0)) p.push_back("static_gyro_std_ratio must be > 1");
  if (!(static_acc_std_limit > 0.0)) p.push_back("static_acc_std_limit must be > 0");
  if (!(max_position_tilt_deg > 0.0 && max_position_tilt_deg < 90.0))
    p.push_back("max_position_tilt_deg must be in (0, 90)");
  return p;
}

Result<FerrarisResult> computeFerraris(const Recording& rec, const FerrarisSections& sections,
                                       const FerrarisParams& params) {
  if (const auto p = params.validate(); !p.empty())
    return fail("Ferraris calibration: " + p.front());
  if (const auto bad = rec.checkConsistent(); !bad.empty())
    return fail("Ferraris calibration: recording: " + bad);
  if (const auto p = sections.validate(rec.n()); !p.empty()) {
    std::string msg = "Ferraris calibration: ";
    for (std::size_t i = 0; i < p.size(); ++i) msg += (i ? "; " : "") + p[i];
    return fail(msg);
  }
  for (std::size_t k = 0; k < sections.ranges.size(); ++k) {
    const SampleRange r = *sections.ranges[k];
    for (std::size_t i = r.start; i < r.end; ++i)
      if (!rec.acc_m_s2[i].allFinite() || !rec.gyr_rad_s[i].allFinite())
        return fail("Ferraris calibration: section " + std::string(kFerrarisLabels[k]) +
                    ": sample " + std::to_string(i) +
                    " has a non-finite acc or gyr value (sensor not enabled or corrupt data)");
  }
  FerrarisResult out;
  out.sections = sections;
  out.gravity_m_s2 = params.gravity_m_s2;
  out.expected_angle_deg = params.expectedAngleDeg();
  out.rate_hz = params.rate_hz > 0.0 ? params.rate_hz : rec.rate_hz;
  if (!(out.rate_hz > 0.0 && std::isfinite(out.rate_hz)))
    return fail(
        "Ferraris calibration: the sampling rate is unknown (recording has none); give it "
        "explicitly");
  const double g = params.gravity_m_s2;
  const double fs = out.rate_hz;
  const double expected = out.expected_angle_deg;

  // Units: gyr in rad/s (the Recording's SI unit) enters as deg/s, as imucal expects.
  const bool gyr_si = rec.units.gyr == "rad/s";
  out.gyr_factor = gyr_si ? math::kDegPerRad : 1.0;
  const bool gyr_known = gyr_si || rec.units.gyr == "deg/s";
  CalibrationInfo& cal = out.info;
  cal.from_acc_unit = rec.units.acc;
  cal.from_gyr_unit = gyr_si ? std::string("deg/s") : rec.units.gyr;
  cal.comment = params.comment;
  cal.cal_type = params.cal_type;
  const auto gyr = [&](std::size_t i) -> Eigen::Vector3d {
    return rec.gyr_rad_s[i] * out.gyr_factor;
  };
  // Rotation integrals over time: sum / fs for evenly stamped samples (imucal's rectangle
  // rule, bit for bit), else each sample weighted by the half steps on both sides of it, so
  // that lost samples do not shorten the turn (docs/ALGORITHMS.md, "Time stamps").
  const std::vector<double> steps = sampleSteps(rec, fs);
  const auto integrate = [&](const SampleRange& r, auto&& value) -> Eigen::Vector3d {
    const std::vector<double> w = integrationWeights(steps, 1.0 / fs, r.start, r.end);
    VecSum sum;
    if (w.empty()) {
      for (std::size_t i = r.start; i < r.end; ++i) sum.add(value(i));
      return sum.value() / fs;
    }
    for (std::size_t i = r.start; i < r.end; ++i) sum.add(value(i) * w[i - r.start]);
    return sum.value();
  };

  // Static means.
  std::array<Eigen::Vector3d, kStaticSections> acc_mean, gyr_mean;
  VecSum gyr_all;
  std::size_t n_static = 0;
  for (std::size_t s = 0; s < kStaticSections; ++s) {
    const SampleRange r = *sections.ranges[s];
    VecSum a, w;
    for (std::size_t i = r.start; i < r.end; ++i) {
      a.add(rec.acc_m_s2[i]);
      w.add(gyr(i));
      gyr_all.add(gyr(i));
    }
    acc_mean[s] = a.mean(r.size());
    gyr_mean[s] = w.mean(r.size());
    n_static += r.size();
  }
  // Columns: x, y, z; labels are ordered x_p, x_a, y_p, y_a, z_p, z_a.
  Eigen::Matrix3d U_p, U_n, G_p, G_n;
  for (int c = 0; c < 3; ++c) {
    U_p.col(c) = acc_mean[static_cast<std::size_t>(2 * c)];
    U_n.col(c) = acc_mean[static_cast<std::size_t>(2 * c + 1)];
    G_p.col(c) = gyr_mean[static_cast<std::size_t>(2 * c)];
    G_n.col(c) = gyr_mean[static_cast<std::size_t>(2 * c + 1)];
  }

  // Accelerometer (paper eq. 19-23).
  const Eigen::Matrix3d B_a = (U_p + U_n) / 2.0;
  cal.b_a = B_a.diagonal();
  const Eigen::Matrix3d U_d = U_p - U_n;
  const Eigen::Vector3d row_sq(U_d.row(0).squaredNorm(), U_d.row(1).squaredNorm(),
                               U_d.row(2).squaredNorm());
  const Eigen::Vector3d k_a_sq = (1.0 / (4.0 * (g * g))) * row_sq;
  cal.K_a = k_a_sq.cwiseSqrt().asDiagonal();
  if (!(cal.K_a.diagonal().minCoeff() > 0.0))
    return fail(
        "Ferraris calibration: accelerometer scale is zero (static sections have identical means): "
        "check the sections");
  cal.R_a = (diagInverse(cal.K_a) * U_d) / (2.0 * g);

  // Gyroscope bias, g-sensitivity (eq. 9).
  cal.b_g = gyr_all.mean(n_static);
  cal.K_ga = (G_p - G_n) / (2.0 * g);

  // Rotations (eq. 12-15).
  const Eigen::Matrix3d acc_mat = cal.R_a.inverse() * diagInverse(cal.K_a);
  Eigen::Matrix3d W;
  for (std::size_t j = 0; j < 3; ++j) {
    const SampleRange r = *sections.ranges[kStaticSections + j];
    W.col(static_cast<Eigen::Index>(j)) = integrate(r, [&](std::size_t i) -> Eigen::Vector3d {
      const Eigen::Vector3d acc_cal = acc_mat * (rec.acc_m_s2[i] - cal.b_a);
      return gyr(i) - (cal.K_ga * acc_cal + cal.b_g);
    });
  }
  const Eigen::Matrix3d M = W * (1.0 / expected);
  const Eigen::Vector3d m_sq(M.row(0).squaredNorm(), M.row(1).squaredNorm(),
                             M.row(2).squaredNorm());
  cal.K_g = m_sq.cwiseSqrt().asDiagonal();
  if (!(cal.K_g.diagonal().minCoeff() > 0.0))
    return fail(
        "Ferraris calibration: gyroscope scale is zero (rotation sections integrate to nothing): "
        "check x_rot, y_rot, z_rot");
  cal.R_g = diagInverse(cal.K_g) * M;
  if (const auto p = cal.validate(); !p.empty())
    return fail("Ferraris calibration: result unusable: " + p.front());

  // ---- quality figures ----
  FerrarisQuality& q = out.quality;
  auto& warn = out.warnings;
  std::vector<double> gyr_stds;
  const double kg_mean = cal.K_g.diagonal().cwiseAbs().mean();
  for (std::size_t s = 0; s < kStaticSections; ++s) {
    StaticSectionQuality sq;
    sq.label = std::string(kFerrarisLabels[s]);
    sq.range = *sections.ranges[s];
    sq.acc_mean = acc_mean[s];
    sq.gyr_mean = gyr_mean[s];
    long double nsum = 0, nsq = 0, cal_norm = 0;
    VecSum var;
    for (std::size_t i = sq.range.start; i < sq.range.end; ++i) {
      const double nrm = rec.acc_m_s2[i].norm();
      nsum += nrm;
      nsq += static_cast<long double>(nrm) * nrm;
      var.add((gyr(i) - sq.gyr_mean).cwiseAbs2());
      cal_norm += cal.calibrateAcc(rec.acc_m_s2[i]).norm();
    }
    const long double n = static_cast<long double>(sq.range.size());
    sq.acc_norm_mean = static_cast<double>(nsum / n);
    const double acc_var = std::max(0.0, static_cast<double>(nsq / n - (nsum / n) * (nsum / n)));
    sq.acc_norm_std_rel = sq.acc_norm_mean > 0.0 ? std::sqrt(acc_var) / sq.acc_norm_mean : 0.0;
    sq.gyr_std = std::sqrt(var.mean(sq.range.size()).sum());
    // gyr is in deg/s after the factor; raw units are judged in deg/s through the K_g just
    // computed (mean |K_g| diagonal, from-unit per deg/s).
    if (gyr_known) sq.gyr_std_dps = sq.gyr_std;
    else if (kg_mean > 0.0 && std::isfinite(kg_mean)) sq.gyr_std_dps = sq.gyr_std / kg_mean;
    const double sign = s % 2 == 0 ? 1.0 : -1.0;
    // A zero mean acc (a sensor that was not enabled) points along no axis: 180 deg, so the
    // tilt check questions the section, where angleBetween_deg's 0 for a zero vector would
    // pass it as perfectly aligned.
    sq.position_tilt_deg =
        sq.acc_mean.isZero(0.0) ? 180.0 : math::angleBetween_deg(sq.acc_mean, sign * axisOf(s / 2));
    sq.acc_cal_norm_m_s2 = static_cast<double>(cal_norm / n);
    sq.acc_cal_error_m_s2 = sq.acc_cal_norm_m_s2 - std::abs(g);
    gyr_stds.push_back(sq.gyr_std);
    q.statics.push_back(sq);
  }
  const double gyr_std_median = median(gyr_stds);
  for (auto& sq : q.statics) {
    const double gyr_limit = gyr_known ? params.static_gyro_std_limit_dps
                                       : params.static_gyro_std_ratio * gyr_std_median;
    const double gyr_ratio = gyr_limit > 0.0 ? sq.gyr_std / gyr_limit : 0.0;
    const double acc_ratio = sq.acc_norm_std_rel / params.static_acc_std_limit;
    const double tilt_ratio = sq.position_tilt_deg / params.max_position_tilt_deg;
    sq.motion = gyr_ratio > 1.0 || acc_ratio > 1.0;
    sq.confidence =
        1.0 / (1.0 + gyr_ratio * gyr_ratio + acc_ratio * acc_ratio + tilt_ratio * tilt_ratio);
    if (sq.motion)
      warn.push_back("section " + sq.label + " (samples " + std::to_string(sq.range.start) + "-" +
                     std::to_string(sq.range.end) + "): motion in a static section (gyr STD " +
                     fmt(sq.gyr_std, 3) + (gyr_known ? " deg/s" : " " + rec.units.gyr) +
                     ", |acc| STD " + fmt(100.0 * sq.acc_norm_std_rel, 2) +
                     " % of its mean): shorten or move the section");
    if (sq.position_tilt_deg > params.max_position_tilt_deg)
      warn.push_back("section " + sq.label + ": gravity is " + fmt(sq.position_tilt_deg, 1) +
                     " deg away from the " + (sq.label[2] == 'p' ? "+" : "-") +
                     std::string(1, sq.label[0]) + " axis: is the label right?");
  }

  const Eigen::Matrix3d gyr_mat = cal.R_g.inverse() * diagInverse(cal.K_g);
  for (std::size_t j = 0; j < 3; ++j) {
    RotationSectionQuality rq;
    rq.label = std::string(kFerrarisLabels[kStaticSections + j]);
    rq.range = *sections.ranges[kStaticSections + j];
    rq.integral_raw = W.col(static_cast<Eigen::Index>(j));
    const double nrm = rq.integral_raw.norm();
    rq.axis = nrm > 0.0 ? Eigen::Vector3d(rq.integral_raw / nrm) : Eigen::Vector3d::Zero();
    rq.axis_dominance = std::abs(rq.axis(static_cast<Eigen::Index>(j)));
    rq.axis_offset_deg = std::acos(std::clamp(rq.axis_dominance, 0.0, 1.0)) * math::kDegPerRad;
    if (gyr_known) rq.angle_raw_deg = rq.integral_raw(static_cast<Eigen::Index>(j));
    rq.integral_cal_deg = integrate(rq.range, [&](std::size_t i) -> Eigen::Vector3d {
      const Eigen::Vector3d acc_cal = acc_mat * (rec.acc_m_s2[i] - cal.b_a);
      return gyr_mat * (gyr(i) - cal.K_ga * acc_cal - cal.b_g);
    });
    rq.angle_cal_deg = rq.integral_cal_deg(static_cast<Eigen::Index>(j));
    rq.sense_matches = (rq.integral_raw(static_cast<Eigen::Index>(j)) > 0.0) == (expected > 0.0);
    double angle_ratio = 0.0;
    if (rq.angle_raw_deg)
      angle_ratio =
          (std::abs(*rq.angle_raw_deg) / std::abs(expected) - 1.0) / params.angle_tolerance;
    const double axis_ratio = rq.axis_offset_deg / 10.0;
    rq.confidence = (rq.sense_matches ? 1.0 : 0.5) /
                    (1.0 + angle_ratio * angle_ratio + axis_ratio * axis_ratio);
    if (!rq.sense_matches)
      warn.push_back("section " + rq.label + ": turned the other way than expected (integral " +
                     fmt(rq.integral_raw(static_cast<Eigen::Index>(j)), 1) +
                     (gyr_known ? " deg" : " " + rec.units.gyr + "*s") + ", expected " +
                     fmt(expected, 0) +
                     " deg): R_g gets a negative diagonal; if the turn really went this way, "
                     "use expected angle " +
                     fmt(-expected, 0) + " deg");
    if (rq.angle_raw_deg &&
        std::abs(std::abs(*rq.angle_raw_deg) / std::abs(expected) - 1.0) > params.angle_tolerance)
      warn.push_back("section " + rq.label + ": integrates to " +
                     fmt(std::abs(*rq.angle_raw_deg), 1) + " deg, expected " +
                     fmt(std::abs(expected), 0) + " deg (" +
                     fmt(100.0 * (std::abs(*rq.angle_raw_deg) / std::abs(expected) - 1.0), 1) +
                     " %): wrong sampling rate (" + fmt(fs, 3) +
                     " Hz used), incomplete turn or wrong expected angle?");
    if (!steps.empty()) {
      for (std::size_t i = rq.range.start + 1; i < rq.range.end; ++i)
        if (steps[i] > kRegularIntervalFactor / fs) {
          ++rq.gaps;
          rq.gap_time_s += steps[i] - 1.0 / fs;
          rq.longest_gap_s = std::max(rq.longest_gap_s, steps[i]);
        }
      if (rq.longest_gap_s > kRotationGapWarn_s)
        warn.push_back("section " + rq.label + ": " + std::to_string(rq.gaps) +
                       (rq.gaps == 1 ? " gap" : " gaps") + " in the time stamps, the longest " +
                       fmt(rq.longest_gap_s, 3) + " s (" + fmt(rq.gap_time_s, 3) +
                       " s without samples in all): the rate during a gap is not measured");
    }
    if (rq.axis_offset_deg > 10.0)
      warn.push_back("section " + rq.label + ": the rotation axis is " +
                     fmt(rq.axis_offset_deg, 1) + " deg off the sensor " +
                     std::string(1, rq.label[0]) + " axis: is the label right?");
    q.rotations.push_back(rq);
  }
  if (!gyr_known) {
    const Eigen::Vector3d k = cal.K_g.diagonal();
    if (k.maxCoeff() / k.minCoeff() - 1.0 > 2.0 * params.angle_tolerance)
      warn.push_back(
          "gyro scale differs by " + fmt(100.0 * (k.maxCoeff() / k.minCoeff() - 1.0), 1) +
          " % between axes (K_g diagonal " + fmt(k(0), 4) + ", " + fmt(k(1), 4) + ", " +
          fmt(k(2), 4) +
          "): an incomplete or extra turn? (the angle itself cannot be checked in raw units)");
  }

  q.R_a_non_orthogonality_deg = columnNonOrthogonalityDeg(cal.R_a);
  q.R_g_non_orthogonality_deg = columnNonOrthogonalityDeg(cal.R_g);
  const double det_g = cal.R_g.determinant();
  q.reversed_rotation = cal.R_g.diagonal().minCoeff() < 0.0 || det_g < 0.0;
  if (q.reversed_rotation)
    warn.push_back(
        "reversed rotation: R_g diagonal (" + fmt(cal.R_g(0, 0), 4) + ", " + fmt(cal.R_g(1, 1), 4) +
        ", " + fmt(cal.R_g(2, 2), 4) + "), det " + fmt(det_g, 4) +
        ": the recording turned the other way than the expected angle " + fmt(expected, 0) +
        " deg; applying this calibration flips the gyro sign; recompute with expected angle " +
        fmt(-expected, 0) + " deg if the turns were meant that way");
  q.confidence = 1.0;
  for (const auto& s : q.statics) q.confidence = std::min(q.confidence, s.confidence);
  for (const auto& r : q.rotations) q.confidence = std::min(q.confidence, r.confidence);
  return out;
}

}  // namespace gimballab::core::calibration
