// libFuzzer target: the imucal section-list reader (both JSON forms) must return a Result for
// any text, never crash or throw; accepted sections can be checked and written back.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include <nlohmann/json.hpp>

#include "core/calibration/ferraris_sections.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace gimballab::core;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return 0;
  auto s = calibration::sectionsFromJson(j, "fuzz.json");
  if (s) {
    (void)s->validate(1000);
    (void)s->missing();
    auto back = calibration::sectionsFromJson(nlohmann::json::parse(calibration::sectionsToJson(*s).dump()), "back.json");
    if (!back) std::abort();
  }
  return 0;
}
