#include "core/filters/filter_registry.hpp"

#include "core/sample_timing.hpp"

#include <cmath>
#include <functional>

#include "core/filters/gyro_integrator.hpp"
#include "core/filters/madgwick.hpp"
#include "core/filters/mahony.hpp"
#include "core/filters/offline_smoother.hpp"
#include "core/filters/vqf.hpp"

namespace gimballab::core::filters {

namespace {

std::vector<FilterParamInfo> vqfParamInfo() {
  const VqfParams d;
  return {
      {"tau_acc", d.tau_acc_s, "s", "accelerometer low-pass time constant (trust in acc vs gyro)", 0.01, 30.0},
      {"motion_bias_est", d.motion_bias_est ? 1.0 : 0.0, "bool", "estimate gyro bias during motion", 0.0, 1.0},
      {"rest_bias_est", d.rest_bias_est ? 1.0 : 0.0, "bool", "estimate gyro bias during detected rest", 0.0, 1.0},
      {"bias_sigma_init", d.bias_sigma_init_deg_s, "deg/s", "standard deviation of the initial bias estimate",
       0.01, 10.0},
      {"bias_forgetting_time", d.bias_forgetting_time_s, "s", "time for the bias variance to grow by (0.1 deg/s)^2",
       1.0, 10000.0},
      {"bias_clip", d.bias_clip_deg_s, "deg/s", "largest bias magnitude per axis", 0.1, 20.0},
      {"bias_sigma_motion", d.bias_sigma_motion_deg_s, "deg/s", "measurement sigma of the motion bias update",
       0.001, 10.0},
      {"bias_vertical_forgetting_factor", d.bias_vertical_forgetting_factor, "1",
       "relative forgetting of the vertical bias component in motion", 0.0, 1.0},
      {"bias_sigma_rest", d.bias_sigma_rest_deg_s, "deg/s", "measurement sigma of the rest bias update", 0.001, 10.0},
      {"rest_min_t", d.rest_min_t_s, "s", "minimum rest duration before rest is detected", 0.0, 10.0},
      {"rest_filter_tau", d.rest_filter_tau_s, "s", "time constant of the rest-detection low-pass filters", 0.01, 10.0},
      {"rest_th_gyr", d.rest_th_gyr_deg_s, "deg/s", "rest threshold of the gyro deviation", 0.01, 20.0},
      {"rest_th_acc", d.rest_th_acc_m_s2, "m/s^2", "rest threshold of the acc deviation", 0.01, 5.0},
  };
}

std::vector<FilterParamInfo> smootherParamInfo() {
  const SmootherParams d;
  return {
      {"gyr_noise", d.gyr_noise_deg_s_rhz, "deg/s/sqrt(Hz)", "effective gyro noise density driving the inclination",
       1e-4, 1.0},
      {"acc_noise", d.acc_noise_m_s2_rhz, "m/s^2/sqrt(Hz)", "effective acc noise density driving the velocity", 1e-4,
       1.0},
      {"vel_noise", d.vel_noise_m_s_rhz, "m/s/sqrt(Hz)",
       "density of the zero-velocity pseudo-measurement in motion (how far the velocity strays from zero)", 1e-4, 10.0},
      {"rest_vel_noise", d.rest_vel_noise_m_s, "m/s", "per-sample noise of the zero-velocity measurement at rest",
       1e-4, 1.0},
      {"acc_disturbance", d.acc_disturbance_m_s2, "m/s^2", "| |a| - g | that doubles the acc noise variance", 0.1,
       1000.0},
      {"bias_walk", d.bias_walk_deg_s_rs, "deg/s/sqrt(s)", "gyro bias random walk", 0.0, 0.1},
      {"bias_sigma_init", d.bias_sigma_init_deg_s, "deg/s", "standard deviation of the initial bias", 0.01, 10.0},
      {"rest_gyr_noise", d.rest_gyr_noise_deg_s, "deg/s", "per-sample noise of the gyro as a bias measurement at rest",
       0.001, 10.0},
      {"rest_min_t", d.rest_min_t_s, "s", "minimum rest duration", 0.0, 10.0},
      {"rest_th_gyr", d.rest_th_gyr_deg_s, "deg/s", "rest threshold of the gyro deviation from its local mean", 0.01,
       20.0},
      {"rest_th_acc", d.rest_th_acc_m_s2, "m/s^2", "rest threshold of the acc deviation from its local mean", 0.01,
       5.0},
  };
}

const std::vector<FilterInfo>& registry() {
  static const std::vector<FilterInfo> r = [] {
    std::vector<FilterInfo> v;
    v.push_back({"gyro", "strapdown gyroscope integration (exact exponential map; drifts)", true, {},
                 "Gyroscope integration"});
    v.push_back({"madgwick", "Madgwick gradient-descent IMU filter (Madgwick 2010)", true,
                 {{"beta", MadgwickParams{}.beta, "rad/s", "gradient-descent gain", 0.0, 1.0}}, "Madgwick"});
    v.push_back({"mahony", "Mahony explicit complementary IMU filter (Mahony et al. 2008)", true,
                 {{"kp", MahonyParams{}.kp, "1/s", "proportional gain", 0.0, 10.0},
                  {"ki", MahonyParams{}.ki, "1/s^2", "integral gain (0 disables the bias integral)", 0.0, 1.0}},
                 "Mahony"});
    v.push_back({"vqf", "VQF 6D: acc low-pass in an almost-inertial frame, rest detection, gyro bias "
                        "estimation (Laidig & Seel 2023)",
                 true, vqfParamInfo(), "VQF"});
    auto basic = vqfParamInfo();
    std::erase_if(basic, [](const FilterParamInfo& p) { return p.name != "tau_acc"; });
    v.push_back({"vqf_basic", "VQF 6D without bias estimation and rest detection", true, basic, "VQF basic"});
    v.push_back({"vqf_offline",
                 "offline VQF: forward and time-reversed bias estimates fused, zero-phase inclination correction "
                 "(batch only)",
                 false, vqfParamInfo(), "VQF offline"});
    v.push_back({"smoother",
                 "offline smoother: error-state Kalman filter on inclination, gyro bias and velocity with rest and "
                 "disturbance handling, forward then Rauch-Tung-Striebel backward over the whole recording (batch only)",
                 false, smootherParamInfo(), "Offline smoother"});
    return v;
  }();
  return r;
}

std::string joinProblems(const std::vector<std::string>& p) {
  std::string s;
  for (const auto& x : p) s += (s.empty() ? "" : "; ") + x;
  return s;
}

/// All parameters of one filter resolved from the map, ready to construct it.
struct Resolved {
  std::string name;
  MadgwickParams madgwick;
  MahonyParams mahony;
  VqfParams vqf;
  SmootherParams smoother;
};

Result<bool> boolParam(const std::string& filter, const std::string& key, double v) {
  if (v == 0.0) return false;
  if (v == 1.0) return true;
  return fail("filter '" + filter + "': parameter '" + key + "' must be 0 or 1, got " + std::to_string(v));
}

Result<Resolved> resolve(const std::string& name, const std::map<std::string, double>& params) {
  const FilterInfo* info = findFilter(name);
  if (!info) {
    std::string known;
    for (const auto& f : registry()) known += (known.empty() ? "" : ", ") + f.name;
    return fail("unknown filter '" + name + "' (known: " + known + ")");
  }
  for (const auto& [k, v] : params) {
    bool found = false;
    for (const auto& p : info->params) found = found || p.name == k;
    if (!found) {
      std::string known;
      for (const auto& p : info->params) known += (known.empty() ? "" : ", ") + p.name;
      return fail("filter '" + name + "': unknown parameter '" + k + "' (known: " + (known.empty() ? "none" : known) +
                  ")");
    }
    if (!std::isfinite(v)) return fail("filter '" + name + "': parameter '" + k + "' is not finite");
  }
  Resolved r;
  r.name = name;
  auto get = [&](const char* key, double def) {
    const auto it = params.find(key);
    return it == params.end() ? def : it->second;
  };
  std::vector<std::string> problems;
  if (name == "madgwick") {
    r.madgwick.beta = get("beta", r.madgwick.beta);
    problems = r.madgwick.validate();
  } else if (name == "mahony") {
    r.mahony.kp = get("kp", r.mahony.kp);
    r.mahony.ki = get("ki", r.mahony.ki);
    problems = r.mahony.validate();
  } else if (name == "vqf" || name == "vqf_basic" || name == "vqf_offline") {
    VqfParams& q = r.vqf;
    q.tau_acc_s = get("tau_acc", q.tau_acc_s);
    if (name == "vqf_basic") {
      q.motion_bias_est = false;
      q.rest_bias_est = false;
    } else {
      auto mb = boolParam(name, "motion_bias_est", get("motion_bias_est", q.motion_bias_est ? 1.0 : 0.0));
      if (!mb) return std::unexpected(mb.error());
      auto rb = boolParam(name, "rest_bias_est", get("rest_bias_est", q.rest_bias_est ? 1.0 : 0.0));
      if (!rb) return std::unexpected(rb.error());
      q.motion_bias_est = *mb;
      q.rest_bias_est = *rb;
      q.bias_sigma_init_deg_s = get("bias_sigma_init", q.bias_sigma_init_deg_s);
      q.bias_forgetting_time_s = get("bias_forgetting_time", q.bias_forgetting_time_s);
      q.bias_clip_deg_s = get("bias_clip", q.bias_clip_deg_s);
      q.bias_sigma_motion_deg_s = get("bias_sigma_motion", q.bias_sigma_motion_deg_s);
      q.bias_vertical_forgetting_factor = get("bias_vertical_forgetting_factor", q.bias_vertical_forgetting_factor);
      q.bias_sigma_rest_deg_s = get("bias_sigma_rest", q.bias_sigma_rest_deg_s);
      q.rest_min_t_s = get("rest_min_t", q.rest_min_t_s);
      q.rest_filter_tau_s = get("rest_filter_tau", q.rest_filter_tau_s);
      q.rest_th_gyr_deg_s = get("rest_th_gyr", q.rest_th_gyr_deg_s);
      q.rest_th_acc_m_s2 = get("rest_th_acc", q.rest_th_acc_m_s2);
    }
    problems = q.validate();
  } else if (name == "smoother") {
    SmootherParams& q = r.smoother;
    q.gyr_noise_deg_s_rhz = get("gyr_noise", q.gyr_noise_deg_s_rhz);
    q.acc_noise_m_s2_rhz = get("acc_noise", q.acc_noise_m_s2_rhz);
    q.vel_noise_m_s_rhz = get("vel_noise", q.vel_noise_m_s_rhz);
    q.rest_vel_noise_m_s = get("rest_vel_noise", q.rest_vel_noise_m_s);
    q.acc_disturbance_m_s2 = get("acc_disturbance", q.acc_disturbance_m_s2);
    q.bias_walk_deg_s_rs = get("bias_walk", q.bias_walk_deg_s_rs);
    q.bias_sigma_init_deg_s = get("bias_sigma_init", q.bias_sigma_init_deg_s);
    q.rest_gyr_noise_deg_s = get("rest_gyr_noise", q.rest_gyr_noise_deg_s);
    q.rest_min_t_s = get("rest_min_t", q.rest_min_t_s);
    q.rest_th_gyr_deg_s = get("rest_th_gyr", q.rest_th_gyr_deg_s);
    q.rest_th_acc_m_s2 = get("rest_th_acc", q.rest_th_acc_m_s2);
    problems = q.validate();
  }
  if (!problems.empty()) return fail("filter '" + name + "': invalid parameters: " + joinProblems(problems));
  return r;
}

template <class F>
class Wrapped final : public OrientationFilter {
 public:
  Wrapped(std::string name, F f) : m_name(std::move(name)), m_f(std::move(f)) {}
  void update(const Vec3& g, const Vec3& a, double dt) override { m_f.update(g, a, dt); }
  Quat q_ES() const override { return m_f.q_ES(); }
  FilterDiagnostics diagnostics() const override { return m_f.diagnostics(); }
  void reset(const Quat& q0) override { m_f.reset(q0); }
  std::string name() const override { return m_name; }

 private:
  std::string m_name;
  F m_f;
};

}  // namespace

const std::vector<FilterInfo>& listFilters() { return registry(); }

const FilterInfo* findFilter(const std::string& name) {
  for (const auto& f : registry())
    if (f.name == name) return &f;
  return nullptr;
}

Result<void> checkFilterParams(const std::string& name, const std::map<std::string, double>& params) {
  auto r = resolve(name, params);
  if (!r) return std::unexpected(r.error());
  return {};
}

Result<std::unique_ptr<OrientationFilter>> createFilter(const std::string& name,
                                                        const std::map<std::string, double>& params, double ts_s,
                                                        const Quat& q0_ES) {
  auto r = resolve(name, params);
  if (!r) return std::unexpected(r.error());
  if (!std::isfinite(ts_s) || !(ts_s > 0.0))
    return fail("filter '" + name + "': sample time must be > 0 s, got " + std::to_string(ts_s));
  std::unique_ptr<OrientationFilter> f;
  if (name == "gyro") f = std::make_unique<Wrapped<GyroIntegrator>>(name, GyroIntegrator({}, q0_ES));
  else if (name == "madgwick") f = std::make_unique<Wrapped<Madgwick>>(name, Madgwick(r->madgwick, q0_ES));
  else if (name == "mahony") f = std::make_unique<Wrapped<Mahony>>(name, Mahony(r->mahony, q0_ES));
  else if (name == "vqf" || name == "vqf_basic") f = std::make_unique<Wrapped<Vqf>>(name, Vqf(r->vqf, ts_s, q0_ES));
  else return fail("filter '" + name + "' works on whole recordings only (use runFilter)");
  return f;
}

Result<std::vector<Quat>> runFilter(const std::string& name, const std::map<std::string, double>& params,
                                    const BatchInput& in, const Quat& q0_ES, const ProgressFn& progress) {
  auto r = resolve(name, params);
  if (!r) return std::unexpected(r.error());
  const std::size_t n = in.gyr_rad_s.size();
  if (in.acc.size() != n) return fail("filter '" + name + "': gyr and acc have different lengths");
  if (n == 0) return std::vector<Quat>{};
  if (!in.dt_s.empty() && in.dt_s.size() != n)
    return fail("filter '" + name + "': " + std::to_string(in.dt_s.size()) + " sample times for " +
                std::to_string(n) + " samples");
  if (in.dt_s.empty() && !(in.dt_const_s > 0.0 && std::isfinite(in.dt_const_s)))
    return fail("filter '" + name + "': sample time must be > 0 s, got " + std::to_string(in.dt_const_s));
  std::vector<Quat> out;
  if (name == "gyro") out = gyroIntegratorBatch({}, in, q0_ES, progress);
  else if (name == "madgwick") out = madgwickBatch(r->madgwick, in, q0_ES, progress);
  else if (name == "mahony") out = mahonyBatch(r->mahony, in, q0_ES, progress);
  else if (name == "vqf" || name == "vqf_basic") out = vqfBatch(r->vqf, in, q0_ES, progress);
  else if (name == "smoother") out = smootherBatch(r->smoother, in, q0_ES, progress);
  else out = vqfOfflineBatch(r->vqf, in, q0_ES, progress);
  if (out.size() != n) return fail("filter '" + name + "': cancelled");
  return out;
}

Result<std::vector<Quat>> runFilter(const std::string& name, const std::map<std::string, double>& params,
                                    const Recording& rec, InitMode init, const ProgressFn& progress) {
  const std::string where = rec.source_path.empty() ? std::string("recording") : rec.source_path;
  if (!rec.units.isSi())
    return fail(where + ": filter '" + name + "' needs SI units (acc m/s^2, gyr rad/s), recording has acc '" +
                rec.units.acc + "', gyr '" + rec.units.gyr + "': apply a calibration or convert first");
  if (const std::string c = rec.checkConsistent(); !c.empty()) return fail(where + ": " + c);
  if (rec.n() == 0) return fail(where + ": recording has no samples");
  // Time stamps are the truth: uniform recordings step by 1 / rate (bit for bit what they gave
  // before), others by each sample's own step (core/sample_timing.hpp).
  const double rate = rec.rate_hz > 0.0 && std::isfinite(rec.rate_hz) ? rec.rate_hz : 1.0 / medianStep(rec.t_s);
  if (!(rate > 0.0) || !std::isfinite(rate)) {
    if (rec.n() < 2) return fail(where + ": sampling rate unknown and fewer than 2 samples");
    return fail(where + ": sampling rate unknown and t_s never increases");
  }
  const double dt_const = 1.0 / rate;
  const std::vector<double> dt = sampleSteps(rec, rate);
  const Quat q0 = initialOrientation(rec.acc_m_s2, rec.mag_uT, init);
  BatchInput in{rec.gyr_rad_s, rec.acc_m_s2, dt_const, dt};
  return runFilter(name, params, in, q0, progress);
}

}  // namespace gimballab::core::filters
