// The one dotted-path lookup into results JSON ("pixel.alpha.rmse"), used
// by the gates, the report and the console table.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace sbv {

// The value at `path` (keys separated by '.'), or nullptr where a key is
// missing or a step is not an object.
inline const nlohmann::json* json_at(const nlohmann::json& j, const std::string& path) {
  const nlohmann::json* cur = &j;
  size_t start = 0;
  for (;;) {
    const size_t dot = path.find('.', start);
    const std::string key = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!cur->is_object()) return nullptr;
    const auto it = cur->find(key);
    if (it == cur->end()) return nullptr;
    cur = &*it;
    if (dot == std::string::npos) return cur;
    start = dot + 1;
  }
}

// The same, or a null value.
inline const nlohmann::json& json_get(const nlohmann::json& j, const std::string& path) {
  static const nlohmann::json null_json;
  const nlohmann::json* v = json_at(j, path);
  return v ? *v : null_json;
}

}  // namespace sbv
