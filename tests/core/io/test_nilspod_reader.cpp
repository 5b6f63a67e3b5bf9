// NilsPod .bin reader against NilsPodLib's own parse of the same files (tests/data/README.md),
// plus synthetic files of every header layout and damaged copies.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <locale>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/io/io_bench.hpp"
#include "core/io/nilspod_reader.hpp"
#include "core/io/recording_loader.hpp"
#include "core/math/rotation.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
using namespace gimballab::core::io;
namespace fs = std::filesystem;

namespace {

struct Sample {
  std::string folder, stem, true_firmware;
};

const std::vector<Sample> kSamples = {
    {"11_2_legacy_sample", "NilsPodX-8433_20190412_172203", "0.11.2"},
    {"12_0_legacy_sample", "NilsPodX-7FAD_20190430_0933", "0.12.0"},
    {"14_1_legacy_sample", "NilsPodX-4BFA_20190611_1348", "0.14.1"},
    {"18_0_sample", "NilsPodX-6F13_20210109_162824", "0.18.0"},
};

/// A file of a sample inside tests/data: its .bin (suffix ".bin") or an oracle ("_data.csv").
std::string sampleRel(const Sample& s, const std::string& suffix) {
  return "nilspod/" + s.folder + "/" + s.stem + suffix;
}
std::string binPath(const Sample& s) { return gimballab::test::testData(sampleRel(s, ".bin")); }

std::vector<std::uint8_t> readBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

void writeBytes(const std::string& path, const std::vector<std::uint8_t>& b, std::size_t n) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(b.data()),
          static_cast<std::streamsize>(std::min(n, b.size())));
}

/// The oracle CSV, parsed independently of core/io (iostreams in the classic locale).
struct Oracle {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
};
Oracle readOracle(const std::string& path) {
  Oracle o;
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) o.columns.push_back(c);
  while (std::getline(f, line)) {
    if (line.empty()) continue;
    std::stringstream ls(line);
    ls.imbue(std::locale::classic());
    std::vector<double> r;
    for (std::string c; std::getline(ls, c, ',');) r.push_back(std::stod(c));
    o.rows.push_back(r);
  }
  return o;
}

bool near(double a, double b) {
  return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b)) + 1e-12;
}

/// The first warning whose message contains `needle`, or nullptr.
const Warning* warningWith(const Recording& r, const std::string& needle) {
  for (const auto& w : r.warnings)
    if (w.message.find(needle) != std::string::npos) return &w;
  return nullptr;
}

bool anyWarningHas(const Recording& r, const std::string& needle) {
  return warningWith(r, needle) != nullptr;
}

std::string tempDir() {
  const fs::path d =
      fs::temp_directory_path() / ("gimballab_io_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d.string();
}

}  // namespace

class NilsPodSample : public ::testing::TestWithParam<Sample> {};

TEST_P(NilsPodSample, DataEqualsNilsPodLibParse) {
  const Sample& s = GetParam();
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA(sampleRel(s, ".bin"), sampleRel(s, "_data.csv"));
  auto rec = readNilsPod(binPath(s));
  ASSERT_TRUE(rec) << rec.error().message;
  EXPECT_EQ(rec->checkConsistent(), "");
  const Oracle o = readOracle(gimballab::test::testData(sampleRel(s, "_data.csv")));
  ASSERT_EQ(rec->n(), o.rows.size());
  ASSERT_GE(o.columns.size(), 7u);
  std::size_t checked = 0;
  for (std::size_t i = 0; i < rec->n(); ++i) {
    const auto& row = o.rows[i];
    for (std::size_t c = 0; c < o.columns.size(); ++c) {
      const std::string& name = o.columns[c];
      double mine = std::nan("");
      const int ax = name.back() - 'x';
      if (name == "t")
        mine = rec->t_s[i];
      else if (name.rfind("gyr_", 0) == 0)
        mine = rec->gyr_rad_s[i][ax] * math::kDegPerRad;  // oracle in deg/s
      else if (name.rfind("acc_", 0) == 0)
        mine = rec->acc_m_s2[i][ax];
      else if (name.rfind("mag_", 0) == 0)
        mine = rec->mag_uT[i][ax];
      else
        mine = rec->extra.at(name)[i];
      ASSERT_TRUE(near(mine, row[c]))
          << s.folder << " sample " << i << " column " << name << ": " << mine << " vs " << row[c];
      ++checked;
    }
  }
  EXPECT_EQ(checked, rec->n() * o.columns.size());
}

TEST_P(NilsPodSample, HeaderEqualsNilsPodLibHeader) {
  const Sample& s = GetParam();
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA(sampleRel(s, ".bin"), sampleRel(s, "_header.json"));
  const auto bytes = readBytes(binPath(s));
  auto h = readNilsPodHeader(bytes, binPath(s));
  ASSERT_TRUE(h) << h.error().message;
  std::ifstream jf(gimballab::test::testData(sampleRel(s, "_header.json")));
  const auto j = nlohmann::json::parse(jf);
  EXPECT_EQ(h->sample_size, j["sample_size"].get<int>());
  EXPECT_EQ(h->enabled_sensors, j["enabled_sensors"].get<std::vector<std::string>>());
  EXPECT_DOUBLE_EQ(h->sampling_rate_hz, j["sampling_rate_hz"].get<double>());
  EXPECT_EQ(h->session_termination, j["session_termination"].get<std::string>());
  EXPECT_EQ(h->sync_role, j["sync_role"].get<std::string>());
  EXPECT_DOUBLE_EQ(h->sync_distance_ms, j["sync_distance_ms"].get<double>());
  EXPECT_DOUBLE_EQ(h->acc_range_g, j["acc_range_g"].get<double>());
  EXPECT_DOUBLE_EQ(h->gyro_range_dps, j["gyro_range_dps"].get<double>());
  EXPECT_EQ(h->sensor_position, j["sensor_position"].get<std::string>());
  EXPECT_EQ(h->motion_interrupt_enabled, j["motion_interrupt_enabled"].get<bool>());
  EXPECT_EQ(h->dock_mode_enabled, j["dock_mode_enabled"].get<bool>());
  const auto meta = j["custom_meta_data"].get<std::vector<double>>();
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(h->custom_meta_data[k], meta[k]);
  }
  EXPECT_EQ(h->utc_start, j["utc_start"].get<std::uint32_t>());
  EXPECT_EQ(h->utc_stop, j["utc_stop"].get<std::uint32_t>());
  EXPECT_EQ(h->n_samples, j["n_samples"].get<std::uint32_t>());
  EXPECT_EQ(h->sync_index_start, j["sync_index_start"].get<std::uint32_t>());
  EXPECT_EQ(h->sync_index_stop, j["sync_index_stop"].get<std::uint32_t>());
  EXPECT_EQ(h->mac_address, j["mac_address"].get<std::string>());
  EXPECT_EQ(h->sync_address, j["sync_address"].get<std::string>());
  EXPECT_EQ(h->sync_channel, j["sync_channel"].get<int>());
  // NilsPodLib reports converted legacy files as 0.17.255; the .bin holds the true version.
  EXPECT_EQ(h->version_firmware, s.true_firmware);
  const std::string oracle_fw = j["version_firmware"].get<std::string>();
  if (oracle_fw != "v0.17.255") {
    EXPECT_EQ("v" + h->version_firmware, oracle_fw);
  }
  if (h->layout != NilsPodLayout::kV0_11) {
    EXPECT_EQ(h->version_hardware, j["version_hardware"].get<std::string>());
  }
  // The sensor id is the last two MAC bytes, also in the file name (NilsPodX-8433_...).
  std::string id = s.stem.substr(9, 4);
  for (char& ch : id) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  EXPECT_EQ(h->sensor_id, id);
}

INSTANTIATE_TEST_SUITE_P(AllSamples, NilsPodSample, ::testing::ValuesIn(kSamples),
                         [](const auto& tp) { return tp.param.folder; });

TEST(NilsPodReader, MetadataAndWarnings) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA(sampleRel(kSamples[0], ".bin"), sampleRel(kSamples[1], ".bin"),
                                   sampleRel(kSamples[3], ".bin"));
  auto r18 = readNilsPod(binPath(kSamples[3]));
  ASSERT_TRUE(r18);
  EXPECT_EQ(r18->format, "nilspod");
  EXPECT_EQ(r18->sensor_id, "6f13");
  EXPECT_EQ(r18->metadata.at("firmware"), "0.18.0");
  EXPECT_EQ(r18->start_time_utc, "2021-01-09T15:28:24Z");  // 16:28:24 Berlin (file name)
  EXPECT_EQ(r18->metadata.at("start_time_utc"), r18->start_time_utc);  // also shown
  EXPECT_EQ(r18->metadata.at("acc_range_g"), "16");
  EXPECT_DOUBLE_EQ(r18->rate_hz, 102.4);
  EXPECT_TRUE(r18->warnings.empty());
  EXPECT_EQ(r18->counter.front(), 5704090u);
  // The first sample's time for aligning a step log: midnight + counter / rate, next to the
  // header's start second (1610206104 = 2021-01-09T15:28:24Z).
  ASSERT_TRUE(r18->first_sample_unix_s.has_value());
  EXPECT_NEAR(*r18->first_sample_unix_s, 1610206104.0, 1.0);
  EXPECT_NEAR(*r18->first_sample_unix_s, 1610150400.0 + 5704090 / 102.4, 1e-6);
  EXPECT_EQ(r18->metadata.count("first_sample_unix_s"), 0u);  // a typed member, not text
  EXPECT_TRUE(r18->units.isSi());

  // 0.11.2: file ends mid-sample, and holds fewer samples than the header says.
  auto r11 = readNilsPod(binPath(kSamples[0]));
  ASSERT_TRUE(r11);
  EXPECT_TRUE(anyWarningHas(*r11, "partial sample (3 of 16 bytes)"));
  EXPECT_TRUE(anyWarningHas(*r11, "header says 2859 samples, the file holds 2818"));
  EXPECT_EQ(r11->start_time_utc, "2019-04-12T15:22:03Z");

  // 0.12.0: 7 stale samples past the header count (counter goes back) are dropped, with a warning.
  auto r12 = readNilsPod(binPath(kSamples[1]));
  ASSERT_TRUE(r12);
  EXPECT_EQ(r12->n(), 9597u);
  EXPECT_TRUE(anyWarningHas(*r12, "5578518 -> 5578263"));
  EXPECT_TRUE(anyWarningHas(*r12, "partial sample (4 of 16 bytes)"));
}

TEST(NilsPodReader, CorruptedCounterGivesWarningNotCrash) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("nilspod/corrupted/test_dataset_corrupted.bin",
                                   sampleRel(kSamples[3], ".bin"));
  const std::string path =
      gimballab::test::testData("nilspod/corrupted/test_dataset_corrupted.bin");
  auto bad = readNilsPod(path);
  ASSERT_TRUE(bad) << bad.error().message;
  auto good = readNilsPod(binPath(kSamples[3]));
  ASSERT_TRUE(good);
  ASSERT_EQ(bad->n(), good->n());
  ASSERT_FALSE(bad->warnings.empty());
  EXPECT_TRUE(anyWarningHas(*bad, "samples 35-51")) << bad->warnings.front().message;
  EXPECT_TRUE(anyWarningHas(*bad, "no samples lost"));
  // The damaged run is one warning of kind SamplesLost at its first sample.
  const Warning* run = warningWith(*bad, "samples 35-51");
  ASSERT_NE(run, nullptr);
  EXPECT_EQ(run->kind, WarningKind::SamplesLost);
  EXPECT_EQ(run->where.file, path);
  EXPECT_EQ(run->where.line, 35u);
  EXPECT_EQ(run->where.field, "counter");
  EXPECT_EQ(bad->warnings.size(), 1u);
  EXPECT_EQ(bad->metadata.at("corrupted_counter_samples"), "17");
  EXPECT_EQ(bad->metadata.at("lost_samples"), "0");
  // Times are interpolated over the damaged run, so they equal the intact file's times.
  for (std::size_t i = 0; i < bad->n(); ++i) ASSERT_DOUBLE_EQ(bad->t_s[i], good->t_s[i]) << i;
  // Samples outside the damaged byte range are identical.
  for (std::size_t i : {0u, 34u, 53u, 634u}) {
    EXPECT_EQ(bad->acc_m_s2[i], good->acc_m_s2[i]) << i;
  }
}

TEST(NilsPodReader, CounterJumpReportsLostSampleIndices) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA(sampleRel(kSamples[2], ".bin"));
  auto bytes = readBytes(binPath(kSamples[2]));  // 0.14.1, 16-byte samples, counter LE at +12
  for (std::size_t i = 100; i < 1318; ++i) {
    std::uint8_t* p = bytes.data() + 52 + i * 16 + 12;
    std::uint32_t c;
    std::memcpy(&c, p, 4);
    c += 5;
    std::memcpy(p, &c, 4);
  }
  auto rec = readNilsPodBuffer(bytes, "jump.bin");
  ASSERT_TRUE(rec) << rec.error().message;
  const Warning* jump = warningWith(*rec, "5 samples lost between samples 99 and 100");
  ASSERT_NE(jump, nullptr);
  EXPECT_EQ(jump->kind, WarningKind::SamplesLost);
  EXPECT_EQ(jump->where.file, "jump.bin");
  EXPECT_EQ(jump->where.line, 100u);
  EXPECT_EQ(rec->metadata.at("lost_samples"), "5");
  EXPECT_DOUBLE_EQ(rec->t_s[100] - rec->t_s[99], 6.0 / 204.8);
  EXPECT_EQ(rec->metadata.at("counter_jumps"), R"([{"index":100,"lost":5}])");
}

struct LayoutCase {
  const char* name;
  int major, minor;
  std::uint8_t bits;
};

class NilsPodLayouts : public ::testing::TestWithParam<LayoutCase> {};

TEST_P(NilsPodLayouts, SyntheticFileDecodesToKnownValues) {
  const LayoutCase& c = GetParam();
  SyntheticNilsPodSpec spec;
  spec.firmware_major = c.major;
  spec.firmware_minor = c.minor;
  spec.firmware_patch = c.minor == 11 ? 3 : 0;
  spec.enabled_bits = c.bits;
  spec.n_samples = 300;
  spec.acc_range_g = 8;
  spec.gyro_range_code = 4;  // 500 deg/s
  spec.counter_start = 0x01020304;
  const auto buf = makeSyntheticNilsPod(spec);
  auto rec = readNilsPodBuffer(buf, "synthetic.bin");
  ASSERT_TRUE(rec) << rec.error().message;
  ASSERT_EQ(rec->n(), 300u);
  if (c.bits & 0x02) {
    EXPECT_TRUE(rec->warnings.empty()) << rec->warnings.front().message;
  } else {
    ASSERT_EQ(rec->warnings.size(), 1u);
    EXPECT_NE(rec->warnings[0].message.find("gyroscope not enabled"), std::string::npos);
    EXPECT_EQ(rec->warnings[0].kind, WarningKind::NonFinite);
    EXPECT_EQ(rec->warnings[0].where.field, "gyr");
    EXPECT_TRUE(std::isnan(rec->gyr_rad_s[0].x()));
  }
  const bool analog8 = c.major == 0 && c.minor < 18;
  for (std::size_t i = 0; i < rec->n(); i += 37) {
    int ch = 0;
    auto raw = [&](bool u8 = false) { return syntheticNilsPodRaw(i, ch++, u8); };
    if (c.bits & 0x02)
      for (int k = 0; k < 3; ++k) {
        EXPECT_DOUBLE_EQ(rec->gyr_rad_s[i][k] * math::kDegPerRad, raw() * 500.0 / 32768.0);
      }
    for (int k = 0; k < 3; ++k) {
      EXPECT_DOUBLE_EQ(rec->acc_m_s2[i][k], raw() * 8.0 * 9.81 / 32768.0);
    }
    if (c.bits & 0x04)
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(rec->mag_uT[i][k], raw());
      }
    if (c.bits & 0x08) {
      EXPECT_DOUBLE_EQ(rec->extra.at("baro")[i], (raw() + 101325.0) / 100.0);
    }
    if (c.bits & 0x10)
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(rec->extra.at("analog_" + std::to_string(k))[i],
                  analog8 ? raw(true) : raw() + 2000);
      }
    if (c.bits & 0x20) {
      EXPECT_EQ(rec->extra.at("ecg")[i], raw() * 1000);
    }
    if (c.bits & 0x40) {
      EXPECT_EQ(rec->extra.at("ppg")[i], raw() * 1000);
    }
    if (c.bits & 0x80) {
      EXPECT_DOUBLE_EQ(rec->extra.at("temp")[i], raw() / 512.0 + 23.0);
    }
    EXPECT_EQ(rec->counter[i], 0x01020304u + i);
    EXPECT_DOUBLE_EQ(rec->t_s[i], static_cast<double>(i) / 204.8);
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllLayouts, NilsPodLayouts,
    ::testing::Values(LayoutCase{"v0_11_acc_gyro", 0, 11, 0x03},
                      LayoutCase{"v0_11_all_old", 0, 11, 0x9b}, LayoutCase{"v0_12", 0, 12, 0x03},
                      LayoutCase{"v0_13_mag", 0, 13, 0x07}, LayoutCase{"v0_14_all", 0, 14, 0xff},
                      LayoutCase{"v0_17_analog8", 0, 17, 0x13},
                      LayoutCase{"v0_18_all", 0, 18, 0xff}, LayoutCase{"v0_19", 0, 19, 0x9f},
                      LayoutCase{"dev_build", 255, 3, 0xff}, LayoutCase{"acc_only", 0, 18, 0x01}),
    [](const auto& tp) { return std::string(tp.param.name); });

TEST(NilsPodReader, DevelopmentBuildWithByteAnalog) {
  SyntheticNilsPodSpec spec;
  spec.firmware_major = 255;
  spec.enabled_bits = 0x13;
  spec.analog_bytes = 1;
  const auto buf = makeSyntheticNilsPod(spec);
  auto h = readNilsPodHeader(buf, "dev.bin");
  ASSERT_TRUE(h) << h.error().message;
  EXPECT_TRUE(h->development_build);
  EXPECT_EQ(h->analog_bytes, 1);
  auto rec = readNilsPodBuffer(buf, "dev.bin");
  ASSERT_TRUE(rec);
  EXPECT_EQ(rec->extra.at("analog_0")[5], syntheticNilsPodRaw(5, 6, true));
}

TEST(NilsPodReader, UnsupportedAndForeignInputsGiveClearErrors) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA(sampleRel(kSamples[3], ".bin"));
  auto bytes = readBytes(binPath(kSamples[3]));
  auto old = bytes;
  old[49] = 0;
  old[50] = 10;
  old[51] = 3;
  auto r = readNilsPodBuffer(old, "old.bin");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("0.10.3 is not supported (oldest supported: 0.11.2)"),
            std::string::npos);

  auto wrong_size = bytes;
  wrong_size[1] = 30;
  r = readNilsPodBuffer(wrong_size, "size.bin");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("sample size byte is 30"), std::string::npos)
      << r.error().message;

  const std::string text = "hello, this is not a sensor recording\n";
  r = readNilsPodBuffer({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()},
                        "text.txt");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("text.txt: byte 0 (header size)"), std::string::npos)
      << r.error().message;

  r = readNilsPodBuffer({}, "empty.bin");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("empty file"), std::string::npos);
}

TEST(NilsPodReader, TruncatedCopies) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA(sampleRel(kSamples[3], ".bin"));
  const auto bytes = readBytes(binPath(kSamples[3]));
  const std::string dir = tempDir();
  const std::string header_only = dir + "/header_only.bin", half = dir + "/half_header.bin",
                    mid = dir + "/mid_sample.bin", zero = dir + "/zero.bin";
  writeBytes(header_only, bytes, 52);
  writeBytes(half, bytes, 26);
  writeBytes(mid, bytes, 52 + 100 * 32 + 17);
  writeBytes(zero, bytes, 0);

  auto r = readNilsPod(header_only);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("no complete sample after the 52-byte header"),
            std::string::npos)
      << r.error().message;
  r = readNilsPod(half);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("26 bytes, shorter than the 52-byte NilsPod header"),
            std::string::npos)
      << r.error().message;
  r = readNilsPod(mid);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->n(), 100u);
  // A file cut inside its data: both warnings are of kind Truncated, at sample 100.
  for (const char* what : {"partial sample (17 of 32 bytes)", "header says 635 samples, the file holds 100"}) {
    const Warning* w = warningWith(*r, what);
    ASSERT_NE(w, nullptr) << what;
    EXPECT_EQ(w->kind, WarningKind::Truncated) << what;
    EXPECT_EQ(w->where.file, mid) << what;
    EXPECT_EQ(w->where.line, 100u) << what;
  }
  r = readNilsPod(zero);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("empty file"), std::string::npos) << r.error().message;
  r = readNilsPod(dir + "/does_not_exist.bin");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("file not found"), std::string::npos);
  fs::remove_all(dir);
}

TEST(NilsPodReader, FileAndBufferReadersAgree) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA(sampleRel(kSamples[3], ".bin"));
  const std::string path = binPath(kSamples[3]);
  auto a = readNilsPod(path);
  auto b = readNilsPodBuffer(readBytes(path), path);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->t_s, b->t_s);
  EXPECT_EQ(a->acc_m_s2, b->acc_m_s2);
  EXPECT_EQ(a->extra, b->extra);
  EXPECT_EQ(warningTexts(*a), warningTexts(*b));
  ASSERT_EQ(a->warnings.size(), b->warnings.size());
  for (std::size_t i = 0; i < a->warnings.size(); ++i) {
    EXPECT_EQ(a->warnings[i].kind, b->warnings[i].kind) << i;
    EXPECT_EQ(a->warnings[i].where.line, b->warnings[i].where.line) << i;
  }
}

TEST(NilsPodReader, PlausibilityCheckRejectsNonNilsPodBytes) {
  for (const auto& s : kSamples) GIMBALLAB_SKIP_WITHOUT_TEST_DATA(sampleRel(s, ".bin"));
  for (const auto& s : kSamples) {
    const auto b = readBytes(binPath(s));
    EXPECT_EQ(nilsPodImplausibility(b), "") << s.folder;
  }
  std::vector<std::uint8_t> zeros(100, 0);
  EXPECT_NE(nilsPodImplausibility(zeros), "");
  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  png.resize(100, 0);
  EXPECT_NE(nilsPodImplausibility(png), "");
}
