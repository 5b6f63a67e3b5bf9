#include "core/io/recording_csv.hpp"

#include "core/sample_timing.hpp"
#include "core/json_text.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/io/file_util.hpp"
#include "core/math/rotation.hpp"

namespace gimballab::core::io {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------- writing

void appendNumber(std::string& out, double v) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void appendUint(std::string& out, std::uint32_t v) {
  char buf[16];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

bool isGyrRad(const std::string& u) { return u == "rad/s"; }

/// Unit written into the file for the recording's acc / gyr units.
std::string fileAccUnit(const SampleUnits& u) { return u.acc; }
std::string fileGyrUnit(const SampleUnits& u) { return isGyrRad(u.gyr) ? "deg/s" : u.gyr; }

// ---------------------------------------------------------------- reading helpers

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

std::string lower(std::string_view s) {
  std::string r(s);
  for (char& c : r) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return r;
}

/// Splits one line into fields (RFC 4180 quotes are removed; "" inside quotes stays doubled,
/// which only matters for text fields, unquoteName handles names).
void splitFields(std::string_view line, char delim, std::vector<std::string_view>& fields) {
  fields.clear();
  std::size_t i = 0;
  const std::size_t n = line.size();
  while (true) {
    if (i < n && line[i] == '"') {
      std::size_t j = i + 1;
      while (j < n) {
        if (line[j] == '"') {
          if (j + 1 < n && line[j + 1] == '"') {
            j += 2;
            continue;
          }
          break;
        }
        ++j;
      }
      fields.push_back(line.substr(i + 1, (j < n ? j : n) - i - 1));
      i = j + 1;
      // Skip to the delimiter after a closing quote.
      while (i < n && line[i] != delim) ++i;
    } else {
      const void* hit = i < n ? std::memchr(line.data() + i, delim, n - i) : nullptr;
      const std::size_t j =
          hit ? static_cast<std::size_t>(static_cast<const char*>(hit) - line.data()) : n;
      fields.push_back(line.substr(i, j - i));
      i = j;
    }
    if (i >= n) break;
    ++i;  // delimiter
    if (i == n) {
      fields.push_back(std::string_view{});
      break;
    }
  }
}

std::string unquoteName(std::string_view f) {
  std::string s(trim(f));
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '"' && i + 1 < s.size() && s[i + 1] == '"') ++i;
    out.push_back(s[i]);
  }
  // A UTF-8 byte-order mark on the first name.
  if (out.size() >= 3 && static_cast<unsigned char>(out[0]) == 0xEF &&
      static_cast<unsigned char>(out[1]) == 0xBB && static_cast<unsigned char>(out[2]) == 0xBF)
    out.erase(0, 3);
  return out;
}

/// Parses a number in the C locale. Returns an empty string on success, else the reason.
const char* parseDouble(std::string_view f, double& v) {
  f = trim(f);
  if (f.empty()) return "empty field";
  if (f.front() == '+') f.remove_prefix(1);
  const auto r = std::from_chars(f.data(), f.data() + f.size(), v);
  if (r.ec == std::errc::result_out_of_range) return "number out of range";
  if (r.ec != std::errc() || r.ptr != f.data() + f.size()) return "not a number";
  return nullptr;
}

const char* parseCounter(std::string_view f, std::uint32_t& v) {
  f = trim(f);
  if (f.empty()) return "empty field";
  std::uint64_t u = 0;
  const auto r = std::from_chars(f.data(), f.data() + f.size(), u);
  if (r.ec == std::errc() && r.ptr == f.data() + f.size()) {
    if (u > std::numeric_limits<std::uint32_t>::max()) return "counter out of range (uint32)";
    v = static_cast<std::uint32_t>(u);
    return nullptr;
  }
  double d = 0;
  if (parseDouble(f, d) == nullptr && d >= 0 && d <= 4294967295.0 && d == std::floor(d)) {
    v = static_cast<std::uint32_t>(d);
    return nullptr;
  }
  return "not a non-negative integer counter";
}

/// Canonical spelling of a declared unit ("" stays "").
std::string normaliseUnit(const std::string& u) {
  const std::string l = lower(trim(u));
  if (l.empty()) return {};
  if (l == "m/s^2" || l == "m/s2" || l == "m_s2" || l == "ms2" || l == "m/s/s") return "m/s^2";
  if (l == "g") return "g";
  if (l == "deg/s" || l == "dps" || l == "deg_s" || l == "°/s") return "deg/s";
  if (l == "rad/s" || l == "rad_s") return "rad/s";
  if (l == "a.u." || l == "au" || l == "a.u" || l == "raw" || l == "lsb") return "a.u.";
  return std::string(trim(u));
}

/// What one CSV column feeds.
enum class Target : std::uint8_t {
  kIgnore,
  kTime,
  kIndex,
  kAcc,
  kGyr,
  kMag,
  kCounter,
  kTrueQ,
  kRefQ,
  kExtra,
  kLabel
};
struct ColumnUse {
  Target target = Target::kIgnore;
  int component = 0;  ///< 0..2 for vectors, 0..3 (w,x,y,z) for quaternions, extra index
};

struct Plan {
  std::vector<ColumnUse> columns;
  std::vector<std::string> names;
  std::vector<std::string> extra_names;
  std::string acc_unit, gyr_unit;  ///< file units (normalised)
  bool has_time = false, has_index = false, has_counter = false, has_true_q = false,
       has_ref_q = false, has_mag = false, has_label = false;
  double time_scale_s = 1.0;
  bool time_relative = false;  ///< subtract the first time stamp (generic import)
  CsvDialect dialect = CsvDialect::kUnknown;
};

/// Header name of the first column read as `t` ("" when there is none), for a warning's field.
std::string columnOf(const Plan& p, Target t) {
  for (std::size_t c = 0; c < p.columns.size() && c < p.names.size(); ++c)
    if (p.columns[c].target == t) return p.names[c];
  return {};
}

int axisOf(char c) { return c == 'x' ? 0 : c == 'y' ? 1 : c == 'z' ? 2 : -1; }
int quatOf(char c) { return c == 'w' ? 0 : c == 'x' ? 1 : c == 'y' ? 2 : c == 'z' ? 3 : -1; }

bool hasName(const std::vector<std::string>& names, const std::string& n) {
  return std::find(names.begin(), names.end(), n) != names.end();
}

CsvDialect dialectOf(const std::vector<std::string>& names) {
  std::vector<std::string> l;
  for (const auto& n : names) l.push_back(lower(n));
  auto prefixed = [&](const std::string& p) {
    return std::any_of(l.begin(), l.end(), [&](const std::string& s) {
      return s.rfind(p, 0) == 0 && s.size() > p.size();
    });
  };
  if (!l.empty() && l[0] == "t_s" && prefixed("acc_x_") && prefixed("gyr_x_"))
    return CsvDialect::kRecording;
  if (hasName(l, "part") && hasName(l, "acc_x") && hasName(l, "gyr_x")) return CsvDialect::kImucal;
  if (hasName(l, "acc_x") && hasName(l, "gyr_x") && !l.empty() &&
      (l[0] == "t" || l[0] == "n_samples" || l[0].empty() || l[0] == "gyr_x"))
    return CsvDialect::kNilsPodLib;
  return CsvDialect::kUnknown;
}

std::string joinNames(const std::vector<std::string>& names, std::size_t max_n = 12) {
  std::string s;
  for (std::size_t i = 0; i < names.size() && i < max_n; ++i) s += (i ? "," : "") + names[i];
  if (names.size() > max_n) s += ",...";
  return s;
}

/// Column plan of the three built-in dialects.
Result<Plan> planForDialect(CsvDialect d, const std::vector<std::string>& names,
                            const CsvReadOptions& opt, const std::string& name) {
  Plan p;
  p.dialect = d;
  p.names = names;
  p.columns.resize(names.size());
  std::string acc_tok, gyr_tok;
  for (std::size_t c = 0; c < names.size(); ++c) {
    const std::string n = lower(names[c]);
    ColumnUse& u = p.columns[c];
    auto vec3 = [&](const char* prefix, Target t, std::string* tok) -> bool {
      const std::size_t pl = std::strlen(prefix);
      if (n.size() < pl + 1 || n.compare(0, pl, prefix) != 0) return false;
      const int ax = axisOf(n[pl]);
      if (ax < 0) return false;
      if (n.size() > pl + 1) {
        if (n[pl + 1] != '_' || tok == nullptr) return false;
        const std::string this_tok = n.substr(pl + 2);
        if (!tok->empty() && *tok != this_tok) return false;
        *tok = this_tok;
      }
      u = {t, ax};
      return true;
    };
    if (d == CsvDialect::kRecording) {
      if (n == "t_s") {
        u = {Target::kTime, 0};
        p.has_time = true;
        continue;
      }
      if (n == "counter") {
        u = {Target::kCounter, 0};
        p.has_counter = true;
        continue;
      }
      if (vec3("acc_", Target::kAcc, &acc_tok)) continue;
      if (vec3("gyr_", Target::kGyr, &gyr_tok)) continue;
      if (n.size() == 8 && n.rfind("true_q_", 0) == 0 && quatOf(n[7]) >= 0) {
        u = {Target::kTrueQ, quatOf(n[7])};
        p.has_true_q = true;
        continue;
      }
      if (n.size() == 7 && n.rfind("ref_q_", 0) == 0 && quatOf(n[6]) >= 0) {
        u = {Target::kRefQ, quatOf(n[6])};
        p.has_ref_q = true;
        continue;
      }
    } else {
      if (c == 0 && d == CsvDialect::kNilsPodLib && n == "t") {
        u = {Target::kTime, 0};
        p.has_time = true;
        continue;
      }
      if ((n == "n_samples" || n == "samples" || (c == 0 && n.empty()))) {
        u = {Target::kIndex, 0};
        p.has_index = true;
        continue;
      }
      if (n == "part" && d == CsvDialect::kImucal) {
        u = {Target::kLabel, 0};
        p.has_label = true;
        continue;
      }
      if (vec3("acc_", Target::kAcc, nullptr)) continue;
      if (vec3("gyr_", Target::kGyr, nullptr)) continue;
    }
    std::string mag_tok;
    if (vec3("mag_", Target::kMag, &mag_tok)) {
      p.has_mag = true;
      continue;
    }
    u = {Target::kExtra, static_cast<int>(p.extra_names.size())};
    p.extra_names.push_back(names[c]);
  }
  // Every axis present once.
  for (Target t : {Target::kAcc, Target::kGyr}) {
    int mask = 0;
    for (const auto& u : p.columns)
      if (u.target == t) mask |= 1 << u.component;
    if (mask != 7)
      return fail(name + ": header row lacks " + (t == Target::kAcc ? "acc" : "gyr") +
                  " x/y/z columns with one unit (columns: " + joinNames(names) + ")");
  }
  if (p.has_true_q || p.has_ref_q) {
    for (Target t : {Target::kTrueQ, Target::kRefQ}) {
      int mask = 0;
      for (const auto& u : p.columns)
        if (u.target == t) mask |= 1 << u.component;
      if (mask != 0 && mask != 15)
        return fail(name + ": incomplete quaternion columns (need w,x,y,z)");
    }
  }
  if (p.has_mag) {
    int mask = 0;
    for (const auto& u : p.columns)
      if (u.target == Target::kMag) mask |= 1 << u.component;
    if (mask != 7) {
      // Not a full magnetometer triple: keep the columns as plain channels.
      for (std::size_t c = 0; c < p.columns.size(); ++c)
        if (p.columns[c].target == Target::kMag) {
          p.columns[c] = {Target::kExtra, static_cast<int>(p.extra_names.size())};
          p.extra_names.push_back(names[c]);
        }
      p.has_mag = false;
    }
  }
  // Units: from the names (our dialect), the dialect's convention (NilsPodLib) or declared.
  const std::string dacc = normaliseUnit(opt.from_acc_unit),
                    dgyr = normaliseUnit(opt.from_gyr_unit);
  if (d == CsvDialect::kRecording) {
    p.acc_unit = normaliseUnit(unitFromToken(acc_tok));
    p.gyr_unit = normaliseUnit(unitFromToken(gyr_tok));
  } else if (d == CsvDialect::kNilsPodLib) {
    p.acc_unit = dacc.empty() ? "m/s^2" : dacc;
    p.gyr_unit = dgyr.empty() ? "deg/s" : dgyr;
  } else {
    if (dacc.empty() || dgyr.empty())
      return fail(ErrorKind::Units,
                  name + ": the acc_x/gyr_x columns of this imucal CSV carry no unit; declare the "
                         "units of acc and gyr (e.g. a.u. and a.u. for raw sensor numbers)",
                  {name, {}, "acc_x", {}});
    p.acc_unit = dacc;
    p.gyr_unit = dgyr;
  }
  return p;
}

/// Column index of a mapping reference (name or 1-based number).
Result<int> resolveColumn(const std::string& ref, const std::vector<std::string>& names,
                          bool has_header, const std::string& what, const std::string& name) {
  if (has_header) {
    for (std::size_t c = 0; c < names.size(); ++c)
      if (names[c] == ref) return static_cast<int>(c);
    for (std::size_t c = 0; c < names.size(); ++c)
      if (lower(names[c]) == lower(ref)) return static_cast<int>(c);
  }
  int idx = 0;
  const auto r = std::from_chars(ref.data(), ref.data() + ref.size(), idx);
  if (r.ec == std::errc() && r.ptr == ref.data() + ref.size() && idx >= 1 &&
      static_cast<std::size_t>(idx) <= names.size())
    return idx - 1;
  return fail(name + ": column mapping: " + what + " column '" + ref +
              "' not found (columns: " + joinNames(names) + ")");
}

Result<Plan> planForMapping(const CsvColumnMapping& m, const std::vector<std::string>& names,
                            const std::string& name) {
  Plan p;
  p.dialect = CsvDialect::kUnknown;
  p.names = names;
  p.columns.resize(names.size());
  auto assign = [&](const std::string& ref, Target t, int comp,
                    const std::string& what) -> Result<void> {
    auto c = resolveColumn(ref, names, m.has_header, what, name);
    if (!c) return std::unexpected(c.error());
    if (p.columns[*c].target != Target::kIgnore)
      return fail(name + ": column mapping uses column '" + names[*c] + "' twice");
    p.columns[*c] = {t, comp};
    return {};
  };
  if (!m.time.empty()) {
    if (auto r = assign(m.time, Target::kTime, 0, "time"); !r) return std::unexpected(r.error());
    p.has_time = true;
    p.time_scale_s = m.time_scale_s;
    p.time_relative = true;
  }
  static const char* kAxes[] = {"x", "y", "z"};
  static const char* kQ[] = {"w", "x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    if (auto r = assign(m.acc[i], Target::kAcc, i, std::string("acc_") + kAxes[i]); !r)
      return std::unexpected(r.error());
    if (auto r = assign(m.gyr[i], Target::kGyr, i, std::string("gyr_") + kAxes[i]); !r)
      return std::unexpected(r.error());
  }
  if (!m.quat.empty()) {
    for (int i = 0; i < 4; ++i)
      if (auto r = assign(m.quat[i], Target::kRefQ, i, std::string("q_") + kQ[i]); !r)
        return std::unexpected(r.error());
    p.has_ref_q = true;
  }
  p.acc_unit = normaliseUnit(m.acc_unit);
  p.gyr_unit = normaliseUnit(m.gyr_unit);
  return p;
}

/// 1/dt, snapped to a multiple of 0.001 Hz when within 1e-9 relative (204.79999999999998 -> 204.8).
double rateFromStep(double dt) {
  double r = 1.0 / dt;
  const double snapped = std::round(r * 1000.0) / 1000.0;
  if (std::abs(snapped - r) <= 1e-9 * r) r = snapped;
  return r;
}

struct Columns {
  std::vector<double> t, index;
  std::vector<Eigen::Vector3d> acc, gyr, mag;
  std::vector<std::uint32_t> counter;
  std::vector<Eigen::Quaterniond> true_q, ref_q;
  std::vector<std::vector<double>> extra;
  std::vector<int> label;  ///< index into labels
  std::vector<std::string> labels;
};

std::string colRef(const Plan& p, std::size_t c) {
  return "column " + std::to_string(c + 1) + " (" +
         (c < p.names.size() ? p.names[c] : std::string("?")) + ")";
}

/// Reads the data rows of `text` from `pos` (just after the header row) through the plan.
Result<void> readRows(std::string_view text, std::size_t pos, std::size_t line_no, char delim,
                      const Plan& p, const std::string& name, const ProgressFn& progress,
                      Columns& out) {
  const std::size_t ncols = p.columns.size();
  // Reserve from the mean length of the first data rows (the first alone may be much shorter:
  // "0,0,0,9.81,..." before the noise sets in), with 5 % to spare.
  {
    // pos is one past the end when the header row is the last line without a line break.
    const std::size_t rest = pos < text.size() ? text.size() - pos : 0;
    std::size_t e = pos, rows = 0;
    while (rest && rows < 64 && e < text.size()) {
      const std::size_t nl = text.find('\n', e);
      e = nl == std::string_view::npos ? text.size() : nl + 1;
      ++rows;
    }
    const std::size_t len = rows ? std::max<std::size_t>((e - pos) / rows, 8) : 8;
    const std::size_t est = rest / len + rest / len / 20 + 16;
    if (p.has_time) reserveLarge(out.t, est);
    if (p.has_index) reserveLarge(out.index, est);
    reserveLarge(out.acc, est);
    reserveLarge(out.gyr, est);
    if (p.has_mag) reserveLarge(out.mag, est);
    if (p.has_counter) reserveLarge(out.counter, est);
    if (p.has_true_q) reserveLarge(out.true_q, est);
    if (p.has_ref_q) reserveLarge(out.ref_q, est);
    if (p.has_label) out.label.reserve(est);
    out.extra.assign(p.extra_names.size(), {});
    for (auto& e2 : out.extra) reserveLarge(e2, est);
  }
  std::vector<std::string_view> fields;
  fields.reserve(ncols + 1);
  const std::size_t n = text.size();
  std::size_t next_report = pos + kProgressStepBytes;
  while (pos < n) {
    if (progress && pos >= next_report) {
      next_report = pos + kProgressStepBytes;
      if (!progress(static_cast<double>(pos) / static_cast<double>(n)))
        return fail(ErrorKind::Cancelled, std::string(kCancelledMessage));
    }
    const void* hit = std::memchr(text.data() + pos, '\n', n - pos);
    const std::size_t end =
        hit ? static_cast<std::size_t>(static_cast<const char*>(hit) - text.data()) : n;
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (trim(line).empty()) continue;
    splitFields(line, delim, fields);
    if (fields.size() != ncols)
      return fail(name + ":" + std::to_string(line_no) + ": " + std::to_string(fields.size()) +
                  " fields, the header row has " + std::to_string(ncols));
    Eigen::Vector3d a(kNaN, kNaN, kNaN), g(kNaN, kNaN, kNaN), m(kNaN, kNaN, kNaN);
    double tq[4] = {kNaN, kNaN, kNaN, kNaN}, rq[4] = {kNaN, kNaN, kNaN, kNaN};
    for (std::size_t c = 0; c < ncols; ++c) {
      const ColumnUse u = p.columns[c];
      if (u.target == Target::kIgnore) continue;
      if (u.target == Target::kLabel) {
        const std::string lab(trim(fields[c]));
        auto it = std::find(out.labels.begin(), out.labels.end(), lab);
        if (it == out.labels.end()) {
          out.labels.push_back(lab);
          it = out.labels.end() - 1;
        }
        out.label.push_back(static_cast<int>(it - out.labels.begin()));
        continue;
      }
      if (u.target == Target::kCounter) {
        std::uint32_t cv = 0;
        if (const char* why = parseCounter(fields[c], cv))
          return fail(name + ":" + std::to_string(line_no) + ": " + colRef(p, c) + ": '" +
                      std::string(trim(fields[c])).substr(0, 40) + "': " + why);
        out.counter.push_back(cv);
        continue;
      }
      double v = 0;
      if (const char* why = parseDouble(fields[c], v))
        return fail(name + ":" + std::to_string(line_no) + ": " + colRef(p, c) + ": '" +
                    std::string(trim(fields[c])).substr(0, 40) + "': " + why);
      switch (u.target) {
        case Target::kTime:
          out.t.push_back(v * p.time_scale_s);
          break;
        case Target::kIndex:
          out.index.push_back(v);
          break;
        case Target::kAcc:
          a[u.component] = v;
          break;
        case Target::kGyr:
          g[u.component] = v;
          break;
        case Target::kMag:
          m[u.component] = v;
          break;
        case Target::kTrueQ:
          tq[u.component] = v;
          break;
        case Target::kRefQ:
          rq[u.component] = v;
          break;
        case Target::kExtra:
          out.extra[static_cast<std::size_t>(u.component)].push_back(v);
          break;
        default:
          break;
      }
    }
    out.acc.push_back(a);
    out.gyr.push_back(g);
    if (p.has_mag) out.mag.push_back(m);
    if (p.has_true_q) out.true_q.emplace_back(tq[0], tq[1], tq[2], tq[3]);
    if (p.has_ref_q) out.ref_q.emplace_back(rq[0], rq[1], rq[2], rq[3]);
  }
  return {};
}

/// Applies units: g -> m/s^2, deg/s -> rad/s; raw units stay.
void applyUnits(Recording& r, const std::string& acc_unit, const std::string& gyr_unit) {
  r.units.acc = acc_unit;
  r.units.gyr = gyr_unit;
  if (acc_unit == "g") {
    for (auto& a : r.acc_m_s2) a *= math::kGravity_m_s2;
    r.units.acc = "m/s^2";
  }
  if (gyr_unit == "deg/s") {
    for (auto& g : r.gyr_rad_s) g /= math::kDegPerRad;
    r.units.gyr = "rad/s";
  }
}

/// A warning's kind and location for a sidecar's "warning_details".
nlohmann::ordered_json warningToJson(const Warning& w) {
  nlohmann::ordered_json j = {{"kind", std::string(toString(w.kind))},
                              {"message", w.message},
                              {"file", w.where.file}};
  j["line"] = w.where.line ? nlohmann::ordered_json(*w.where.line) : nlohmann::ordered_json(nullptr);
  j["field"] = w.where.field;
  if (!w.where.step.empty()) j["step"] = w.where.step;
  return j;
}

/// The warning `message` with the kind and location of a "warning_details" entry (each part
/// that is missing or malformed stays empty, an unknown kind is Other).
Warning warningFromJson(const nlohmann::json& j, std::string message) {
  Warning w{WarningKind::Other, std::move(message), {}};
  if (!j.is_object()) return w;
  auto text = [&](const char* key) {
    const auto it = j.find(key);
    return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
  };
  w.kind = warningKindFromString(text("kind")).value_or(WarningKind::Other);
  w.where.file = text("file");
  w.where.field = text("field");
  w.where.step = text("step");
  if (const auto it = j.find("line"); it != j.end() && it->is_number_unsigned())
    w.where.line = it->get<std::size_t>();
  return w;
}

/// A sample index of a sidecar's section list, or nullopt.
std::optional<std::size_t> sidecarIndex(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number_unsigned()) return std::nullopt;
  return it->get<std::size_t>();
}

/// The sidecar's absolute time of the first sample, start time and annotated sections
/// ("first_sample_unix_s", "start_time_utc", "sections": [{label, start, end}]). Sidecars
/// written before these keys existed kept them as metadata text ("first_sample_unix_s",
/// "start_time_utc", "imucal_sections" {label: {start, end}}); those are read here as well.
void readSidecarTimesAndSections(const nlohmann::json& j, const std::string& side, Recording& rec) {
  if (auto it = j.find("first_sample_unix_s"); it != j.end() && it->is_number()) {
    rec.first_sample_unix_s = it->get<double>();
  } else if (auto m = rec.metadata.find("first_sample_unix_s"); m != rec.metadata.end()) {
    double v = 0.0;
    const std::string& t = m->second;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec == std::errc() && std::isfinite(v)) rec.first_sample_unix_s = v;
    rec.metadata.erase(m);
  }
  if (auto it = j.find("start_time_utc"); it != j.end() && it->is_string())
    rec.start_time_utc = it->get<std::string>();
  else if (auto m = rec.metadata.find("start_time_utc"); m != rec.metadata.end())
    rec.start_time_utc = m->second;

  nlohmann::json list = nlohmann::json::array();
  if (auto it = j.find("sections"); it != j.end() && it->is_array()) {
    list = *it;
  } else if (auto m = rec.metadata.find("imucal_sections"); m != rec.metadata.end()) {
    // {label: {start, end}} in file order.
    const auto old = nlohmann::ordered_json::parse(m->second, nullptr, false);
    if (old.is_object())
      for (const auto& [label, v] : old.items()) {
        nlohmann::json e = {{"label", label}};
        for (const char* key : {"start", "end"})
          if (v.is_object() && v.contains(key) && v.at(key).is_number_unsigned())
            e[key] = v.at(key).get<std::size_t>();
        list.push_back(std::move(e));
      }
    rec.metadata.erase(m);
  }
  for (std::size_t i = 0; i < list.size(); ++i) {
    const auto& s = list[i];
    const auto label = s.find("label");
    const auto start = sidecarIndex(s, "start");
    const auto end = sidecarIndex(s, "end");
    if (label == s.end() || !label->is_string() || !start || !end || *end <= *start ||
        *end > rec.n()) {
      rec.warnings.push_back({WarningKind::Metadata,
                              side + ": section " + std::to_string(i + 1) +
                                  " is not {label, start, end} with start < end <= " +
                                  std::to_string(rec.n()) + "; ignored",
                              {side, std::nullopt, "sections"}});
      continue;
    }
    rec.sections.push_back({label->get<std::string>(), *start, *end});
  }
}

void applySidecar(Recording& rec, const std::string& path) {
  const std::string side = path + ".json";
  if (!fileExists(side)) return;
  auto text = readFileText(side);
  if (!text) {
    rec.warnings.push_back({WarningKind::Metadata, text.error().message, {side}});
    return;
  }
  const nlohmann::json j = nlohmann::json::parse(*text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    rec.warnings.push_back(
        {WarningKind::Metadata, side + ": not valid JSON; metadata sidecar ignored", {side}});
    return;
  }
  if (auto it = j.find("rate_hz"); it != j.end() && it->is_number() && it->get<double>() > 0)
    rec.rate_hz = it->get<double>();
  if (auto it = j.find("sensor_id"); it != j.end() && it->is_string())
    rec.sensor_id = it->get<std::string>();
  if (auto it = j.find("metadata"); it != j.end() && it->is_object())
    for (const auto& [k, v] : it->items())
      rec.metadata[k] = v.is_string() ? v.get<std::string>() : jsonText(v);
  readSidecarTimesAndSections(j, side, rec);
  if (auto it = j.find("source"); it != j.end() && it->is_string())
    rec.metadata["source"] = it->get<std::string>();
  if (auto it = j.find("source_format"); it != j.end() && it->is_string())
    rec.metadata["source_format"] = it->get<std::string>();
  if (auto it = j.find("warnings"); it != j.end() && it->is_array()) {
    // "warning_details" (kind and location of each warning) when it matches "warnings".
    const auto details = j.find("warning_details");
    const bool detailed = details != j.end() && details->is_array() && details->size() == it->size();
    for (std::size_t i = 0; i < it->size(); ++i) {
      const auto& w = (*it)[i];
      if (!w.is_string()) continue;
      Warning out{WarningKind::Other, w.get<std::string>(), {}};
      if (detailed) out = warningFromJson((*details)[i], out.message);
      rec.warnings.push_back(std::move(out));
    }
  }
}

}  // namespace

// ---------------------------------------------------------------- public

std::string unitToken(const std::string& unit) {
  if (unit == "a.u.") return "au";
  if (unit == "m/s^2") return "m_s2";
  if (unit == "deg/s") return "deg_s";
  if (unit == "rad/s") return "rad_s";
  std::string t;
  for (char c : unit) t.push_back(std::isalnum(static_cast<unsigned char>(c)) ? c : '_');
  return t.empty() ? "unknown" : t;
}

std::string unitFromToken(const std::string& token) {
  if (token == "au") return "a.u.";
  if (token == "m_s2") return "m/s^2";
  if (token == "deg_s") return "deg/s";
  if (token == "rad_s") return "rad/s";
  return token;
}

std::vector<std::string> CsvColumnMapping::validate() const {
  std::vector<std::string> p;
  if (acc.size() != 3)
    p.push_back("acc needs 3 columns (x, y, z), has " + std::to_string(acc.size()));
  if (gyr.size() != 3)
    p.push_back("gyr needs 3 columns (x, y, z), has " + std::to_string(gyr.size()));
  if (!quat.empty() && quat.size() != 4) p.push_back("quat needs 4 columns (w, x, y, z) or none");
  if (skip_rows < 0) p.push_back("skip_rows must be >= 0");
  if (delimiter == '"' || delimiter == '\n' || delimiter == '\r')
    p.push_back("delimiter cannot be a quote or line break");
  if (!(time_scale_s > 0) || !std::isfinite(time_scale_s)) p.push_back("time_scale_s must be > 0");
  if (!(rate_hz >= 0) || !std::isfinite(rate_hz)) p.push_back("rate_hz must be >= 0");
  if (time.empty() && rate_hz <= 0) p.push_back("no time column: rate_hz is needed");
  if (normaliseUnit(acc_unit).empty()) p.push_back("acc_unit is empty");
  if (normaliseUnit(gyr_unit).empty()) p.push_back("gyr_unit is empty");
  return p;
}

CsvDialect detectCsvDialect(std::string_view header_line) {
  const std::size_t e = header_line.find('\n');
  if (e != std::string_view::npos) header_line = header_line.substr(0, e);
  if (!header_line.empty() && header_line.back() == '\r') header_line.remove_suffix(1);
  std::vector<std::string_view> f;
  splitFields(header_line, ',', f);
  std::vector<std::string> names;
  for (auto s : f) names.push_back(unquoteName(s));
  return dialectOf(names);
}

std::string formatRecordingCsv(const Recording& rec, const CsvWriteOptions& options) {
  const bool counter = options.counter && !rec.counter.empty() && rec.counter.size() == rec.n();
  const bool truth = options.truth && !rec.true_q_ES.empty() && rec.true_q_ES.size() == rec.n();
  const std::string at = unitToken(fileAccUnit(rec.units)), gt = unitToken(fileGyrUnit(rec.units));
  const bool gyr_to_deg = isGyrRad(rec.units.gyr);
  std::string out;
  out.reserve(rec.n() * (truth ? 260 : 150) + 256);
  out += "t_s";
  for (const char* ax : {"x", "y", "z"}) out += std::string(",acc_") + ax + "_" + at;
  for (const char* ax : {"x", "y", "z"}) out += std::string(",gyr_") + ax + "_" + gt;
  if (counter) out += ",counter";
  if (truth) out += ",true_q_w,true_q_x,true_q_y,true_q_z";
  const auto present = [&](const auto& track) {
    return options.all_channels && !track.empty() && track.size() == rec.n();
  };
  const bool mag = present(rec.mag_uT), ref = present(rec.ref_q_ES),
             movement = present(rec.movement);
  std::vector<const std::vector<double>*> extras;
  if (mag) {
    const auto it = rec.metadata.find("mag_unit");
    const bool raw = it != rec.metadata.end() && it->second.rfind("a.u.", 0) == 0;
    for (const char* ax : {"x", "y", "z"}) out += std::string(",mag_") + ax + (raw ? "_au" : "_uT");
  }
  if (ref) out += ",ref_q_w,ref_q_x,ref_q_y,ref_q_z";
  if (movement) out += ",movement";
  for (const auto& [name, values] : rec.extra) {
    if (!present(values)) continue;
    out += ',' + name;
    extras.push_back(&values);
  }
  out += '\n';
  const std::size_t n = std::min({rec.t_s.size(), rec.acc_m_s2.size(), rec.gyr_rad_s.size()});
  for (std::size_t i = 0; i < n; ++i) {
    appendNumber(out, rec.t_s[i]);
    for (int k = 0; k < 3; ++k) {
      out += ',';
      appendNumber(out, rec.acc_m_s2[i][k]);
    }
    for (int k = 0; k < 3; ++k) {
      out += ',';
      appendNumber(out, gyr_to_deg ? rec.gyr_rad_s[i][k] * math::kDegPerRad : rec.gyr_rad_s[i][k]);
    }
    if (counter) {
      out += ',';
      appendUint(out, rec.counter[i]);
    }
    if (truth) {
      const auto& q = rec.true_q_ES[i];
      for (double v : {q.w(), q.x(), q.y(), q.z()}) {
        out += ',';
        appendNumber(out, v);
      }
    }
    if (mag)
      for (int k = 0; k < 3; ++k) {
        out += ',';
        appendNumber(out, rec.mag_uT[i][k]);
      }
    if (ref) {
      const auto& q = rec.ref_q_ES[i];
      for (double v : {q.w(), q.x(), q.y(), q.z()}) {
        out += ',';
        appendNumber(out, v);
      }
    }
    if (movement) out += rec.movement[i] ? ",1" : ",0";
    for (const auto* values : extras) {
      out += ',';
      appendNumber(out, (*values)[i]);
    }
    out += '\n';
  }
  return out;
}

Result<void> writeRecordingCsv(const Recording& rec, const std::string& path,
                               const CsvWriteOptions& options) {
  if (const std::string bad = rec.checkConsistent(); !bad.empty())
    return fail(path + ": cannot write an inconsistent recording: " + bad);
  if (auto r = writeFileText(path, formatRecordingCsv(rec, options)); !r) return r;
  if (!options.sidecar) return {};
  nlohmann::ordered_json j;
  j["rate_hz"] = rec.rate_hz;
  j["n_samples"] = rec.n();
  j["units"] = {{"acc", fileAccUnit(rec.units)}, {"gyr", fileGyrUnit(rec.units)}};
  j["sensor_id"] = rec.sensor_id;
  j["source"] = rec.source_path;
  j["source_format"] = rec.format;
  nlohmann::ordered_json meta = nlohmann::ordered_json::object();
  for (const auto& [k, v] : rec.metadata) meta[k] = v;
  j["metadata"] = meta;
  if (rec.first_sample_unix_s) j["first_sample_unix_s"] = *rec.first_sample_unix_s;
  if (!rec.start_time_utc.empty()) j["start_time_utc"] = rec.start_time_utc;
  if (!rec.sections.empty()) {
    nlohmann::ordered_json sections = nlohmann::ordered_json::array();
    for (const auto& s : rec.sections)
      sections.push_back({{"label", s.label}, {"start", s.start}, {"end", s.end}});
    j["sections"] = sections;
  }
  j["warnings"] = warningTexts(rec);
  nlohmann::ordered_json details = nlohmann::ordered_json::array();
  for (const auto& w : rec.warnings) details.push_back(warningToJson(w));
  j["warning_details"] = details;
  return writeFileText(path + ".json", jsonText(j, 2) + "\n");
}

namespace {
Result<Recording> readBufferUntyped(std::string_view text, const CsvReadOptions& opt, const std::string& name) {
  const char delim = opt.mapping ? opt.mapping->delimiter : ',';
  if (opt.mapping) {
    const auto problems = opt.mapping->validate();
    if (!problems.empty()) return fail(name + ": column mapping: " + problems.front());
  }
  std::size_t pos = 0, line_no = 0;
  auto nextLine = [&](std::string_view& line) -> bool {
    if (pos >= text.size()) return false;
    const std::size_t e = text.find('\n', pos);
    const std::size_t end = e == std::string_view::npos ? text.size() : e;
    line = text.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = end + 1;
    ++line_no;
    return true;
  };
  std::string_view header;
  const int skip = opt.mapping ? opt.mapping->skip_rows : 0;
  for (int i = 0; i < skip; ++i)
    if (!nextLine(header))
      return fail(name + ": file ends within the " + std::to_string(skip) + " rows to skip");
  // The header row (first non-empty line), or for a headerless mapping the first data line.
  std::size_t header_pos = pos;
  do {
    header_pos = pos;
    if (!nextLine(header)) return fail(name + ": empty file (no header row)");
  } while (trim(header).empty());
  std::vector<std::string_view> f;
  splitFields(header, delim, f);
  std::vector<std::string> names;
  for (auto s : f) names.push_back(unquoteName(s));
  Result<Plan> plan = fail("");
  if (opt.mapping) {
    if (!opt.mapping->has_header) {
      for (std::size_t c = 0; c < names.size(); ++c) names[c] = std::to_string(c + 1);
      pos = header_pos;
      --line_no;
    }
    plan = planForMapping(*opt.mapping, names, name);
  } else {
    const CsvDialect d = dialectOf(names);
    if (d == CsvDialect::kUnknown)
      return fail(
          name + ":" + std::to_string(line_no) + ": not a recording CSV: header row '" +
          std::string(header.substr(0, 120)) +
          "' has none of the known column sets (t_s,acc_x_m_s2,..; NilsPodLib t,gyr_x,..,acc_x; "
          "imucal part,samples,acc_x,..); use a column mapping for other layouts");
    plan = planForDialect(d, names, opt, name);
  }
  if (!plan) return std::unexpected(plan.error());
  Columns cols;
  if (opt.progress && !opt.progress(0.0)) return fail(ErrorKind::Cancelled, std::string(kCancelledMessage));
  if (auto r = readRows(text, pos, line_no, delim, *plan, name, opt.progress, cols); !r)
    return std::unexpected(r.error());

  if (cols.acc.empty())
    return fail(name + ":" + std::to_string(line_no) + ": no data rows after the header row");
  Recording rec;
  rec.format = "csv";
  rec.source_path = name;
  const std::size_t n = cols.acc.size();
  rec.acc_m_s2 = std::move(cols.acc);
  rec.gyr_rad_s = std::move(cols.gyr);
  rec.mag_uT = std::move(cols.mag);
  rec.counter = std::move(cols.counter);
  rec.true_q_ES = std::move(cols.true_q);
  rec.ref_q_ES = std::move(cols.ref_q);
  for (std::size_t e = 0; e < plan->extra_names.size(); ++e)
    rec.extra[plan->extra_names[e]] = std::move(cols.extra[e]);
  // A recording CSV's "movement" column (written with all_channels) is the BROAD mask when it
  // holds only 0 and 1; otherwise it stays an extra channel.
  if (auto it = rec.extra.find("movement");
      plan->dialect == CsvDialect::kRecording && it != rec.extra.end() &&
      std::all_of(it->second.begin(), it->second.end(), [](double v) { return v == 0 || v == 1; })) {
    rec.movement.reserve(it->second.size());
    for (double v : it->second) rec.movement.push_back(v == 1 ? 1 : 0);
    rec.extra.erase(it);
  }
  static const char* kDialectNames[] = {"mapped", "recording", "nilspodlib", "imucal"};
  rec.metadata["csv_dialect"] = kDialectNames[static_cast<int>(plan->dialect)];

  // imucal: rows are grouped by section; order them by the original sample index.
  if (plan->dialect == CsvDialect::kImucal && plan->has_index && n > 0) {
    std::vector<std::size_t> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return cols.index[a] < cols.index[b]; });
    auto permute = [&](auto& v) {
      if (v.size() != n) return;
      auto copy = v;
      for (std::size_t i = 0; i < n; ++i) v[i] = copy[order[i]];
    };
    permute(rec.acc_m_s2);
    permute(rec.gyr_rad_s);
    permute(rec.mag_uT);
    permute(cols.index);
    permute(cols.label);
    for (auto& [k, v] : rec.extra) permute(v);
    for (std::size_t i = 1; i < n; ++i) {
      if (cols.index[i] == cols.index[i - 1]) {
        rec.warnings.push_back({WarningKind::Timing,
                                name + ": sample index " +
                                    std::to_string(static_cast<long long>(cols.index[i])) +
                                    " appears twice",
                                {name, i, columnOf(*plan, Target::kIndex)}});
        break;
      }
    }
  }
  if (plan->dialect == CsvDialect::kImucal && plan->has_label) {
    std::vector<std::size_t> first(cols.labels.size(), n), last(cols.labels.size(), 0),
        count(cols.labels.size(), 0);
    for (std::size_t i = 0; i < cols.label.size(); ++i) {
      const auto l = static_cast<std::size_t>(cols.label[i]);
      first[l] = std::min(first[l], i);
      last[l] = std::max(last[l], i);
      ++count[l];
    }
    std::vector<std::size_t> lab_order(cols.labels.size());
    for (std::size_t i = 0; i < lab_order.size(); ++i) lab_order[i] = i;
    std::sort(lab_order.begin(), lab_order.end(),
              [&](std::size_t a, std::size_t b) { return first[a] < first[b]; });
    for (std::size_t l : lab_order) {
      rec.sections.push_back({cols.labels[l], first[l], last[l] + 1});
      if (count[l] != last[l] + 1 - first[l])
        rec.warnings.push_back({WarningKind::Metadata,
                                name + ": section '" + cols.labels[l] + "' is not contiguous (" +
                                    std::to_string(count[l]) + " rows spread over samples " +
                                    std::to_string(first[l]) + ".." + std::to_string(last[l]) +
                                    ")",
                                {name, first[l], columnOf(*plan, Target::kLabel), cols.labels[l]}});
    }
  }

  // Time and rate.
  if (plan->has_time) {
    rec.t_s = std::move(cols.t);
    if (plan->time_relative && !rec.t_s.empty()) {
      const double t0 = rec.t_s.front();
      for (double& t : rec.t_s) t -= t0;
    }
    for (std::size_t i = 1; i < rec.t_s.size(); ++i)
      if (!(rec.t_s[i] > rec.t_s[i - 1])) {
        rec.warnings.push_back({WarningKind::Timing,
                                name + ": time does not increase at data row " +
                                    std::to_string(i + 1) + " (" + std::to_string(rec.t_s[i - 1]) +
                                    " s -> " + std::to_string(rec.t_s[i]) + " s)",
                                {name, i, columnOf(*plan, Target::kTime)}});
        break;
      }
    const double dt = medianStep(rec.t_s);
    const double declared =
        opt.mapping && opt.mapping->rate_hz > 0 ? opt.mapping->rate_hz : opt.rate_hz;
    if (dt > 0) {
      rec.rate_hz = rateFromStep(dt);
      if (declared > 0 && std::abs(declared - rec.rate_hz) > 0.01 * declared)
        rec.warnings.push_back({WarningKind::Timing,
                                name + ": declared rate " + std::to_string(declared) +
                                    " Hz differs from the time column (" +
                                    std::to_string(rec.rate_hz) + " Hz); the time column is used",
                                {name, std::nullopt, columnOf(*plan, Target::kTime)}});
    } else if (declared > 0) {
      rec.rate_hz = declared;
    } else if (n > 1) {
      return fail(ErrorKind::Rate,
                  name + ": the time column does not increase; cannot determine the sampling "
                         "rate: declare it",
                  {name, {}, "t", {}});
    }
  } else {
    const double rate =
        opt.mapping && opt.mapping->rate_hz > 0 ? opt.mapping->rate_hz : opt.rate_hz;
    if (!(rate > 0))
      return fail(ErrorKind::Rate,
                  name + ": no time column (" +
                      (plan->has_index ? "only a sample index" : "no t column") +
                      "); the sampling rate must be declared",
                  {name, {}, "t", {}});
    rec.rate_hz = rate;
    rec.t_s.resize(n);
    if (plan->has_index && cols.index.size() == n && n > 0) {
      const double i0 = *std::min_element(cols.index.begin(), cols.index.end());
      for (std::size_t i = 0; i < n; ++i) rec.t_s[i] = (cols.index[i] - i0) / rate;
    } else {
      for (std::size_t i = 0; i < n; ++i) rec.t_s[i] = static_cast<double>(i) / rate;
    }
  }
  applyUnits(rec, plan->acc_unit, plan->gyr_unit);
  if (const std::string bad = rec.checkConsistent(); !bad.empty()) return fail(name + ": " + bad);
  if (opt.progress && !opt.progress(1.0)) return fail(ErrorKind::Cancelled, std::string(kCancelledMessage));
  return rec;
}
}  // namespace

// Errors carry their kind (Units, Rate, Cancelled; what else is wrong with the content is
// Format) and name the file, as loadRecording's do.
Result<Recording> readRecordingCsvBuffer(std::string_view text, const CsvReadOptions& opt,
                                         const std::string& name) {
  auto rec = readBufferUntyped(text, opt, name);
  if (!rec) return std::unexpected(contentErrorOf(rec.error(), name));
  return rec;
}

namespace {
/// A whole file in one block: allocated once at the file's size (no zero fill, no regrowth
/// while reading, huge pages where the system has them) and read in large blocks straight
/// into it. An hour of samples is 100+ MB: growing a string chunk by chunk copied and cleared
/// it several times over, which cost more than parsing it.
struct FileBlock {
  std::unique_ptr<char[]> data;
  std::size_t size = 0;
  std::string_view view() const { return {data.get(), size}; }
};

Result<FileBlock> readWholeFile(const std::string& path) {
  auto size = fileSize(path);  // names a missing file or a folder
  if (!size) return std::unexpected(size.error());
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) return fail(ErrorKind::Io, path + ": cannot open (" + std::strerror(errno) + ")",
                      Where(path));
  std::setvbuf(f.get(), nullptr, _IONBF, 0);
  // One byte more than the size: reading it tells whether the file grew meanwhile.
  std::size_t cap = static_cast<std::size_t>(*size) + 1;
  FileBlock b;
  b.data.reset(new char[cap]);
  adviseHugePages(b.data.get(), cap);
  constexpr std::size_t kBlock = std::size_t{8} << 20;
  for (;;) {
    if (b.size == cap) {
      // The file grew while it was read: read on to its end.
      const std::size_t bigger = cap + cap / 2 + kBlock;
      std::unique_ptr<char[]> d(new char[bigger]);
      std::memcpy(d.get(), b.data.get(), b.size);
      b.data = std::move(d);
      cap = bigger;
    }
    const std::size_t want = std::min(kBlock, cap - b.size);
    const std::size_t got = std::fread(b.data.get() + b.size, 1, want, f.get());
    b.size += got;
    if (got < want) {
      if (std::ferror(f.get()))
        return fail(ErrorKind::Io, path + ": read error (" + std::strerror(errno) + ")",
                    Where(path));
      break;
    }
  }
  return b;
}
}  // namespace

Result<Recording> readRecordingCsv(const std::string& path, const CsvReadOptions& options) {
  // The text is freed once parsed, before the sidecar is read.
  auto rec = [&]() -> Result<Recording> {
    auto text = readWholeFile(path);
    if (!text) return std::unexpected(text.error());
    return readRecordingCsvBuffer(text->view(), options, path);
  }();
  if (!rec) return rec;
  if (rec->metadata["csv_dialect"] == "recording") {
    const double rate_from_t = rec->rate_hz;
    applySidecar(*rec, path);
    // The sidecar carries the source's metadata; this file is a recording CSV.
    if (const std::string src = rec->metadata["csv_dialect"]; src != "recording") {
      rec->metadata["source_csv_dialect"] = src;
      rec->metadata["csv_dialect"] = "recording";
    }
    if (rate_from_t > 0 && std::abs(rate_from_t - rec->rate_hz) > 0.01 * rate_from_t)
      rec->warnings.push_back({WarningKind::Timing,
                               path + ": sidecar rate " + std::to_string(rec->rate_hz) +
                                   " Hz differs from the time column (" +
                                   std::to_string(rate_from_t) + " Hz)",
                               {path + ".json", std::nullopt, "rate_hz"}});
  }
  rec->source_path = path;
  return rec;
}

Result<CsvColumnMapping> loadCsvColumnMapping(const std::string& path) {
  auto text = readFileText(path);
  if (!text) return std::unexpected(text.error());
  const nlohmann::json j = nlohmann::json::parse(*text, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    return fail(path + ": column mapping is not a JSON object");
  CsvColumnMapping m;
  try {
    if (j.contains("delimiter")) {
      const std::string d = j.at("delimiter").get<std::string>();
      if (d == "\\t" || d == "tab")
        m.delimiter = '\t';
      else if (d.size() == 1)
        m.delimiter = d[0];
      else
        return fail(path + ": field 'delimiter': expected one character, got '" + d + "'");
    }
    if (j.contains("skip_rows")) m.skip_rows = j.at("skip_rows").get<int>();
    if (j.contains("has_header")) m.has_header = j.at("has_header").get<bool>();
    if (j.contains("time"))
      m.time = j.at("time").is_null() ? std::string() : j.at("time").get<std::string>();
    if (j.contains("time_scale_s")) m.time_scale_s = j.at("time_scale_s").get<double>();
    if (j.contains("acc")) m.acc = j.at("acc").get<std::vector<std::string>>();
    if (j.contains("gyr")) m.gyr = j.at("gyr").get<std::vector<std::string>>();
    if (j.contains("quat")) m.quat = j.at("quat").get<std::vector<std::string>>();
    if (j.contains("acc_unit")) m.acc_unit = j.at("acc_unit").get<std::string>();
    if (j.contains("gyr_unit")) m.gyr_unit = j.at("gyr_unit").get<std::string>();
    if (j.contains("rate_hz")) m.rate_hz = j.at("rate_hz").get<double>();
  } catch (const nlohmann::json::exception& e) {
    return fail(path + ": column mapping: " + e.what());
  }
  const auto problems = m.validate();
  if (!problems.empty()) return fail(path + ": column mapping: " + problems.front());
  return m;
}

Result<void> saveCsvColumnMapping(const CsvColumnMapping& m, const std::string& path) {
  nlohmann::ordered_json j;
  j["delimiter"] = m.delimiter == '\t' ? std::string("\\t") : std::string(1, m.delimiter);
  j["skip_rows"] = m.skip_rows;
  j["has_header"] = m.has_header;
  j["time"] = m.time;
  j["time_scale_s"] = m.time_scale_s;
  j["acc"] = m.acc;
  j["gyr"] = m.gyr;
  j["quat"] = m.quat;
  j["acc_unit"] = m.acc_unit;
  j["gyr_unit"] = m.gyr_unit;
  j["rate_hz"] = m.rate_hz;
  return writeFileText(path, jsonText(j, 2) + "\n");
}

}  // namespace gimballab::core::io
