#include "core/session/session_reader.hpp"

#include "core/session/session_db.hpp"
#include "core/session/session_queries.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <utility>

namespace gimballab::core::session {

namespace {
/// Readers wait this long for a lock (a writer recovering the log after a crash).
constexpr int kReaderBusyTimeout_ms = 5000;
}  // namespace

struct SessionReader::Impl {
  std::string path;
  detail::DbPtr db;
  detail::StoredSession stored;
  std::vector<StepRecord> steps;
  std::vector<ResultRecord> results;
  std::vector<NoteRecord> notes;
};

SessionReader::SessionReader(std::unique_ptr<Impl> impl) : m_impl(std::move(impl)) {}
SessionReader::SessionReader(SessionReader&&) noexcept = default;
SessionReader& SessionReader::operator=(SessionReader&&) noexcept = default;
SessionReader::~SessionReader() = default;

Result<SessionReader> SessionReader::open(const std::string& path) {
  auto opened = detail::openSessionDb(path, true, kReaderBusyTimeout_ms, "open session");
  if (!opened) return std::unexpected(opened.error());
  // Older versions (openSessionDb refuses newer ones) are read as they are, a reader never
  // writes: what they lack reads as its default (version 1: every note is a generic note).
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->db = std::move(opened->db);
  sqlite3* db = impl->db.get();
  // One read transaction: metadata and logs from the same snapshot.
  if (auto ok = detail::exec(db, path, "open session", "BEGIN"); !ok)
    return std::unexpected(ok.error());
  auto loaded = [&]() -> Result<void> {
    auto stored = detail::loadSession(db, path);
    if (!stored) return std::unexpected(stored.error());
    impl->stored = std::move(*stored);
    auto steps = detail::loadSteps(db, path);
    if (!steps) return std::unexpected(steps.error());
    impl->steps = std::move(*steps);
    auto results = detail::loadResults(db, path);
    if (!results) return std::unexpected(results.error());
    impl->results = std::move(*results);
    auto notes = detail::loadNotes(db, path, opened->schema_version);
    if (!notes) return std::unexpected(notes.error());
    impl->notes = std::move(*notes);
    return {};
  }();
  sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr);
  if (!loaded) return std::unexpected(loaded.error());
  return SessionReader(std::move(impl));
}

const std::string& SessionReader::path() const { return m_impl->path; }
const SessionMeta& SessionReader::meta() const { return m_impl->stored.meta; }
SessionStatus SessionReader::status() const { return m_impl->stored.status; }
const std::string& SessionReader::closedUtc() const { return m_impl->stored.closed_utc; }
const std::vector<StepRecord>& SessionReader::steps() const { return m_impl->steps; }
std::optional<StepRecord> SessionReader::lastStep() const {
  if (m_impl->steps.empty()) return std::nullopt;
  return m_impl->steps.back();
}
const std::vector<ResultRecord>& SessionReader::results() const { return m_impl->results; }
const std::vector<NoteRecord>& SessionReader::notes() const { return m_impl->notes; }

Result<std::size_t> SessionReader::sampleCount() const {
  auto extent = detail::loadSampleExtent(m_impl->db.get(), m_impl->path);
  if (!extent) return std::unexpected(extent.error());
  return extent->n;
}

Result<Recording> SessionReader::recording() const {
  auto rec = detail::loadSamples(m_impl->db.get(), m_impl->path);
  if (!rec) return rec;
  const SessionMeta& m = m_impl->stored.meta;
  rec->units = m.units;
  rec->rate_hz = m.rate_hz;
  if (!(rec->rate_hz > 0.0)) {
    // A live device's session has no nominal rate: its rate is the one measured on the device
    // clock, stored when the session finished, else read off the time stamps.
    double stored = 0.0;
    if (const auto it = m.values.find("measured_rate_hz"); it != m.values.end()) {
      const auto& v = it->second;
      if (std::from_chars(v.data(), v.data() + v.size(), stored).ec != std::errc{} || !std::isfinite(stored)) stored = 0.0;
    }
    rec->rate_hz = stored > 0.0 ? stored : rateFromTimeStamps(rec->t_s, kRegularIntervalFactor);
  }
  rec->format = "session";
  rec->source_path = m_impl->path;
  rec->sensor_id = m.sensor_id;
  rec->metadata = m.values;
  rec->metadata["sensor_id"] = m.sensor_id;
  rec->metadata["operator"] = m.operator_name;
  rec->metadata["protocol"] = m.protocol;
  rec->metadata["app_version"] = m.app_version;
  rec->metadata["created_utc"] = m.created_utc;
  rec->metadata["status"] = std::string(toString(m_impl->stored.status));
  if (!m_impl->stored.closed_utc.empty()) rec->metadata["closed_utc"] = m_impl->stored.closed_utc;
  // The device's timing warnings stored with the session are warnings of its recording.
  for (const auto& [key, kind] : {std::pair{"rate_warning", WarningKind::Timing},
                                  std::pair{"drop_warning", WarningKind::SamplesLost}})
    if (const auto it = m.values.find(key); it != m.values.end() && !it->second.empty())
      rec->warnings.push_back({kind, it->second, {m_impl->path, std::nullopt, key}});
  if (m_impl->stored.status == SessionStatus::kOpen)
    rec->warnings.push_back({WarningKind::Truncated,
                             m_impl->path +
                                 ": the session was not closed (still being written, or "
                                 "interrupted); it holds the samples committed so far",
                             {m_impl->path, std::nullopt, "status"}});
  return rec;
}

Result<Recording> loadSessionRecording(const std::string& path) {
  auto reader = SessionReader::open(path);
  if (!reader) return std::unexpected(reader.error());
  return reader->recording();
}

}  // namespace gimballab::core::session
