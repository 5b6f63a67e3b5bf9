#include "core/io/device_lines.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/math/rotation.hpp"

namespace gimballab::core::io {

namespace {

using nlohmann::json;

/// One problem of a profile: the JSON key at fault and the message.
struct Problem {
  std::string field;
  std::string message;
};

std::vector<Problem> problemsOf(const DeviceProfile& p) {
  std::vector<Problem> out;
  if (p.acc_unit != "g" && p.acc_unit != "m/s^2")
    out.push_back({"acc.unit", "acc unit must be \"g\" or \"m/s^2\", not \"" + p.acc_unit + "\""});
  if (p.gyr_unit != "deg/s" && p.gyr_unit != "rad/s")
    out.push_back(
        {"gyr.unit", "gyr unit must be \"deg/s\" or \"rad/s\", not \"" + p.gyr_unit + "\""});
  if (!std::isfinite(p.acc_scale) || p.acc_scale <= 0.0)
    out.push_back({"acc.scale", "acc scale must be a positive number"});
  if (!std::isfinite(p.gyr_scale) || p.gyr_scale <= 0.0)
    out.push_back({"gyr.scale", "gyr scale must be a positive number"});
  if (std::isfinite(p.acc_scale) && !std::isfinite(p.accToSi()))
    out.push_back({"acc.scale", "acc scale is too large"});
  if (std::isfinite(p.gyr_scale) && !std::isfinite(p.gyrToSi()))
    out.push_back({"gyr.scale", "gyr scale is too large"});
  if (p.baud <= 0) out.push_back({"baud", "baud must be positive"});
  if (!std::isfinite(p.rate_hz) || p.rate_hz <= 0.0)
    out.push_back({"rate_hz", "rate_hz must be a positive number"});
  if (!std::isfinite(p.stall_s) || p.stall_s <= 0.0)
    out.push_back({"stall_s", "stall_s must be a positive number"});
  if (!std::isfinite(p.counter_modulo) || p.counter_modulo < 0.0 || p.counter_modulo != std::floor(p.counter_modulo))
    out.push_back({"counter.modulo", "counter modulo must be a non-negative integer (0: the counter never wraps)"});
  return out;
}

bool isSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\v' || c == '\f' || c == '\r';
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && isSpace(s.front())) s.remove_prefix(1);
  while (!s.empty() && isSpace(s.back())) s.remove_suffix(1);
  return s;
}

/// A whole field as a number (an optional leading '+' allowed, '.' as decimal separator
/// whatever the locale); nullopt if it is anything else.
std::optional<double> toNumber(std::string_view s) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
    if (!s.empty() && (s.front() == '-' || s.front() == '+')) return std::nullopt;
  }
  if (s.empty()) return std::nullopt;
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

std::string cut(std::string_view s) {
  return std::string(s.substr(0, DeviceLineDecoder::kMaxLine));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Profile

double DeviceProfile::accToSi() const {
  return acc_scale * (acc_unit == "g" ? math::kGravity_m_s2 : 1.0);
}

double DeviceProfile::gyrToSi() const {
  return gyr_scale * (gyr_unit == "deg/s" ? math::kRadPerDeg : 1.0);
}

std::vector<std::string> DeviceProfile::validate() const {
  std::vector<std::string> out;
  for (auto& p : problemsOf(*this)) out.push_back(std::move(p.message));
  return out;
}

Result<DeviceProfile> parseDeviceProfile(std::string_view text, std::string where) {
  auto bad = [&where](std::string field, const std::string& message) {
    return fail(ErrorKind::Format, where + ": " + message,
                Where{where, std::nullopt, std::move(field), {}});
  };
  json o;
  try {
    o = json::parse(text.begin(), text.end());
  } catch (const json::exception& e) {
    // parse_error for broken text, out_of_range for a number beyond double ("1e400").
    // e.what() reads "[json.exception.parse_error.101] parse error at line 1, ...": keep the
    // part after the library's tag.
    std::string what = e.what();
    if (const auto tag = what.find("] "); tag != std::string::npos) what.erase(0, tag + 2);
    return bad({}, "not valid JSON (" + what + ")");
  }
  if (!o.is_object()) return bad({}, "a device profile must be a JSON object");
  if (o.contains("format") &&
      (!o["format"].is_string() || o["format"].get<std::string>() != "gimballab-device"))
    return bad("format", "'format' must be \"gimballab-device\"");
  DeviceProfile p;
  if (!o.contains("name") || !o["name"].is_string() || o["name"].get<std::string>().empty())
    return bad("name", "missing field 'name' (a non-empty string)");
  p.name = o["name"].get<std::string>();

  // A number field of `obj` (key `ctx` + `key` in messages): the default when absent and not
  // required.
  auto number = [&](const json& obj, const char* key, const std::string& ctx, double dflt,
                    bool required) -> Result<double> {
    const std::string field = ctx + key;
    const auto it = obj.find(key);
    if (it == obj.end()) {
      if (required) return bad(field, "missing field '" + field + "'");
      return dflt;
    }
    if (!it->is_number()) return bad(field, "field '" + field + "' must be a number");
    return it->get<double>();
  };
  auto baud = number(o, "baud", "", 115200, false);
  if (!baud) return std::unexpected(baud.error());
  auto rate = number(o, "rate_hz", "", 0, true);
  if (!rate) return std::unexpected(rate.error());
  auto stall = number(o, "stall_s", "", 1.0, false);
  if (!stall) return std::unexpected(stall.error());
  if (*baud != std::floor(*baud) || *baud <= 0 || *baud > 1e8)
    return bad("baud", "field 'baud' must be a positive integer");
  p.baud = static_cast<std::int32_t>(*baud);
  p.rate_hz = *rate;
  p.stall_s = *stall;
  if (const auto c = o.find("counter"); c != o.end()) {
    if (c->is_boolean()) {
      p.counter = c->get<bool>();
    } else if (c->is_object()) {
      p.counter = true;
      auto modulo = number(*c, "modulo", "counter.", 0.0, false);
      if (!modulo) return std::unexpected(modulo.error());
      p.counter_modulo = *modulo;
    } else {
      return bad("counter", "field 'counter' must be true / false or an object {\"modulo\": N}");
    }
  }
  for (const std::string sensor : {"acc", "gyr"}) {
    const auto it = o.find(sensor);
    if (it == o.end() || !it->is_object())
      return bad(sensor, "missing object '" + sensor + "' {unit, scale}");
    const auto unit = it->find("unit");
    if (unit == it->end() || !unit->is_string())
      return bad(sensor + ".unit", "missing field '" + sensor + ".unit'");
    auto scale = number(*it, "scale", sensor + ".", 1.0, true);
    if (!scale) return std::unexpected(scale.error());
    (sensor == "acc" ? p.acc_unit : p.gyr_unit) = unit->get<std::string>();
    (sensor == "acc" ? p.acc_scale : p.gyr_scale) = *scale;
  }
  if (auto problems = problemsOf(p); !problems.empty())
    return bad(problems.front().field, problems.front().message);
  return p;
}

Result<DeviceProfile> loadDeviceProfile(const std::string& path) {
  auto cannot = [&path](const std::string& why) {
    return fail(ErrorKind::Io, path + ": cannot open device profile (" + why + ")",
                Where{path, {}, {}, {}});
  };
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return cannot("it is a directory");
  struct Closer {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  std::unique_ptr<std::FILE, Closer> f(std::fopen(path.c_str(), "rb"));
  if (!f) return cannot(std::strerror(errno));
  std::string text;
  char buf[4096];
  // A profile is a few hundred bytes; anything beyond 1 MiB is not one.
  while (text.size() <= (1u << 20)) {
    const std::size_t got = std::fread(buf, 1, sizeof buf, f.get());
    text.append(buf, got);
    if (got < sizeof buf) break;
  }
  if (std::ferror(f.get())) return cannot(std::strerror(errno));
  if (text.size() > (1u << 20))
    return fail(ErrorKind::Format, path + ": too large for a device profile (over 1 MiB)",
                Where{path, {}, {}, {}});
  return parseDeviceProfile(text, path);
}

// ---------------------------------------------------------------------------------------------
// Line decoder

DeviceLineDecoder::DeviceLineDecoder(DeviceProfile profile) : m_profile(std::move(profile)) {}

Recording DeviceLineDecoder::emptyChunk() const {
  Recording c;
  c.format = "device";
  c.rate_hz = m_profile.rate_hz;
  c.metadata["device"] = m_profile.name;
  return c;
}

Recording DeviceLineDecoder::feed(std::string_view bytes) {
  Recording out = emptyChunk();
  m_buffer.append(bytes);
  std::size_t from = 0;
  for (;;) {
    const std::size_t nl = m_buffer.find('\n', from);
    if (nl == std::string::npos) break;
    decodeLine(std::string_view(m_buffer).substr(from, nl - from), out);
    from = nl + 1;
  }
  m_buffer.erase(0, from);
  // A '\r' at the end may be the first half of "\r\n": it does not count yet.
  const std::size_t pending =
      m_buffer.size() - (!m_buffer.empty() && m_buffer.back() == '\r' ? 1 : 0);
  if (pending > kMaxLine) {
    // No line end in sight: count it once (however many pieces it comes in) and resynchronise
    // at the next line end, so that the counts do not depend on how the bytes were split.
    if (!m_skipToLineEnd) {
      ++m_lineNo;
      reject(m_buffer,
             "line longer than " + std::to_string(kMaxLine) + " characters without a line end");
    }
    m_buffer.clear();
    m_skipToLineEnd = true;
  }
  return out;
}

Recording DeviceLineDecoder::flushPartial() {
  Recording out = emptyChunk();
  if (!m_buffer.empty()) {
    const std::string rest = std::move(m_buffer);
    m_buffer.clear();
    decodeLine(rest, out);
  }
  m_skipToLineEnd = false;
  return out;
}

void DeviceLineDecoder::reject(std::string_view line, std::string reason) {
  ++m_malformedCount;
  m_malformed.push_back({m_lineNo, cut(line), std::move(reason)});
}

void DeviceLineDecoder::decodeLine(std::string_view line, Recording& out) {
  if (m_skipToLineEnd) {
    // The rest of an over-long line, already reported.
    m_skipToLineEnd = false;
    return;
  }
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  ++m_lineNo;
  // Checked before comments and blank lines: whether a line is too long must not depend on
  // whether it arrived in one piece (feed() cannot see its start when it is cut).
  if (line.size() > kMaxLine)
    return reject(line, "line longer than " + std::to_string(kMaxLine) + " characters");
  const std::string_view trimmed = trim(line);
  if (trimmed.empty() || trimmed.front() == '#') return;
  const std::size_t want = m_profile.counter ? 8 : 7;
  double v[8];
  std::size_t fields = 0;
  std::size_t from = 0;
  for (;;) {
    const std::size_t comma = trimmed.find(',', from);
    const std::string_view field = trimmed.substr(
        from, comma == std::string_view::npos ? std::string_view::npos : comma - from);
    if (fields < want) {
      const auto x = toNumber(field);
      // Counted first, reported after the field count is known (a wrong count wins).
      v[fields] = x && std::isfinite(*x) ? *x : std::nan("");
    }
    ++fields;
    if (comma == std::string_view::npos) break;
    from = comma + 1;
  }
  if (fields != want)
    return reject(line, m_profile.counter ? "expected 8 fields t_ms,ax,ay,az,gx,gy,gz,counter, got " + std::to_string(fields)
                                          : "expected 7 fields t_ms,ax,ay,az,gx,gy,gz, got " + std::to_string(fields));
  for (std::size_t i = 0; i < want; ++i)
    if (std::isnan(v[i]))
      return reject(line, "field " + std::to_string(i + 1) + " is not a finite number");
  // A number the profile's scale takes beyond double range (1e308 g) is no sample either.
  for (std::size_t i = 1; i <= 6; ++i)
    if (!std::isfinite(v[i] * (i <= 3 ? m_profile.accToSi() : m_profile.gyrToSi())))
      return reject(line, "field " + std::to_string(i + 1) + " is out of range (not finite in SI units)");
  if (m_profile.counter) {
    const double c = v[7];
    if (c < 0.0 || c != std::floor(c) || (m_profile.counter_modulo > 0.0 && c >= m_profile.counter_modulo))
      return reject(line, "field 8 (counter) must be an integer from 0" +
                              (m_profile.counter_modulo > 0.0 ? " below " + std::to_string(static_cast<long long>(m_profile.counter_modulo))
                                                              : std::string()));
    if (m_lastCounter) {
      double step = c - *m_lastCounter;
      if (step <= 0.0 && m_profile.counter_modulo > 0.0) step += m_profile.counter_modulo;  // wrapped
      // A counter that did not advance or went back without a wrap: a restart, no drops.
      if (step > 1.0 && step < 1e12) m_counterDrops += static_cast<std::int64_t>(step) - 1;
    }
    m_lastCounter = c;
  }

  const double t_ms = v[0];
  if (!m_firstMs) m_firstMs = t_ms;
  if (m_lastMs && t_ms < *m_lastMs) {
    // Device restart or counter wrap: continue the time axis one sample after the last one.
    ++m_restarts;
    m_firstMs = t_ms;
    m_offset_s = m_lastT_s + interval_s();
  } else if (m_lastMs) {
    const double dt_s = (t_ms - *m_lastMs) / 1000.0;
    if (dt_s > kGapIntervals / m_profile.rate_hz) {
      ++m_gaps_s[dt_s];
      ++m_gapCount;
    } else {
      m_regularSum_s += dt_s;
      ++m_regularCount;
    }
  }
  m_lastMs = t_ms;
  const double t_s = (t_ms - *m_firstMs) / 1000.0 + m_offset_s;
  m_lastT_s = t_s;
  const double a = m_profile.accToSi(), g = m_profile.gyrToSi();
  out.t_s.push_back(t_s);
  out.acc_m_s2.emplace_back(v[1] * a, v[2] * a, v[3] * a);
  out.gyr_rad_s.emplace_back(v[4] * g, v[5] * g, v[6] * g);
  ++m_samples;
}

std::vector<MalformedLine> DeviceLineDecoder::takeMalformed() {
  std::vector<MalformedLine> out;
  out.swap(m_malformed);
  return out;
}

double DeviceLineDecoder::interval_s() const {
  if (m_regularCount > 0 && m_regularSum_s > 0.0)
    return m_regularSum_s / static_cast<double>(m_regularCount);
  return 1.0 / m_profile.rate_hz;
}

double DeviceLineDecoder::measuredRate_hz() const {
  if (m_regularCount > 0 && m_regularSum_s > 0.0)
    return static_cast<double>(m_regularCount) / m_regularSum_s;
  // Only gaps so far (or a profile whose nominal rate is far above the device's): the mean
  // of every step.
  double sum = 0.0;
  std::int64_t n = 0;
  for (const auto& [gap_s, count] : m_gaps_s) {
    sum += gap_s * static_cast<double>(count);
    n += count;
  }
  return n > 0 && sum > 0.0 ? static_cast<double>(n) / sum : 0.0;
}

std::int64_t DeviceLineDecoder::droppedSamples() const {
  if (m_profile.counter) return m_counterDrops;
  // Saturates at kMany (time stamps jumping by years are a broken clock, not drops).
  constexpr std::int64_t kMany = std::int64_t{1} << 40;
  const double dt = interval_s();
  std::int64_t missing = 0;
  for (const auto& [gap_s, count] : m_gaps_s) {
    const double steps = gap_s / dt;
    const std::int64_t k = steps < static_cast<double>(kMany) ? std::llround(steps) - 1 : kMany;
    if (k > 0) missing += std::min(kMany, k * std::min(count, kMany / k));
    missing = std::min(missing, kMany);
  }
  return missing;
}

}  // namespace gimballab::core::io
