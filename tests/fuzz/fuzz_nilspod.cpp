// libFuzzer target: the NilsPod .bin reader must return a Result for any bytes, never crash,
// and keep every track the same length.
#include <cstdint>
#include <cstdlib>
#include <span>

#include "core/io/nilspod_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace gimballab::core::io;
  const std::span<const std::uint8_t> bytes(data, size);
  (void)nilsPodImplausibility(bytes);
  (void)readNilsPodHeader(bytes, "fuzz.bin");
  auto rec = readNilsPodBuffer(bytes, "fuzz.bin");
  if (rec && !rec->checkConsistent().empty()) std::abort();
  return 0;
}
