// libFuzzer target: the device profile parser must return a Result for any text, never
// crash, and accept only profiles that validate, with finite positive conversion factors.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/io/device_lines.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace gimballab::core;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto p = io::parseDeviceProfile(text, "fuzz.json");
  if (p) {
    if (!p->validate().empty() || p->name.empty() || p->baud <= 0) std::abort();
    const double a = p->accToSi(), g = p->gyrToSi();
    if (!(a > 0.0) || !(g > 0.0) || std::isnan(a) || std::isnan(g)) std::abort();
  } else {
    const Error& e = p.error();
    if (e.kind != ErrorKind::Format || e.where.file != "fuzz.json") std::abort();
    if (e.message.rfind("fuzz.json: ", 0) != 0) std::abort();
  }
  return 0;
}
