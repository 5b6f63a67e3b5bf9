#include "core/io/stream_statistics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace gimballab::core::io {

namespace {

std::string fixed(double v, int prec) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

/// "100", "102.4", "204.8": the shortest of up to 3 decimals.
std::string rateText(double hz) {
  std::string s = fixed(hz, 3);
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

}  // namespace

StreamStatistics::StreamStatistics(double nominal_rate_hz)
    : m_nominal_hz(std::isfinite(nominal_rate_hz) && nominal_rate_hz > 0.0 ? nominal_rate_hz : 0.0) {}

void StreamStatistics::reset() { *this = StreamStatistics(m_nominal_hz); }

void StreamStatistics::add(double t_s) {
  if (!std::isfinite(t_s)) return;
  ++m_samples;
  if (!m_last_s) {
    m_last_s = t_s;
    return;
  }
  const double dt = t_s - *m_last_s;
  m_last_s = t_s;
  if (dt < 0.0) {
    ++m_restarts;
    return;
  }
  // The gap limit: nominal interval when known, else the measured one (none yet: regular).
  const double ref = m_nominal_hz > 0.0 ? 1.0 / m_nominal_hz : (m_regular > 0 ? m_sum_s / static_cast<double>(m_regular) : 0.0);
  if (ref > 0.0 && dt > kGapIntervals * ref) {
    ++m_gapCount;
    m_longestGap_s = std::max(m_longestGap_s, dt);
    m_gaps_s.push_back(dt);
    return;
  }
  if (m_regular == 0) {
    m_min_s = m_max_s = dt;
  } else {
    m_min_s = std::min(m_min_s, dt);
    m_max_s = std::max(m_max_s, dt);
  }
  ++m_regular;
  m_sum_s += dt;
  m_sumSq_s2 += dt * dt;
}

void StreamStatistics::add(const Recording& chunk) {
  for (const double t : chunk.t_s) add(t);
}

void StreamStatistics::addCounterDrops(std::int64_t n) {
  if (n > 0) m_counterDrops += n;
}

double StreamStatistics::interval_s() const {
  if (m_regular > 0 && m_sum_s > 0.0) return m_sum_s / static_cast<double>(m_regular);
  return m_nominal_hz > 0.0 ? 1.0 / m_nominal_hz : 0.0;
}

double StreamStatistics::measuredRate_hz() const {
  return m_regular > 0 && m_sum_s > 0.0 ? static_cast<double>(m_regular) / m_sum_s : 0.0;
}

double StreamStatistics::jitter_s() const {
  if (m_regular < 2) return 0.0;
  const double n = static_cast<double>(m_regular);
  const double mean = m_sum_s / n;
  return std::sqrt(std::max(0.0, (m_sumSq_s2 - n * mean * mean) / (n - 1.0)));
}

double StreamStatistics::intervalSpread_s() const { return m_regular > 0 ? m_max_s - m_min_s : 0.0; }

std::int64_t StreamStatistics::droppedSamples() const {
  const double dt = interval_s();
  std::int64_t missing = 0;
  if (dt > 0.0)
    for (const double g : m_gaps_s) {
      const double k = std::round(g / dt) - 1.0;
      if (k > 0.0) missing += k < 1e12 ? static_cast<std::int64_t>(k) : std::int64_t{1000000000000};
    }
  return std::max(missing, m_counterDrops);
}

double StreamStatistics::rateDeviation() const {
  const double m = measuredRate_hz();
  return m > 0.0 && m_nominal_hz > 0.0 ? m / m_nominal_hz - 1.0 : 0.0;
}

std::optional<Warning> StreamStatistics::rateWarning(const std::string& where) const {
  const double dev = rateDeviation();
  if (!(std::abs(dev) > kRateTolerance)) return std::nullopt;
  return Warning{WarningKind::Timing,
                 (where.empty() ? std::string() : where + ": ") + "the device runs at " +
                     rateText(measuredRate_hz()) + " Hz by its time stamps, the profile says " +
                     rateText(m_nominal_hz) + " Hz (" + (dev > 0 ? "+" : "") + fixed(100.0 * dev, 2) +
                     " %); the time stamps are used, check the profile's rate_hz",
                 Where{where, std::nullopt, "rate_hz", {}}};
}

std::optional<Warning> StreamStatistics::dropWarning(const std::string& where) const {
  const std::int64_t n = droppedSamples();
  if (n <= 0) return std::nullopt;
  std::string msg = (where.empty() ? std::string() : where + ": ") + std::to_string(n) + " sample(s) dropped";
  if (m_gapCount > 0)
    msg += " (" + std::to_string(m_gapCount) + " time-stamp gap(s), longest " + fixed(m_longestGap_s, 3) + " s)";
  if (m_counterDrops > 0) msg += " (" + std::to_string(m_counterDrops) + " by the device's sample counter)";
  return Warning{WarningKind::SamplesLost, msg, Where{where, std::nullopt, "dropped_samples", {}}};
}

std::string StreamStatistics::summary() const {
  const double m = measuredRate_hz();
  std::string s = m > 0.0 ? fixed(m, 2) + " Hz measured" : std::string("rate not measured yet");
  if (m_nominal_hz > 0.0) {
    s += " (profile " + rateText(m_nominal_hz) + " Hz";
    if (m > 0.0) s += std::string(", ") + (rateDeviation() >= 0 ? "+" : "") + fixed(100.0 * rateDeviation(), 2) + " %";
    s += ")";
  }
  if (m_regular >= 2) s += ", jitter " + fixed(1000.0 * jitter_s(), 2) + " ms";
  s += ", " + std::to_string(droppedSamples()) + " dropped";
  return s;
}

StreamStatistics streamStatistics(const Recording& rec, double nominal_rate_hz) {
  StreamStatistics s(nominal_rate_hz);
  s.add(rec);
  return s;
}


}  // namespace gimballab::core::io
