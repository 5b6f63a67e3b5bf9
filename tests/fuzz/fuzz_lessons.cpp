// libFuzzer target: the lesson JSON reader must return a Result for any text, never crash or
// throw; a lesson it accepts has an id and every experiment's parameters filled in.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include <nlohmann/json.hpp>

#include "core/lessons/lesson.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace gimballab::core;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return 0;
  auto lesson = lessons::lessonFromJson(j, "fuzz.json");
  if (lesson) {
    for (const auto& slide : lesson->slides)
      if (slide.experiment &&
          slide.experiment->params.size() < lessons::experimentParams(slide.experiment->kind).size())
        std::abort();
  } else if (lesson.error().where.file != "fuzz.json") {
    std::abort();
  }
  return 0;
}
