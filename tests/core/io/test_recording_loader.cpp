// Recognition by content and the loader's errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/io/recording_loader.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
using namespace gimballab::core::io;
namespace fs = std::filesystem;

namespace {
std::string temp(const std::string& name) { return gimballab::test::tempPath("loader", name); }
void spit(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}
}  // namespace

TEST(RecordingLoader, RecognisesEveryDataFileByContent) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin",
                                   "nilspod/11_2_legacy_sample/NilsPodX-8433_20190412_172203.bin",
                                   "nilspod/14_1_legacy_sample/NilsPodX-4BFA_20190611_1348.bin",
                                   "nilspod/corrupted/test_dataset_corrupted.bin",
                                   "nilspod/18_0_sample/NilsPodX-6F13_20210109_162824_data.csv",
                                   "nilspod/LICENSE-NilsPodLib-MIT", "imucal/annotated_session.csv",
                                   "imucal/example_cal.json", "broad/25_disturbed_tapping_B.hdf5");
  using gimballab::test::testData;
  EXPECT_EQ(detectFormat(testData("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin")),
            "nilspod");
  EXPECT_EQ(detectFormat(testData("nilspod/11_2_legacy_sample/NilsPodX-8433_20190412_172203.bin")),
            "nilspod");
  EXPECT_EQ(detectFormat(testData("nilspod/corrupted/test_dataset_corrupted.bin")), "nilspod");
  EXPECT_EQ(detectFormat(testData("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824_data.csv")),
            "csv");
  EXPECT_EQ(detectFormat(testData("imucal/annotated_session.csv")), "csv");
  EXPECT_EQ(detectFormat(testData("broad/25_disturbed_tapping_B.hdf5")), "hdf5-broad");
  EXPECT_EQ(detectFormat(testData("imucal/example_cal.json")).rfind("unknown: a text file", 0), 0u);
  EXPECT_EQ(detectFormat(testData("nilspod/LICENSE-NilsPodLib-MIT")).rfind("unknown: ", 0), 0u);

  // A NilsPod file renamed to .csv is still a NilsPod file.
  const std::string renamed = temp("renamed.csv");
  fs::copy_file(testData("nilspod/14_1_legacy_sample/NilsPodX-4BFA_20190611_1348.bin"), renamed,
                fs::copy_options::overwrite_existing);
  auto r = loadRecording(renamed);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->format, "nilspod");
  EXPECT_EQ(r->metadata.at("firmware"), "0.14.1");
  fs::remove(renamed);
}

TEST(RecordingLoader, OptionsReachTheCsvReader) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/annotated_session.csv");
  LoadOptions o;
  auto no = loadRecording(gimballab::test::testData("imucal/annotated_session.csv"), o);
  ASSERT_FALSE(no);
  EXPECT_EQ(no.error().kind, gimballab::core::ErrorKind::Units);
  auto u = parseFromUnits("a.u.,a.u.");
  ASSERT_TRUE(u);
  u->rate_hz = 204.8;
  auto yes = loadRecording(gimballab::test::testData("imucal/annotated_session.csv"), *u);
  ASSERT_TRUE(yes) << yes.error().message;
  EXPECT_EQ(yes->units.acc, "a.u.");
  EXPECT_FALSE(parseFromUnits("a.u."));
  EXPECT_FALSE(parseFromUnits("a,b,c"));
}

TEST(RecordingLoader, ForeignEmptyAndSessionFiles) {
  const std::string empty = temp("empty.bin"), foreign = temp("foreign.png"),
                    session = temp("s.gimbal");
  spit(empty, "");
  spit(foreign, std::string("\x89PNG\r\n\x1a\n", 8) + std::string(200, '\x01'));
  spit(session, std::string("SQLite format 3\0", 16) + std::string(100, '\0'));
  auto r = loadRecording(empty);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, empty + ": not a recognised recording: empty file (0 bytes)");
  r = loadRecording(foreign);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("not a recognised recording: no HDF5 or SQLite signature"),
            std::string::npos)
      << r.error().message;
  EXPECT_EQ(detectFormat(session), "session");
  r = loadRecording(session);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("session files are read through core/session"),
            std::string::npos);
  // The session module's hook.
  setSessionRecordingLoader([](const std::string& p) -> Result<Recording> {
    Recording rec;
    rec.format = "session";
    rec.source_path = p;
    return rec;
  });
  r = loadRecording(session);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->format, "session");
  setSessionRecordingLoader({});
  EXPECT_FALSE(loadRecording(session));
  r = loadRecording(temp("missing.bin"));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("file not found"), std::string::npos);
  for (const auto& p : {empty, foreign, session}) fs::remove(p);
}
