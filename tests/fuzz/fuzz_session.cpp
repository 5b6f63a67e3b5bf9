// libFuzzer target: the session file reader must return a Result for any bytes, never crash,
// and hand out recordings whose tracks have the same length.
//
// The bytes are written to a scratch file (fuzz_scratch.hpp; SQLite reads files, not buffers).
// With the environment variable GIMBALLAB_FUZZ_WRITE_SEED=<path> set, the target instead writes
// a small valid session (SessionWriter: 50 samples at 100 Hz with counter and magnetometer, one
// step, one result, one note) to <path> and exits; run_fuzz.sh seeds its corpus that way.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "core/recording.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_writer.hpp"
#include "fuzz_scratch.hpp"

namespace {

namespace session = gimballab::core::session;

/// Writes the seed session to `path`; returns a process exit code.
int writeSeed(const std::string& path) {
  std::error_code ec;
  std::filesystem::remove(path, ec);
  session::SessionMeta meta;
  meta.sensor_id = "seed";
  meta.protocol = "ferraris";
  meta.rate_hz = 100.0;
  meta.values["note"] = "fuzz seed";
  session::SessionWriterParams params;
  params.durability = session::Durability::kNormal;
  params.max_block_s = 0.1;
  auto w = session::SessionWriter::create(path, meta, params);
  if (!w) {
    std::fprintf(stderr, "seed: %s\n", w.error().message.c_str());
    return 1;
  }
  gimballab::core::Recording chunk;
  chunk.rate_hz = 100.0;
  for (int i = 0; i < 50; ++i) {
    chunk.t_s.push_back(i / 100.0);
    chunk.acc_m_s2.emplace_back(0.1 * i, -0.2, 9.81);
    chunk.gyr_rad_s.emplace_back(0.01, 0.02 * i, -0.03);
    chunk.counter.push_back(static_cast<std::uint32_t>(i));
    chunk.mag_uT.emplace_back(20.0, -5.0, 40.0 + i);
  }
  session::StepRecord step;
  step.step_index = 0;
  step.step_id = "z_up";
  step.start_sample = 0;
  step.end_sample = 50;
  step.start_t_s = 0.0;
  step.end_t_s = 0.49;
  step.status = session::StepStatus::kDone;
  session::ResultRecord result;
  result.kind = "calibration";
  result.name = "ferraris";
  result.json = R"({"ok":true})";
  gimballab::core::Result<void> ok = w->appendSamples(chunk);
  if (ok) ok = w->logStep(step);
  if (ok) ok = w->addResult(result);
  if (ok) ok = w->addNote("seed note", 0.25);
  if (ok) ok = w->close();
  if (!ok) {
    std::fprintf(stderr, "seed: %s\n", ok.error().message.c_str());
    return 1;
  }
  return 0;
}

gimballab::fuzz::ScratchFile g_scratch;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  gimballab::fuzz::exitIfSeedRequested(writeSeed);
  g_scratch = gimballab::fuzz::ScratchFile(".gimbal");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  g_scratch.write(data, size);
  if (auto reader = session::SessionReader::open(g_scratch.path())) {
    (void)reader->lastStep();
    (void)reader->sampleCount();
    auto rec = reader->recording();
    if (rec && !rec->checkConsistent().empty()) std::abort();
  }
  auto rec = session::loadSessionRecording(g_scratch.path());
  if (rec && !rec->checkConsistent().empty()) std::abort();
  g_scratch.removeSidecars({"-wal", "-shm"});
  return 0;
}
