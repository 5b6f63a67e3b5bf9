// A live source that vanishes and comes back (core/guided/source_link.hpp and
// GuidedSession::sourceLost / sourceReturned): the loss noticed after the silence or at once
// when the device goes away, reopening with doubling waits, the counts of every stream kept;
// the session commits what it has, records the gap with its span, and places a restarted
// device's samples after the gap by the wall clock (time never goes back), while a device
// whose clock ran on keeps its time stamps.
#include <gtest/gtest.h>

#include <deque>
#include <filesystem>

#include "core/guided/guided_session.hpp"
#include "core/guided/source_link.hpp"
#include "core/session/session_reader.hpp"
#include "test_paths.hpp"

namespace {

using namespace gimballab::core;
using namespace gimballab::core::guided;
namespace fs = std::filesystem;

/// `n` samples at 100 Hz from `t0_s`, the sensor still with +Z up.
Recording samples(double t0_s, std::size_t n) {
  Recording r;
  r.rate_hz = 100.0;
  r.units.acc = "m/s^2";
  r.units.gyr = "rad/s";
  for (std::size_t i = 0; i < n; ++i) {
    r.t_s.push_back(t0_s + 0.01 * static_cast<double>(i));
    r.acc_m_s2.emplace_back(0.0, 0.0, 9.81);
    r.gyr_rad_s.emplace_back(0.0, 0.0, 0.0);
  }
  return r;
}

/// A stream that returns what the test queued: samples, nothing, or an error.
class ScriptedStream final : public io::LiveStream {
 public:
  std::deque<Result<Recording>> script;
  std::int64_t drops = 0;
  Result<void> open() override { return {}; }
  Result<Recording> read(double) override {
    if (script.empty()) return Recording{};
    auto r = std::move(script.front());
    script.pop_front();
    return r;
  }
  std::string name() const override { return "serial /dev/ttyTEST"; }
  std::int64_t counterDrops() const override { return drops; }
};

Result<Recording> gone() {
  return fail(ErrorKind::Device, "serial /dev/ttyTEST: the device went away (unplugged or closed)");
}

TEST(SourceLink, SilenceIsALossAfterItsTimeAndDataAgainEndsIt) {
  auto s = std::make_unique<ScriptedStream>();
  s->script.push_back(samples(0.0, 5));
  LinkParams p;
  p.lost_after_s = 1.0;
  p.remind_every_s = 5.0;
  SourceLink link(std::move(s), {}, p);
  EXPECT_EQ(link.poll(10.0, 0.0)->n(), 5u);
  EXPECT_EQ(link.poll(10.9, 0.0)->n(), 0u);
  EXPECT_TRUE(link.takeEvents().empty());
  EXPECT_FALSE(link.lost());
  (void)link.poll(11.1, 0.0);
  auto ev = link.takeEvents();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, LinkEventKind::Lost);
  EXPECT_NEAR(ev[0].silent_s, 1.1, 1e-9);
  EXPECT_EQ(ev[0].message, "serial /dev/ttyTEST: no data for 1.1 s; waiting for the device to come back");
  EXPECT_TRUE(link.lost());
  EXPECT_EQ(link.statusText(13.5), "serial /dev/ttyTEST: no data for 3 s; waiting for the device to come back");
  (void)link.poll(16.0, 0.0);  // not yet 5 s after the loss
  EXPECT_TRUE(link.takeEvents().empty());
  (void)link.poll(16.2, 0.0);  // 6.2 s silent: a reminder
  ev = link.takeEvents();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, LinkEventKind::StillLost);
  EXPECT_EQ(ev[0].message, "serial /dev/ttyTEST: still no data after 6 s");
  dynamic_cast<ScriptedStream*>(link.stream())->script.push_back(samples(0.05, 3));
  EXPECT_EQ(link.poll(17.25, 0.0)->n(), 3u);
  ev = link.takeEvents();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, LinkEventKind::Returned);
  EXPECT_NEAR(ev[0].silent_s, 7.25, 1e-9);
  EXPECT_FALSE(link.lost());
  EXPECT_TRUE(link.statusText(17.3).empty());
}

TEST(SourceLink, ADeviceThatWentAwayIsReopenedWithDoublingWaits) {
  auto s = std::make_unique<ScriptedStream>();
  s->script.push_back(samples(0.0, 4));
  s->script.push_back(gone());
  s->drops = 3;
  int attempts = 0;
  std::vector<double> triedAt;
  double now = 0.0;
  SourceLink::Reopen reopen = [&]() -> Result<std::unique_ptr<io::LiveStream>> {
    triedAt.push_back(now);
    if (++attempts < 5) return fail(ErrorKind::Device, "serial /dev/ttyTEST: cannot open (No such file or directory)");
    auto n = std::make_unique<ScriptedStream>();
    n->drops = 2;
    n->script.push_back(Recording{});
    n->script.push_back(samples(0.0, 2));
    return std::unique_ptr<io::LiveStream>(std::move(n));
  };
  SourceLink link(std::move(s), reopen);
  EXPECT_EQ(link.poll(now, 0.0)->n(), 4u);
  now = 0.1;
  ASSERT_TRUE(link.poll(now, 0.0).has_value());  // the device goes away: no error, a loss
  auto ev = link.takeEvents();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, LinkEventKind::Lost);
  EXPECT_EQ(ev[0].message,
            "serial /dev/ttyTEST: the device went away (unplugged or closed); reopening it every 2 s at most until it "
            "is back");
  EXPECT_FALSE(link.connected());
  EXPECT_EQ(link.counterDrops(), 3);
  for (int ms = 100; ms < 8000 && !link.connected(); ++ms) {
    now = ms / 1000.0;
    ASSERT_TRUE(link.poll(now, 0.0).has_value());
  }
  // Tried 0.25, 0.5, 1, 2, 2 s apart.
  ASSERT_EQ(triedAt.size(), 5u);
  const double expected[] = {0.35, 0.85, 1.85, 3.85, 5.85};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(triedAt[i], expected[i], 0.006) << "attempt " << i + 1;
  ev = link.takeEvents();
  ASSERT_EQ(ev.size(), 2u);  // a reminder after 5 s, then open again
  EXPECT_EQ(ev[0].kind, LinkEventKind::StillLost);
  EXPECT_EQ(ev[1].kind, LinkEventKind::Reopened);
  EXPECT_NEAR(ev[1].silent_s, 5.85, 0.006);
  EXPECT_EQ(ev[1].message.rfind("serial /dev/ttyTEST: open again after 5.", 0), 0u) << ev[1].message;
  EXPECT_NE(ev[1].message.find(" s (5 attempts); waiting for its data"), std::string::npos) << ev[1].message;
  EXPECT_TRUE(link.lost());  // open, but no data yet
  EXPECT_EQ(link.counterDrops(), 5);  // the closed stream's and the new one's
  EXPECT_EQ(link.poll(now, 0.0)->n(), 0u);
  EXPECT_EQ(link.poll(now + 0.2, 0.0)->n(), 2u);
  ev = link.takeEvents();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, LinkEventKind::Returned);
  EXPECT_NEAR(ev[0].silent_s, now + 0.2, 1e-9);
}

TEST(SourceLink, WithoutAReopenFunctionTheDeviceErrorEndsTheLink) {
  auto s = std::make_unique<ScriptedStream>();
  s->script.push_back(gone());
  SourceLink link(std::move(s), {});
  auto r = link.poll(0.0, 0.0);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, ErrorKind::Device);
}

TEST(SourceLink, OnlySerialPortsAreReopened) {
  GuidedSessionSetup setup;
  auto p = protocols::findProtocol("ferraris-gimbal");
  ASSERT_TRUE(p.has_value());
  setup.source.kind = SourceKind::Udp;
  EXPECT_FALSE(reopenFor(setup, *p));
  setup.source.kind = SourceKind::Serial;
  setup.source.serial_port = "/nonexistent/ttyX";
  auto reopen = reopenFor(setup, *p);
  ASSERT_TRUE(reopen);
  auto r = reopen();
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, ErrorKind::Device);
  EXPECT_NE(r.error().message.find("/nonexistent/ttyX"), std::string::npos);
}

struct LossSession {
  std::string dir;
  std::optional<GuidedSession> session;
  explicit LossSession(const std::string& name) : dir(gimballab::test::tempPath("source_link", name)) {
    fs::remove_all(dir);
    GuidedSessionSetup s;
    s.protocol = "ferraris-gimbal";
    s.source.kind = SourceKind::Udp;
    s.source.udp_port = 5005;
    s.session_dir = dir;
    auto g = GuidedSession::create(s, 0.0);
    EXPECT_TRUE(g.has_value()) << g.error().message;
    if (g) session.emplace(std::move(*g));
  }
  ~LossSession() {
    session.reset();
    fs::remove_all(dir);
  }
};

TEST(SourceLoss, ARestartedClockIsPlacedAfterTheGapByTheWallClockAndTheGapIsNoted) {
  LossSession ls("restart");
  ASSERT_TRUE(ls.session);
  auto& s = *ls.session;
  ASSERT_TRUE(s.push(samples(0.0, 150)).has_value());  // t 0 .. 1.49 s, not all committed yet
  (void)s.takeMessages();
  s.sourceLost("udp 0.0.0.0:5005", "udp 0.0.0.0:5005: no data for 1.0 s; waiting for the device to come back", 1.0);
  {
    // Committed at the loss: a reader sees every sample.
    auto r = session::SessionReader::open(s.path());
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(*r->sampleCount(), 150u);
  }
  auto msgs = s.takeMessages();
  ASSERT_FALSE(msgs.empty());
  EXPECT_TRUE(msgs.front().alarm);
  EXPECT_EQ(msgs.front().text,
            "udp 0.0.0.0:5005: no data for 1.0 s; waiting for the device to come back. The 150 samples received are "
            "stored; the steps wait until the device delivers again.");
  EXPECT_TRUE(s.paused());
  s.sourceReturned(3.0);
  ASSERT_TRUE(s.push(samples(1.50, 100)).has_value());  // a decoder continued its clock one interval on
  const auto& rec = s.recording();
  ASSERT_EQ(rec.n(), 250u);
  EXPECT_DOUBLE_EQ(rec.t_s[149], 1.49);
  EXPECT_NEAR(rec.t_s[150], 4.49, 1e-9);  // 3 s after the last sample
  for (std::size_t i = 1; i < rec.n(); ++i) ASSERT_GT(rec.t_s[i], rec.t_s[i - 1]);
  ASSERT_EQ(s.sourceGaps().size(), 1u);
  EXPECT_NEAR(s.sourceGaps()[0].from_s, 1.49, 1e-9);
  EXPECT_NEAR(s.sourceGaps()[0].to_s, 4.49, 1e-9);
  EXPECT_TRUE(s.sourceGaps()[0].clock_restarted);
  EXPECT_EQ(s.timing().droppedSamples(), 0);  // the device dropped nothing
  // A port reopened later starts from zero: placed 2 s after the last sample, never before it.
  s.sourceLost("udp 0.0.0.0:5005", "lost again", 0.0);
  s.sourceReturned(2.0);
  ASSERT_TRUE(s.push(samples(0.0, 10)).has_value());
  EXPECT_NEAR(s.recording().t_s[250], s.recording().t_s[249] + 2.0, 1e-9);
  EXPECT_FALSE(s.paused());  // the steps go on with the data
  s.abandon();
  auto r = session::SessionReader::open(s.path());
  ASSERT_TRUE(r.has_value());
  std::vector<session::NoteRecord> gaps, lost;
  for (const auto& n : r->notes()) {
    // The source's gap notes (the engine notes the gaps it paused for too).
    if (n.kind == session::NoteKind::kGap && n.text.rfind("gap of ", 0) == 0) gaps.push_back(n);
    if (n.kind == session::NoteKind::kWarning && n.text.rfind("source lost: ", 0) == 0) lost.push_back(n);
  }
  ASSERT_EQ(gaps.size(), 2u);
  ASSERT_EQ(lost.size(), 2u);
  EXPECT_NEAR(*lost[0].t_s, 1.49, 1e-9);
  EXPECT_NEAR(*gaps[0].t_s, 1.49, 1e-9);
  EXPECT_EQ(gaps[0].text,
            "gap of 3.000 s: no data from udp 0.0.0.0:5005 for 3.00 s, samples missing between t = 1.490 s and t = "
            "4.490 s (the device's clock started again: the samples after the gap are placed by the computer's clock)");
}

TEST(SourceLoss, AClockThatRanOnKeepsItsTimeStamps) {
  LossSession ls("ran_on");
  ASSERT_TRUE(ls.session);
  auto& s = *ls.session;
  ASSERT_TRUE(s.push(samples(0.0, 100)).has_value());
  s.sourceLost("udp 0.0.0.0:5005", "udp 0.0.0.0:5005: no data for 1.0 s", 1.0);
  s.sourceReturned(2.9);
  ASSERT_TRUE(s.push(samples(3.99, 50)).has_value());  // 3 s of device time later
  EXPECT_DOUBLE_EQ(s.recording().t_s[100], 3.99);
  ASSERT_EQ(s.sourceGaps().size(), 1u);
  EXPECT_FALSE(s.sourceGaps()[0].clock_restarted);
  EXPECT_NEAR(s.sourceGaps()[0].to_s - s.sourceGaps()[0].from_s, 3.0, 1e-9);
  EXPECT_EQ(s.timing().droppedSamples(), 299);  // the device's clock shows them missing
  // A clock far off the wall clock (a jump of an hour after 3 s) is not believed.
  s.sourceLost("udp 0.0.0.0:5005", "lost", 1.0);
  s.sourceReturned(3.0);
  ASSERT_TRUE(s.push(samples(3600.0, 5)).has_value());
  EXPECT_NEAR(s.recording().t_s[150], s.recording().t_s[149] + 3.0, 1e-9);
  EXPECT_TRUE(s.sourceGaps()[1].clock_restarted);
}

}  // namespace
