// libFuzzer target: the imucal calibration JSON reader (both format versions) must return a
// Result for any text, never crash or throw, and accept only calibrations it can write back.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include <nlohmann/json.hpp>

#include "core/calibration/calibration_info.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace gimballab::core;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return 0;
  auto cal = calibration::calibrationFromJson(j, "fuzz.json");
  if (cal) {
    if (cal->format_major != 1 && cal->format_major != 2) std::abort();
    if (cal->info.validate().empty() && !calibration::calibrationToJsonString(cal->info)) std::abort();
  } else if (cal.error().message.empty()) {
    std::abort();
  }
  return 0;
}
