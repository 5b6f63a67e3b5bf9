#include "core/session/session_scan.hpp"

#include "core/session/session_db.hpp"
#include "core/session/session_queries.hpp"

#include <algorithm>
#include <filesystem>
#include <system_error>

namespace gimballab::core::session {

namespace {
constexpr int kScanBusyTimeout_ms = 2000;
}  // namespace

Result<SessionSummary> summarizeSession(const std::string& path) {
  auto opened = detail::openSessionDb(path, true, kScanBusyTimeout_ms, "summarize session");
  if (!opened) return std::unexpected(opened.error());
  sqlite3* db = opened->db.get();
  if (auto ok = detail::exec(db, path, "summarize session", "BEGIN"); !ok)
    return std::unexpected(ok.error());
  SessionSummary s;
  auto loaded = [&]() -> Result<void> {
    auto stored = detail::loadSession(db, path);
    if (!stored) return std::unexpected(stored.error());
    s.path = path;
    s.meta = std::move(stored->meta);
    s.status = stored->status;
    auto extent = detail::loadSampleExtent(db, path);
    if (!extent) return std::unexpected(extent.error());
    s.n_samples = extent->n;
    s.last_t_s = extent->t_last_s;
    auto last = detail::loadLastStep(db, path);
    if (!last) return std::unexpected(last.error());
    s.last_step = std::move(*last);
    return {};
  }();
  sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr);
  if (!loaded) return std::unexpected(loaded.error());
  return s;
}

Result<SessionScan> findIncompleteSessions(const std::string& dir) {
  std::error_code ec;
  std::filesystem::directory_iterator it(dir, ec);
  if (ec)
    return fail(dir + ": find incomplete sessions: cannot list the directory: " + ec.message());
  SessionScan scan;
  for (const auto& entry : it) {
    if (entry.path().extension() != ".gimbal") continue;
    std::error_code type_ec;
    if (!entry.is_regular_file(type_ec)) continue;
    auto summary = summarizeSession(entry.path().string());
    if (!summary) {
      scan.warnings.push_back(summary.error().message);
      continue;
    }
    if (summary->status == SessionStatus::kOpen) scan.incomplete.push_back(std::move(*summary));
  }
  std::sort(scan.incomplete.begin(), scan.incomplete.end(),
            [](const SessionSummary& a, const SessionSummary& b) {
              if (a.meta.created_utc != b.meta.created_utc)
                return a.meta.created_utc > b.meta.created_utc;
              return a.path < b.path;
            });
  std::sort(scan.warnings.begin(), scan.warnings.end());
  return scan;
}

Result<std::optional<SessionSummary>> findLastIncompleteSession(const std::string& dir) {
  auto scan = findIncompleteSessions(dir);
  if (!scan) return std::unexpected(scan.error());
  if (scan->incomplete.empty()) return std::optional<SessionSummary>{};
  return std::optional<SessionSummary>{std::move(scan->incomplete.front())};
}

}  // namespace gimballab::core::session
