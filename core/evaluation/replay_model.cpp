#include "core/evaluation/replay_model.hpp"

#include <algorithm>
#include <cmath>
#include <thread>

#include "core/evaluation/gimbal_calibration.hpp"
#include "core/evaluation/step_errors.hpp"
#include "core/filters/broad_metric.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/session/session_reader.hpp"

namespace gimballab::core::replay {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kSpeeds[] = {0.1, 0.25, 0.5, 1.0, 2.0, 4.0, 10.0};
}  // namespace

std::size_t nearestSample(std::span<const double> t_s, double t) {
  if (t_s.empty() || !(t > t_s.front())) return 0;
  if (t >= t_s.back()) return t_s.size() - 1;
  const auto it = std::lower_bound(t_s.begin(), t_s.end(), t);
  const auto i = static_cast<std::size_t>(it - t_s.begin());
  return (i > 0 && t - t_s[i - 1] <= t_s[i] - t) ? i - 1 : i;
}

// ---- ReplayClock ----------------------------------------------------------------------------

ReplayClock::ReplayClock(std::span<const double> t_s) : m_t(t_s) { seek(begin()); }

void ReplayClock::seek(double t) {
  if (std::isnan(t)) return;
  m_cursor = std::clamp(t, begin(), end());
  m_sample = nearestSample(m_t, m_cursor);
}

void ReplayClock::seekSample(std::size_t i) {
  if (m_t.empty()) return;
  m_sample = std::min(i, m_t.size() - 1);
  m_cursor = m_t[m_sample];
}

void ReplayClock::stepFrames(long k) {
  if (m_t.empty()) return;
  const long last = static_cast<long>(m_t.size()) - 1;
  seekSample(static_cast<std::size_t>(std::clamp(static_cast<long>(m_sample) + k, 0L, last)));
}

void ReplayClock::play() {
  // Playing from the end starts over (at the loop's start when there is one).
  if (!m_loop && m_cursor >= end()) seek(begin());
  if (m_loop && (m_cursor < m_loop->first || m_cursor >= m_loop->second)) seek(m_loop->first);
  m_playing = !m_t.empty();
}

void ReplayClock::setSpeed(double x) {
  if (std::isnan(x)) return;
  m_speed = std::clamp(x, kMinSpeed, kMaxSpeed);
}

void ReplayClock::faster() {
  for (double s : kSpeeds)
    if (s > m_speed * (1.0 + 1e-9)) {
      m_speed = s;
      return;
    }
}

void ReplayClock::slower() {
  for (auto it = std::rbegin(kSpeeds); it != std::rend(kSpeeds); ++it)
    if (*it < m_speed * (1.0 - 1e-9)) {
      m_speed = *it;
      return;
    }
}

void ReplayClock::setLoop(std::optional<std::pair<double, double>> range) {
  if (range) {
    auto [a, b] = *range;
    if (a > b) std::swap(a, b);
    a = std::clamp(a, begin(), end());
    b = std::clamp(b, begin(), end());
    if (!(b > a)) {
      m_loop.reset();
      return;
    }
    m_loop = std::make_pair(a, b);
  } else {
    m_loop.reset();
  }
}

double ReplayClock::advance(double wall_dt_s) {
  if (!m_playing || !(wall_dt_s > 0)) return m_cursor;
  double t = m_cursor + wall_dt_s * m_speed;
  if (m_loop) {
    const double len = m_loop->second - m_loop->first;
    if (t >= m_loop->second || t < m_loop->first)
      t = m_loop->first + std::fmod(std::max(0.0, t - m_loop->first), len);
  } else if (t >= end()) {
    t = end();
    m_playing = false;
  }
  seek(t);
  return m_cursor;
}

double ReplayClock::halfSample() const {
  if (m_t.size() < 2) return 0.0;
  return 0.5 * (m_t.back() - m_t.front()) / static_cast<double>(m_t.size() - 1);
}

bool ReplayClock::jumpNext(std::span<const double> marks) {
  const double after = m_cursor + halfSample();
  const auto it = std::upper_bound(marks.begin(), marks.end(), after);
  if (it == marks.end()) return false;
  seek(*it);
  return true;
}

bool ReplayClock::jumpPrevious(std::span<const double> marks) {
  const double before = m_cursor - halfSample();
  auto it = std::lower_bound(marks.begin(), marks.end(), before);
  if (it == marks.begin()) return false;
  seek(*std::prev(it));
  return true;
}

// ---- Session timeline -----------------------------------------------------------------------

const char* logKindName(LogKind k) {
  switch (k) {
    case LogKind::Step:
      return "step";
    case LogKind::Redo:
      return "redo";
    case LogKind::Skip:
      return "skip";
    case LogKind::Event:
      return "event";
    case LogKind::Hold:
      return "hold";
    case LogKind::Gap:
      return "gap";
    case LogKind::Warning:
      return "warning";
    case LogKind::Marker:
      return "marker";
    case LogKind::Note:
      return "note";
  }
  return "note";
}

LogKind logKindOf(session::NoteKind k) {
  using session::NoteKind;
  switch (k) {
    case NoteKind::kEvent:
      return LogKind::Event;
    case NoteKind::kHold:
      return LogKind::Hold;
    case NoteKind::kGap:
      return LogKind::Gap;
    case NoteKind::kWarning:
      return LogKind::Warning;
    case NoteKind::kMarker:
      return LogKind::Marker;
    case NoteKind::kNote:
      break;
  }
  return LogKind::Note;
}

std::vector<double> SessionTimeline::marks() const {
  std::vector<double> out;
  for (const StepRow& r : rows)
    if (std::isfinite(r.t0_s)) out.push_back(r.t0_s);
  std::sort(out.begin(), out.end());
  // A redone attempt and the attempt after it may start within a sample of each other: one mark.
  out.erase(std::unique(out.begin(), out.end(), [](double a, double b) { return b - a < 0.01; }),
            out.end());
  return out;
}

std::optional<std::size_t> SessionTimeline::rowAt(double t) const {
  std::optional<std::size_t> found;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const StepRow& r = rows[i];
    if (std::isfinite(r.t0_s) && std::isfinite(r.t1_s) && t >= r.t0_s && t < r.t1_s) found = i;
  }
  return found;
}

std::optional<gimbal::DialAngles> SessionTimeline::dialsAt(double t) const {
  if (!protocol || rows.empty()) return std::nullopt;
  // The row that began last before t (rows are in the order they began).
  std::optional<std::size_t> last;
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (std::isfinite(rows[i].t0_s) && rows[i].t0_s <= t && rows[i].step < protocol->steps.size())
      last = i;
  if (!last) {
    for (const StepRow& r : rows)
      if (r.step < protocol->steps.size()) return protocol->steps[r.step].dials;
    return std::nullopt;
  }
  const StepRow& r = rows[*last];
  const protocols::ProtocolStep& s = protocol->steps[r.step];
  if (!std::isfinite(r.t1_s) || t >= r.t1_s) return s.end_dials;
  if (s.kind != protocols::StepKind::Rotation || !(r.t1_s > r.t0_s)) return s.dials;
  const double f = std::clamp((t - r.t0_s) / (r.t1_s - r.t0_s), 0.0, 1.0);
  gimbal::DialAngles d;
  d.bearing_deg = s.dials.bearing_deg + f * (s.end_dials.bearing_deg - s.dials.bearing_deg);
  d.outer_deg = s.dials.outer_deg + f * (s.end_dials.outer_deg - s.dials.outer_deg);
  d.inner_deg = s.dials.inner_deg + f * (s.end_dials.inner_deg - s.dials.inner_deg);
  return d;
}

SessionTimeline buildSessionTimeline(std::span<const session::StepRecord> steps,
                                     std::span<const session::NoteRecord> notes,
                                     const Recording& rec,
                                     std::optional<protocols::Protocol> protocol,
                                     std::string protocol_name) {
  using session::StepStatus;
  SessionTimeline tl;
  tl.protocol = std::move(protocol);
  tl.protocol_name = std::move(protocol_name);
  const double rec_end = rec.t_s.empty() ? 0.0 : rec.t_s.back();
  // Sessions without live data log on the computer's clock (Unix time); such times are put on
  // the recording through its absolute start time when it has one, else left out.
  const auto onRecording = [&](std::optional<double> t) -> double {
    if (!t || !std::isfinite(*t)) return kNaN;
    if (*t > rec_end + 1e6) return rec.first_sample_unix_s ? *t - *rec.first_sample_unix_s : kNaN;
    return *t;
  };
  const auto sampleTime = [&](std::size_t i) {
    return i < rec.n() ? rec.t_s[i] : (rec.n() ? rec_end : kNaN);
  };
  std::map<std::pair<int, int>, std::size_t>
      open;  // (step, repetition) -> row of its current attempt
  for (const session::StepRecord& s : steps) {
    const auto key = std::make_pair(s.step_index, s.repetition);
    auto it = open.find(key);
    if (it == open.end()) {
      StepRow row;
      row.step = static_cast<std::size_t>(std::max(0, s.step_index));
      row.id = s.step_id;
      row.repetition = s.repetition;
      row.t0_s = onRecording(s.start_t_s);
      tl.rows.push_back(row);
      it = open.emplace(key, tl.rows.size() - 1).first;
    }
    StepRow& row = tl.rows[it->second];
    row.status = s.status;
    if (s.start_sample && s.end_sample && *s.end_sample > *s.start_sample) {
      row.start = s.start_sample;
      row.end = s.end_sample;
      row.t0_s = sampleTime(*s.start_sample);
      row.t1_s = sampleTime(*s.end_sample - 1);
    } else {
      if (!std::isfinite(row.t0_s)) row.t0_s = onRecording(s.start_t_s);
      if (s.end_t_s) row.t1_s = onRecording(s.end_t_s);
    }
    LogEntry e;
    e.row = it->second;
    e.kind = s.status == StepStatus::kRedo      ? LogKind::Redo
             : s.status == StepStatus::kSkipped ? LogKind::Skip
                                                : LogKind::Step;
    const std::string who = s.step_id + " (repetition " + std::to_string(s.repetition + 1) + ")";
    if (s.status == StepStatus::kRedo || s.status == StepStatus::kSkipped) {
      row.note = s.note;
      e.text = who + (s.status == StepStatus::kRedo ? " redone: " : " skipped: ") +
               (s.note.empty() ? std::string("no reason given") : s.note);
      open.erase(it);  // a later entry of this step is a new attempt
    } else {
      e.text = s.note.empty() ? who + " " + std::string(session::toString(s.status)) : s.note;
    }
    const bool ends = s.status != StepStatus::kActive && s.status != StepStatus::kPending;
    e.t_s = ends && std::isfinite(row.t1_s) ? row.t1_s : onRecording(s.start_t_s);
    if (!std::isfinite(e.t_s)) e.t_s = row.t0_s;
    tl.log.push_back(std::move(e));
  }
  for (const session::NoteRecord& n : notes) {
    LogEntry e;
    e.kind = logKindOf(n.kind);
    e.text = n.text;
    e.t_s = onRecording(n.t_s);
    if (std::isfinite(e.t_s)) e.row = tl.rowAt(e.t_s);
    tl.log.push_back(std::move(e));
  }
  for (const Warning& w : rec.warnings) {
    LogEntry e;
    e.kind = w.kind == WarningKind::SamplesLost ? LogKind::Gap : LogKind::Warning;
    e.text = w.message;
    if (w.where.line && *w.where.line < rec.n()) e.t_s = rec.t_s[*w.where.line];
    tl.log.push_back(std::move(e));
  }
  // Time order; entries without a time keep their order at the end.
  std::stable_sort(tl.log.begin(), tl.log.end(), [](const LogEntry& a, const LogEntry& b) {
    const bool fa = std::isfinite(a.t_s), fb = std::isfinite(b.t_s);
    if (fa != fb) return fa;
    return fa && a.t_s < b.t_s;
  });
  return tl;
}

Result<SessionTimeline> readSessionTimeline(const std::string& path, const Recording& rec) {
  auto reader = session::SessionReader::open(path);
  if (!reader) return std::unexpected(reader.error());
  const std::string name = reader->meta().protocol;
  std::optional<protocols::Protocol> protocol;
  std::string problem;
  if (!name.empty()) {
    auto p = protocols::findProtocol(name);
    if (p)
      protocol = std::move(*p);
    else
      problem = p.error().message;
  }
  SessionTimeline tl =
      buildSessionTimeline(reader->steps(), reader->notes(), rec, std::move(protocol), name);
  if (!problem.empty()) tl.problems.push_back(problem);
  if (name.empty())
    tl.problems.push_back(path + ": the session names no protocol (no expected poses)");
  return tl;
}

std::vector<double> sectionMarks(const Recording& rec) {
  std::vector<double> out;
  for (const LabelledRange& r : rec.sections)
    if (r.start < rec.n()) out.push_back(rec.t_s[r.start]);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// ---- Filters and errors ---------------------------------------------------------------------

std::vector<std::string> offeredFilters() {
  // The offline smoother first: after the fact it is the most accurate (docs/ALGORITHMS.md),
  // then the other batch-only filters, then the streaming ones.
  std::vector<std::string> out;
  if (filters::findFilter("smoother")) out.push_back("smoother");
  for (const auto& f : filters::listFilters())
    if (!f.streaming && f.name != "smoother") out.push_back(f.name);
  for (const auto& f : filters::listFilters())
    if (f.streaming) out.push_back(f.name);
  return out;
}

const char* referenceLabel(ReferenceKind k) {
  switch (k) {
    case ReferenceKind::Broad:
      return "inclination error vs optical reference (BROAD, movement samples)";
    case ReferenceKind::Truth:
      return "inclination error vs simulator truth";
    case ReferenceKind::ExpectedPose:
      return "error vs expected pose (static steps)";
    case ReferenceKind::None:
      break;
  }
  return "no reference";
}

namespace {
std::vector<const StepRow*> staticRowsWithSpan(const SessionTimeline& s) {
  std::vector<const StepRow*> out;
  if (!s.protocol) return out;
  for (const StepRow& r : s.rows)
    if (r.hasSpan() && r.status == session::StepStatus::kDone &&
        r.step < s.protocol->steps.size() &&
        s.protocol->steps[r.step].kind == protocols::StepKind::Static)
      out.push_back(&r);
  return out;
}

void sumSquares(std::span<const double> e, double& s, std::size_t& m) {
  for (double v : e)
    if (std::isfinite(v)) {
      s += v * v;
      ++m;
    }
}
}  // namespace

bool hasExpectedPoses(const SessionTimeline* session) {
  return session && !staticRowsWithSpan(*session).empty();
}

Quat expectedPose(const SessionTimeline& session, std::size_t step) {
  if (!session.protocol || step >= session.protocol->steps.size()) return Quat::Identity();
  return evaluation::referenceQ_ES(session.protocol->steps[step], session.gimbal);
}

ReferenceKind referenceOf(const Recording& rec, const SessionTimeline* session) {
  if (rec.n() > 0 && rec.ref_q_ES.size() == rec.n() && rec.movement.size() == rec.n())
    return ReferenceKind::Broad;
  if (rec.n() > 0 && rec.true_q_ES.size() == rec.n()) return ReferenceKind::Truth;
  if (hasExpectedPoses(session)) return ReferenceKind::ExpectedPose;
  return ReferenceKind::None;
}

std::pair<double, std::size_t> rmseOver(std::span<const double> errors, std::size_t first,
                                        std::size_t last) {
  last = std::min(last, errors.size());
  double s = 0.0;
  std::size_t m = 0;
  if (first < last) sumSquares(errors.subspan(first, last - first), s, m);
  return {m ? std::sqrt(s / static_cast<double>(m)) : kNaN, m};
}

void computeErrors(FilterTrack& track, const Recording& rec, const SessionTimeline* session) {
  const std::size_t n = std::min(track.q_ES.size(), rec.n());
  track.error_deg.assign(n, kNaN);
  track.pose_error_deg.clear();
  track.pose_error_deg.shrink_to_fit();
  track.pose_rmse_deg = kNaN;
  track.pose_n_scored = 0;
  track.heading_align = Quat::Identity();
  track.thesis_rmse_deg.reset();
  track.thesis_method.clear();
  const ReferenceKind kind = referenceOf(rec, session);
  if (kind == ReferenceKind::Broad) {
    for (std::size_t i = 0; i < n; ++i)
      if (rec.movement[i])
        track.error_deg[i] =
            filters::broadInclinationError(track.q_ES[i], rec.ref_q_ES[i]) * math::kDegPerRad;
  } else if (kind == ReferenceKind::Truth) {
    for (std::size_t i = 0; i < n; ++i)
      track.error_deg[i] =
          filters::broadInclinationError(track.q_ES[i], rec.true_q_ES[i]) * math::kDegPerRad;
  }
  if (session && session->protocol) {
    const auto rows = staticRowsWithSpan(*session);
    std::vector<Quat> means, expected;
    std::vector<double> dial_deg;
    std::vector<std::pair<std::size_t, std::size_t>> spans;
    for (const StepRow* r : rows) {
      const std::size_t a = std::min(*r->start, n), b = std::min(*r->end, n);
      if (b <= a) continue;
      means.push_back(math::quaternionMean(std::span<const Quat>(track.q_ES.data() + a, b - a)));
      expected.push_back(expectedPose(*session, r->step));
      dial_deg.push_back(session->protocol->steps[r->step].dials.outer_deg);
      spans.emplace_back(a, b);
    }
    if (!means.empty()) {
      // Aligned as the evaluation's defined steps are: the heading once, on the first static
      // step; then during every static step the geodesic angle to its expected pose.
      track.heading_align = evaluation::headingAlignment(expected.front(), means.front());
      std::vector<double>* out = &track.error_deg;
      if (kind != ReferenceKind::ExpectedPose) {
        track.pose_error_deg.assign(n, kNaN);
        out = &track.pose_error_deg;
      }
      for (std::size_t k = 0; k < spans.size(); ++k)
        for (std::size_t i = spans[k].first; i < spans[k].second; ++i)
          (*out)[i] = math::geodesicAngle(expected[k], track.heading_align * track.q_ES[i]) *
                      math::kDegPerRad;
      if (kind != ReferenceKind::ExpectedPose) {
        const auto [r, m] = rmseOver(track.pose_error_deg, 0, n);
        track.pose_rmse_deg = r;
        track.pose_n_scored = m;
      }
      const std::string& method = session->protocol->method;
      if ((method == "steps18" || method == "defined-steps") && means.size() >= 2) {
        const auto errs = method == "steps18"
                              ? evaluation::steps18Errors(means, expected)
                              : evaluation::definedStepsErrors(means, expected, dial_deg);
        double s = 0.0;
        for (const auto& e : errs) s += e.angle_err_deg * e.angle_err_deg;
        if (!errs.empty()) {
          track.thesis_rmse_deg = std::sqrt(s / static_cast<double>(errs.size()));
          track.thesis_method = method;
        }
      }
    }
  }
  const auto [r, m] = rmseOver(track.error_deg, 0, n);
  track.n_scored = m;
  track.rmse_deg = r;
}

Result<FilterTrack> runTrack(const FilterChoice& choice, const Recording& rec,
                             const SessionTimeline* session, filters::InitMode init,
                             const std::atomic<bool>* cancel) {
  filters::ProgressFn progress;
  if (cancel)
    progress = [cancel](std::size_t, std::size_t) {
      return !cancel->load(std::memory_order_relaxed);
    };
  auto q = filters::runFilter(choice.name, choice.params, rec, init, progress);
  if (cancel && cancel->load()) return fail(ErrorKind::Cancelled, "cancelled");
  if (!q) return std::unexpected(q.error());
  FilterTrack t;
  t.choice = choice;
  t.q_ES = std::move(*q);
  computeErrors(t, rec, session);
  return t;
}

// ---- Background runs ------------------------------------------------------------------------

struct BackgroundRuns::Worker {
  std::atomic<bool> cancel{false};
  std::atomic<bool> finished{false};
  std::thread thread;
};

BackgroundRuns::BackgroundRuns() = default;

BackgroundRuns::~BackgroundRuns() {
  cancelAll();
  wait();
}

void BackgroundRuns::reap(bool all) {
  for (auto it = m_workers.begin(); it != m_workers.end();) {
    if (all || (*it)->finished.load()) {
      if ((*it)->thread.joinable()) (*it)->thread.join();
      it = m_workers.erase(it);
    } else {
      ++it;
    }
  }
}

void BackgroundRuns::cancelAll() {
  ++m_generation;
  for (auto& w : m_workers) w->cancel = true;
}

void BackgroundRuns::wait() { reap(true); }

std::uint64_t BackgroundRuns::submit(std::shared_ptr<const Recording> rec,
                                     std::shared_ptr<const SessionTimeline> session,
                                     std::vector<FilterChoice> choices, filters::InitMode init,
                                     Done done) {
  for (auto& w : m_workers) w->cancel = true;
  reap(false);
  const std::uint64_t gen = ++m_generation;
  auto worker = std::make_unique<Worker>();
  Worker* w = worker.get();
  w->thread = std::thread([this, w, gen, rec = std::move(rec), session = std::move(session),
                           choices = std::move(choices), init, done = std::move(done)] {
    std::vector<FilterTrack> tracks;
    std::optional<Error> error;
    for (const FilterChoice& c : choices) {
      auto t = runTrack(c, *rec, session.get(), init, &w->cancel);
      if (!t) {
        if (t.error().kind != ErrorKind::Cancelled) error = t.error();
        break;
      }
      tracks.push_back(std::move(*t));
    }
    if (w->cancel.load() || m_generation.load() != gen) {
      ++m_cancelled;
    } else if (done) {
      if (error)
        done(gen, std::unexpected(*error));
      else
        done(gen, std::move(tracks));
    }
    w->finished = true;
  });
  m_workers.push_back(std::move(worker));
  return gen;
}

// ---- Export ---------------------------------------------------------------------------------

std::vector<std::string> trackColumnPrefixes(std::span<const FilterTrack> tracks) {
  std::vector<std::string> out;
  std::map<std::string, int> seen;
  for (const FilterTrack& t : tracks) {
    const int k = ++seen[t.choice.name];
    out.push_back(k == 1 ? t.choice.name : t.choice.name + "_" + std::to_string(k));
  }
  return out;
}

Recording exportRange(const Recording& rec, std::size_t begin, std::size_t end,
                      std::span<const FilterTrack> tracks) {
  end = std::min(end, rec.n());
  begin = std::min(begin, end);
  Recording out = rec.slice(begin, end);
  const auto prefixes = trackColumnPrefixes(tracks);
  for (std::size_t k = 0; k < tracks.size(); ++k) {
    const auto& q = tracks[k].q_ES;
    std::vector<double> w, x, y, z;
    for (std::size_t i = begin; i < end; ++i) {
      const Quat qi = i < q.size() ? q[i] : Quat(kNaN, kNaN, kNaN, kNaN);
      w.push_back(qi.w());
      x.push_back(qi.x());
      y.push_back(qi.y());
      z.push_back(qi.z());
    }
    out.extra[prefixes[k] + "_q_w"] = std::move(w);
    out.extra[prefixes[k] + "_q_x"] = std::move(x);
    out.extra[prefixes[k] + "_q_y"] = std::move(y);
    out.extra[prefixes[k] + "_q_z"] = std::move(z);
  }
  return out;
}

// ---- Envelope -------------------------------------------------------------------------------

namespace {
/// The min and max of points (sample, v)[a, b) in time order, handed to put(sample, v) (the
/// first sample with NaN twice when no value is finite).
template <class At, class Put>
void minMax(std::size_t a, std::size_t b, const At& at, const Put& put) {
  double vmin = kNaN, vmax = kNaN;
  std::size_t imin = 0, imax = 0, i_first = 0;
  bool any = false, first = true;
  for (std::size_t k = a; k < b; ++k) {
    const auto [i, v] = at(k);
    if (first) i_first = i;
    first = false;
    if (!std::isfinite(v)) continue;
    if (!any || v < vmin) {
      vmin = v;
      imin = i;
    }
    if (!any || v > vmax) {
      vmax = v;
      imax = i;
    }
    any = true;
  }
  if (!any) {
    put(i_first, kNaN);
    put(i_first, kNaN);
    return;
  }
  const bool minFirst = imin <= imax;
  put(minFirst ? imin : imax, minFirst ? vmin : vmax);
  put(minFirst ? imax : imin, minFirst ? vmax : vmin);
}
}  // namespace

Envelope::Envelope(std::span<const double> t_s, Channel channel,
                   std::shared_ptr<const void> keep_alive)
    : m_t(t_s), m_ch(channel), m_keep(std::move(keep_alive)) {
  const std::size_t n = m_t.size();
  for (std::size_t bucket : {std::size_t{32}, std::size_t{512}, std::size_t{8192}}) {
    if (n < 4 * bucket) break;
    Level lv;
    lv.bucket = bucket;
    const std::size_t nb = (n + bucket - 1) / bucket;
    lv.i.reserve(2 * nb);
    lv.v.reserve(2 * nb);
    const auto put = [&lv](std::size_t i, double v) {
      lv.i.push_back(static_cast<std::uint32_t>(i));
      lv.v.push_back(v);
    };
    if (m_levels.empty()) {
      const auto raw = [this](std::size_t i) { return std::make_pair(i, m_ch.at(i)); };
      for (std::size_t b = 0; b < nb; ++b) minMax(b * bucket, std::min(n, (b + 1) * bucket), raw, put);
    } else {
      const Level& fine = m_levels.back();
      const std::size_t per = bucket / fine.bucket, np = fine.i.size();
      const auto pts = [&fine](std::size_t k) {
        return std::make_pair(static_cast<std::size_t>(fine.i[k]), fine.v[k]);
      };
      for (std::size_t b = 0; b < nb; ++b)
        minMax(2 * b * per, std::min(np, 2 * (b + 1) * per), pts, put);
    }
    m_levels.push_back(std::move(lv));
  }
}

std::size_t Envelope::levelBytes() const {
  std::size_t s = 0;
  for (const Level& l : m_levels)
    s += l.i.capacity() * sizeof(std::uint32_t) + l.v.capacity() * sizeof(double);
  return s;
}

void Envelope::points(std::size_t first, std::size_t last, std::size_t bucket,
                      std::vector<double>& keys, std::vector<double>& values) const {
  last = std::min(last, m_t.size());
  if (first >= last) return;
  if (bucket <= 1) {
    keys.reserve(keys.size() + (last - first));
    values.reserve(values.size() + (last - first));
    for (std::size_t i = first; i < last; ++i) {
      keys.push_back(m_t[i]);
      values.push_back(m_ch.at(i));
    }
    return;
  }
  // Buckets on multiples of `bucket` whatever the range, so that panning does not change them.
  first -= first % bucket;
  const Level* lv = nullptr;
  for (const Level& l : m_levels)
    if (l.bucket <= bucket && bucket % l.bucket == 0) lv = &l;
  const std::size_t nb = (last - first + bucket - 1) / bucket;
  keys.reserve(keys.size() + 2 * nb);
  values.reserve(values.size() + 2 * nb);
  const auto put = [&](std::size_t i, double v) {
    keys.push_back(m_t[i]);
    values.push_back(v);
  };
  if (!lv) {
    const auto raw = [this](std::size_t i) { return std::make_pair(i, m_ch.at(i)); };
    for (std::size_t a = first; a < last; a += bucket) minMax(a, std::min(last, a + bucket), raw, put);
    return;
  }
  const std::size_t per = bucket / lv->bucket, np = lv->i.size();
  const auto pts = [lv](std::size_t k) {
    return std::make_pair(static_cast<std::size_t>(lv->i[k]), lv->v[k]);
  };
  for (std::size_t a = first / lv->bucket; a * lv->bucket < last; a += per)
    minMax(2 * a, std::min(np, 2 * (a + per)), pts, put);
}

std::size_t envelopeBucket(std::size_t visible_samples, std::size_t max_points) {
  if (max_points < 2) max_points = 2;
  if (visible_samples <= max_points) return 1;
  // Two points per bucket.
  std::size_t b = 2;
  while (2 * (visible_samples / b) > max_points) b *= 2;
  return b;
}

}  // namespace gimballab::core::replay
