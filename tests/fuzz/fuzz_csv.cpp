// libFuzzer target: the CSV readers (every dialect, a generic column mapping) must return a
// Result for any text, never crash, and keep every track the same length.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/io/recording_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace gimballab::core::io;
  if (size == 0) return 0;
  // The first byte picks the read options, the rest is the file.
  const std::uint8_t mode = data[0];
  const std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
  (void)detectCsvDialect(text);
  CsvReadOptions o;
  if (mode & 1) o.rate_hz = 204.8;
  if (mode & 2) {
    o.from_acc_unit = (mode & 8) ? "g" : "a.u.";
    o.from_gyr_unit = (mode & 16) ? "deg/s" : "a.u.";
  }
  if (mode & 4) {
    CsvColumnMapping m;
    m.delimiter = (mode & 32) ? ';' : ',';
    m.skip_rows = (mode >> 6) & 1;
    m.has_header = (mode & 128) == 0;
    m.time = m.has_header ? "t" : "1";
    m.acc = m.has_header ? std::vector<std::string>{"ax", "ay", "az"}
                         : std::vector<std::string>{"2", "3", "4"};
    m.gyr = m.has_header ? std::vector<std::string>{"gx", "gy", "gz"}
                         : std::vector<std::string>{"5", "6", "7"};
    m.rate_hz = 100;
    o.mapping = m;
  }
  auto rec = readRecordingCsvBuffer(text, o, "fuzz.csv");
  if (rec && !rec->checkConsistent().empty()) std::abort();
  if (rec) (void)formatRecordingCsv(*rec);
  return 0;
}
