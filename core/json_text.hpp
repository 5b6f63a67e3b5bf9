#pragma once
/// \file json_text.hpp
/// JSON text that never throws on the strings it carries. Labels, paths, warnings and column
/// names come from files and users, and a byte sequence that is not UTF-8 (a corrupt CSV, a
/// Latin-1 file name) would make nlohmann::json::dump throw; here such bytes become U+FFFD.
#include <nlohmann/json.hpp>
#include <string>

namespace gimballab::core {

/// j.dump(indent) with invalid UTF-8 replaced instead of an exception; for nlohmann::json and
/// nlohmann::ordered_json (key order kept, as imucal files need).
template <typename Json>
std::string jsonText(const Json& j, int indent = -1) {
  return j.dump(indent, ' ', false, Json::error_handler_t::replace);
}

}  // namespace gimballab::core
