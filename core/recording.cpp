#include "core/recording.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <ostream>

namespace gimballab::core {

namespace {
template <class V>
bool badSize(const V& v, std::size_t n, bool optional) {
  return optional ? (!v.empty() && v.size() != n) : v.size() != n;
}
template <class V>
V sliceOf(const V& v, std::size_t b, std::size_t e) {
  if (v.empty()) return v;
  return V(v.begin() + static_cast<std::ptrdiff_t>(b), v.begin() + static_cast<std::ptrdiff_t>(e));
}

/// Appends the non-finite warnings of one three-axis track named `sensor` ("acc", ...).
void checkTrack(const Recording& rec, const std::vector<Eigen::Vector3d>& track, const char* sensor,
                std::vector<Warning>& out) {
  struct Count {
    std::size_t nan = 0, inf = 0, first = 0;
  };
  std::array<Count, 3> c{};
  for (std::size_t i = 0; i < track.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double v = track[i][k];
      if (std::isfinite(v)) continue;
      Count& ck = c[static_cast<std::size_t>(k)];
      if (ck.nan + ck.inf == 0) ck.first = i;
      ++(std::isnan(v) ? ck.nan : ck.inf);
    }
  const bool all_nan = !track.empty() && std::all_of(c.begin(), c.end(), [&](const Count& x) {
    return x.nan == track.size();
  });
  if (all_nan && rec.format == "nilspod") return;
  const std::string file = rec.source_path.empty() ? std::string("recording") : rec.source_path;
  for (int k = 0; k < 3; ++k) {
    const Count& ck = c[static_cast<std::size_t>(k)];
    const std::size_t bad = ck.nan + ck.inf;
    if (bad == 0) continue;
    const std::string channel = std::string(sensor) + "_" + "xyz"[k];
    std::string what;
    if (ck.nan > 0) what = std::to_string(ck.nan) + " NaN";
    if (ck.inf > 0) what += (what.empty() ? "" : ", ") + std::to_string(ck.inf) + " Inf";
    std::string msg = file + ": channel " + channel + " has " + std::to_string(bad) + " of " +
                      std::to_string(track.size()) + " samples not finite (" + what +
                      "), first at sample " + std::to_string(ck.first);
    out.push_back(
        Warning{WarningKind::NonFinite, std::move(msg), Where{file, ck.first, channel, {}}});
  }
}
}  // namespace

std::vector<Warning> nonFiniteSampleWarnings(const Recording& rec) {
  std::vector<Warning> out;
  checkTrack(rec, rec.acc_m_s2, "acc", out);
  checkTrack(rec, rec.gyr_rad_s, "gyr", out);
  checkTrack(rec, rec.mag_uT, "mag", out);
  return out;
}

std::vector<std::string> warningTexts(const Recording& rec) {
  std::vector<std::string> out;
  out.reserve(rec.warnings.size());
  for (const auto& w : rec.warnings) out.push_back(w.message);
  return out;
}

std::optional<WarningKind> warningKindFromString(std::string_view name) {
  for (auto k : {WarningKind::Other, WarningKind::Truncated, WarningKind::SamplesLost,
                 WarningKind::NonFinite, WarningKind::Timing, WarningKind::Units,
                 WarningKind::Metadata})
    if (toString(k) == name) return k;
  return std::nullopt;
}


std::string Recording::checkConsistent() const {
  const std::size_t count = n();
  if (badSize(acc_m_s2, count, false)) return "acc has " + std::to_string(acc_m_s2.size()) + " samples, time has " + std::to_string(count);
  if (badSize(gyr_rad_s, count, false)) return "gyr has " + std::to_string(gyr_rad_s.size()) + " samples, time has " + std::to_string(count);
  if (badSize(mag_uT, count, true)) return "mag track length differs from time";
  if (badSize(counter, count, true)) return "counter track length differs from time";
  if (badSize(true_q_ES, count, true)) return "ground-truth track length differs from time";
  if (badSize(ref_q_ES, count, true)) return "reference orientation track length differs from time";
  if (badSize(movement, count, true)) return "movement mask length differs from time";
  for (const auto& [name, values] : extra)
    if (values.size() != count) return "channel '" + name + "' length differs from time";
  return {};
}

Recording Recording::slice(std::size_t begin, std::size_t end) const {
  end = std::min(end, n());
  begin = std::min(begin, end);
  Recording r = *this;
  r.t_s = sliceOf(t_s, begin, end);
  r.acc_m_s2 = sliceOf(acc_m_s2, begin, end);
  r.gyr_rad_s = sliceOf(gyr_rad_s, begin, end);
  r.mag_uT = sliceOf(mag_uT, begin, end);
  r.counter = sliceOf(counter, begin, end);
  r.true_q_ES = sliceOf(true_q_ES, begin, end);
  r.ref_q_ES = sliceOf(ref_q_ES, begin, end);
  r.movement = sliceOf(movement, begin, end);
  for (auto& [name, values] : r.extra) values = sliceOf(extra.at(name), begin, end);
  r.sections.clear();
  for (const auto& s : sections) {
    const std::size_t a = std::max(s.start, begin), b = std::min(s.end, end);
    if (a < b) r.sections.push_back({s.label, a - begin, b - begin});
  }
  return r;
}

namespace {

/// Appends `add` to `all` when both tracks cover their recordings, else clears `all`.
template <class T>
void appendTrack(std::vector<T>& all, std::size_t n_before, const std::vector<T>& add, std::size_t n_add) {
  if (all.size() == n_before && add.size() == n_add && !(n_before > 0 && all.empty()))
    all.insert(all.end(), add.begin(), add.end());
  else
    all.clear();
}

}  // namespace

void Recording::append(const Recording& chunk) {
  if (t_s.empty()) {
    *this = chunk;
    return;
  }
  const std::size_t n0 = n(), n1 = chunk.n();
  t_s.insert(t_s.end(), chunk.t_s.begin(), chunk.t_s.end());
  acc_m_s2.insert(acc_m_s2.end(), chunk.acc_m_s2.begin(), chunk.acc_m_s2.end());
  gyr_rad_s.insert(gyr_rad_s.end(), chunk.gyr_rad_s.begin(), chunk.gyr_rad_s.end());
  appendTrack(true_q_ES, n0, chunk.true_q_ES, n1);
  appendTrack(counter, n0, chunk.counter, n1);
  appendTrack(mag_uT, n0, chunk.mag_uT, n1);
  appendTrack(ref_q_ES, n0, chunk.ref_q_ES, n1);
  appendTrack(movement, n0, chunk.movement, n1);
  for (auto it = extra.begin(); it != extra.end();) {
    const auto other = chunk.extra.find(it->first);
    if (other == chunk.extra.end() || it->second.size() != n0 || other->second.size() != n1) {
      it = extra.erase(it);
    } else {
      it->second.insert(it->second.end(), other->second.begin(), other->second.end());
      ++it;
    }
  }
}

double rateFromTimeStamps(const std::vector<double>& t_s, double gap_factor, double fallback) {
  std::vector<double> dt;
  dt.reserve(t_s.size());
  for (std::size_t i = 1; i < t_s.size(); ++i) {
    const double d = t_s[i] - t_s[i - 1];
    if (d > 0.0 && std::isfinite(d)) dt.push_back(d);
  }
  if (dt.empty()) return fallback;
  std::vector<double> sorted = dt;
  const auto mid = sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2);
  std::nth_element(sorted.begin(), mid, sorted.end());
  const double median = *mid;
  double sum = 0.0;
  std::size_t n = 0;
  for (const double d : dt)
    if (d <= gap_factor * median && d >= median / gap_factor) {
      sum += d;
      ++n;
    }
  return n > 0 && sum > 0.0 ? static_cast<double>(n) / sum : 1.0 / median;
}

}  // namespace gimballab::core
