#include "core/evaluation/gimbal_calibration.hpp"

#include <algorithm>

#include <Eigen/Eigenvalues>
#include <cmath>

namespace gimballab::core::evaluation {

using gimbal::DialAngles;
using protocols::StepKind;

namespace {

bool sameReading(double a, double b) {
  const double d = a - b;
  return std::abs(d - 360.0 * std::round(d / 360.0)) < 1e-6;
}
bool sameDials(const DialAngles& a, const DialAngles& b) {
  return sameReading(a.bearing_deg, b.bearing_deg) && sameReading(a.outer_deg, b.outer_deg) &&
         sameReading(a.inner_deg, b.inner_deg);
}

// The second half of a hold: the frame's swing after the previous turn has died out there, so
// its mean gyro reading is the bias.
SampleRange laterHalf(const SampleRange& r) { return {r.start + r.size() / 2, r.end}; }

Vec3 meanOf(const std::vector<Vec3>& v, const SampleRange& r) {
  Vec3 s = Vec3::Zero();
  for (std::size_t k = r.start; k < r.end; ++k) s += v[k];
  return r.size() ? Vec3(s / static_cast<double>(r.size())) : s;
}

}  // namespace

std::vector<std::string> GimbalObservationParams::validate() const {
  std::vector<std::string> p = rest.validate();
  if (!(rate_fraction >= 0.0 && rate_fraction < 1.0)) p.push_back("rate_fraction must be in [0, 1)");
  if (min_turn_samples < 3) p.push_back("min_turn_samples must be at least 3");
  return p;
}

Result<gimbal::IdentificationData> gimbalObservations(const Recording& rec,
                                                      const protocols::Protocol& protocol,
                                                      const std::string& name,
                                                      const GimbalObservationParams& params) {
  if (const auto bad = params.validate(); !bad.empty())
    return fail(ErrorKind::Usage, "gimbal observations: " + bad.front());
  if (!rec.units.isSi())
    return fail(ErrorKind::Units,
                name + ": data in " + rec.units.acc + " / " + rec.units.gyr +
                    ", need m/s^2 and rad/s: give the sensor's calibration",
                {name});
  if (const std::string bad = rec.checkConsistent(); !bad.empty())
    return fail(ErrorKind::Format, name + ": " + bad, {name});
  const std::vector<std::size_t> statics = protocol.staticSteps();
  if (statics.empty())
    return fail(ErrorKind::Protocol, "protocol '" + protocol.name + "' has no static steps", {protocol.source_path});
  const std::vector<SampleRange> rest = detectRestSections(rec, params.rest);
  if (auto c = checkSectionCount(rest, protocol, SectionMethod::Rest, name); !c)
    return fail(ErrorKind::Sections, c.error().message, {name});

  gimbal::IdentificationData out;
  for (std::size_t k = 0; k < statics.size(); ++k) {
    const protocols::ProtocolStep& step = protocol.steps[statics[k]];
    const SampleRange& r = rest[k];
    const Vec3 mean = meanOf(rec.acc_m_s2, r);
    if (!(mean.norm() > 1.0))
      return fail(ErrorKind::Format, name + ": hold of step '" + step.id + "' has no gravity reading", {name, r.start, "acc", step.id});
    const Vec3 up = mean.normalized();
    // Standard error of the mean direction, per cross component.
    double var = 0.0;
    for (std::size_t i = r.start; i < r.end; ++i) {
      const Vec3 d = rec.acc_m_s2[i].normalized() - up;
      var += d.squaredNorm() - std::pow(d.dot(up), 2);
    }
    const double n = static_cast<double>(r.size());
    gimbal::GravityObservation g;
    g.dials = step.dials;
    g.up_S = up;
    g.sigma_rad = std::sqrt(var / (2.0 * std::max(1.0, n - 1.0)) / std::max(1.0, n));
    g.where = name + " step '" + step.id + "'";
    out.gravity.push_back(g);
  }

  for (std::size_t k = 0; k + 1 < statics.size(); ++k) {
    // Exactly one rotation between the two holds, from the first's dials to the second's.
    const protocols::ProtocolStep* turn = nullptr;
    bool single = true;
    for (std::size_t s = statics[k] + 1; s < statics[k + 1]; ++s) {
      if (protocol.steps[s].kind == StepKind::Rotation) {
        if (turn) single = false;
        turn = &protocol.steps[s];
      } else {
        single = false;
      }
    }
    const protocols::ProtocolStep& a = protocol.steps[statics[k]];
    const protocols::ProtocolStep& b = protocol.steps[statics[k + 1]];
    if (!turn || !single || !turn->joint || !sameDials(a.dials, turn->dials) || !sameDials(b.dials, turn->end_dials))
      continue;
    const SampleRange span{rest[k].end, rest[k + 1].start};
    const Vec3 bias = 0.5 * (meanOf(rec.gyr_rad_s, laterHalf(rest[k])) + meanOf(rec.gyr_rad_s, laterHalf(rest[k + 1])));
    double peak = 0.0;
    for (std::size_t i = span.start; i < span.end; ++i) peak = std::max(peak, (rec.gyr_rad_s[i] - bias).norm());
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    Vec3 sum = Vec3::Zero();
    std::size_t used = 0;
    for (std::size_t i = span.start; i < span.end; ++i) {
      const Vec3 w = rec.gyr_rad_s[i] - bias;
      if (w.norm() < params.rate_fraction * peak || !(w.norm() > 0.0)) continue;
      M += w * w.transpose();
      sum += w;
      ++used;
    }
    if (used < params.min_turn_samples) continue;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(M);
    Vec3 u = eig.eigenvectors().col(2).normalized();
    if (u.dot(sum) < 0) u = -u;  // right-handed rotation direction of the turn
    double perp = 0.0, along = 0.0;
    for (std::size_t i = span.start; i < span.end; ++i) {
      const Vec3 w = rec.gyr_rad_s[i] - bias;
      if (w.norm() < params.rate_fraction * peak || !(w.norm() > 0.0)) continue;
      const double c = w.dot(u);
      perp += (w - c * u).squaredNorm();
      along += c * c;
    }
    gimbal::AxisObservation o;
    o.joint = *turn->joint;
    o.dials = turn->dials;
    // A positive dial turn is a right-handed rotation about -axis.
    o.axis_S = turn->angle_deg > 0 ? Vec3(-u) : u;
    o.sigma_rad = std::sqrt(perp / (2.0 * static_cast<double>(used - 1)) / std::max(along, 1e-30));
    o.where = name + " step '" + turn->id + "'";
    out.axes.push_back(o);
  }
  return out;
}

Result<gimbal::GimbalIdentification> identifyGimbalFromRecordings(
    const std::vector<Recording>& recordings, const protocols::Protocol& protocol,
    const GimbalObservationParams& params, const gimbal::IdentificationOptions& options) {
  if (recordings.empty()) return fail(ErrorKind::Usage, "gimbal calibration: no recordings given");
  gimbal::IdentificationData all;
  for (std::size_t i = 0; i < recordings.size(); ++i) {
    const Recording& rec = recordings[i];
    const std::string name = rec.source_path.empty() ? "recording " + std::to_string(i + 1) : rec.source_path;
    auto d = gimbalObservations(rec, protocol, name, params);
    if (!d) return std::unexpected(d.error());
    all.gravity.insert(all.gravity.end(), d->gravity.begin(), d->gravity.end());
    all.axes.insert(all.axes.end(), d->axes.begin(), d->axes.end());
  }
  return gimbal::identifyGimbal(all, options);
}

math::Quat referenceQ_ES(const protocols::ProtocolStep& step,
                         const std::optional<gimbal::GimbalErrors>& gimbal) {
  if (!gimbal) return step.expected_q_ES;
  return gimbal::GimbalModel(*gimbal).q_ES(step.dials);
}

ResultTable gimbalIdentificationTable(const gimbal::GimbalIdentification& id) {
  ResultTable t;
  t.title = "Gimbal model (errors of the construction)";
  t.headers = {"parameter", "estimate (deg)", "std (deg)"};
  t.keys = {"parameter", "estimate_deg", "std_deg"};
  const auto j = id.errors.toJson();
  for (const auto& key : gimbal::gimbalErrorKeys()) {
    const bool held = std::find(id.not_identifiable.begin(), id.not_identifiable.end(), key) != id.not_identifiable.end();
    const auto sd = id.std_deg.find(key);
    if (held || sd == id.std_deg.end()) {
      t.addRow({Cell::label(key), Cell::label("not identifiable"), Cell::label("")});
      continue;
    }
    const double v = j.contains(key) && j.at(key).is_number() ? j.at(key).get<double>() : 0.0;
    t.addRow({Cell::label(key), Cell::number(v, 4), Cell::number(sd->second, 4)});
  }
  t.notes.push_back(std::to_string(id.n_gravity) + " gravity directions and " + std::to_string(id.n_axes) +
                    " joint axes; RMS residual " + formatFixed(id.rms_gravity_deg, 4) + " deg (gravity), " +
                    formatFixed(id.rms_axes_deg, 4) + " deg (axes); sigma0 " + formatFixed(id.sigma0, 2) + ", " +
                    std::to_string(id.iterations) + " iterations" + (id.converged ? "" : ", not converged") + ".");
  if (!id.not_identifiable.empty())
    t.notes.push_back("Not identifiable parameters are held at 0: the data cannot tell them from the others "
                      "(heading and equivalent mount angles).");
  return t;
}

}  // namespace gimballab::core::evaluation
