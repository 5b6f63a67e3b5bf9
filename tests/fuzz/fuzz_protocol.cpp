// libFuzzer target: the protocol definition parser must return a Result for any text, never
// crash or throw; its errors are Protocol (or Format for text that is not JSON) errors naming
// the source, and a parsed protocol can be described as JSON.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "core/protocols/protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace gimballab::core;
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto p = protocols::parseProtocol(text, "fuzz.json");
  if (p) {
    (void)protocols::protocolToJson(*p).dump();
    (void)p->staticSteps();
  } else {
    const Error& e = p.error();
    if (e.kind != ErrorKind::Protocol && e.kind != ErrorKind::Format) std::abort();
    if (e.where.file != "fuzz.json" || e.message.find("fuzz.json") == std::string::npos) std::abort();
  }
  return 0;
}
