// libFuzzer target: the NilsPod Bluetooth codec (system state, sensor configuration and
// sampling-rate characteristics, streamed sample notifications) must return a Result for any
// bytes and never crash; decoded samples are finite and the tracks the same length.
//
// Input: byte 0 = length L of the configuration characteristic, then L configuration bytes,
// then the system state (4 bytes, fewer at the end), then the rest as notifications split
// every byte-1-of-the-rest bytes (so one input feeds several notifications).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "core/io/nilspod_ble_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace ble = gimballab::core::io::nilspod_ble;
  if (size == 0) return 0;
  std::span<const std::uint8_t> in(data, size);
  const std::size_t l = std::min<std::size_t>(in[0], in.size() - 1);
  const auto config = in.subspan(1, l);
  in = in.subspan(1 + l);
  const auto state = in.first(std::min<std::size_t>(4, in.size()));
  in = in.subspan(state.size());
  (void)ble::parseSystemState(state);
  (void)ble::parseSamplingRate(state);
  ble::SensorConfig cfg;
  if (auto ok = ble::parseSensorConfig(config, cfg); !ok) cfg = ble::SensorConfig{};
  if (cfg.sample_size < ble::minimumSampleSize(cfg.sensors)) std::abort();
  (void)cfg.describe();
  ble::PacketDecoder dec(cfg);
  const std::size_t piece = in.empty() ? 1 : std::max<std::size_t>(1, in[0]);
  for (std::size_t at = 0; at < in.size(); at += piece) {
    const auto rec = dec.decode(in.subspan(at, std::min(piece, in.size() - at)));
    if (!rec.checkConsistent().empty()) std::abort();
    for (std::size_t i = 0; i < rec.n(); ++i)
      if (!rec.acc_m_s2[i].allFinite() || !rec.gyr_rad_s[i].allFinite() || !std::isfinite(rec.t_s[i]))
        std::abort();
  }
  return 0;
}
