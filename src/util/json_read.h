// The one JSON reader of sbv: every JSON input (thresholds, results.json
// shards, reference-cache keys, the scene's JSON through the loader's
// preflight) is read here, so that each is refused the same way: nesting
// deeper than a limit, a key given twice in one object, a number outside
// a double's range (located by JSON pointer), a syntax error (located by
// line and column). Errors are sbv::Error of kind input; no exception of
// the JSON library leaves this file.
#pragma once

#include <sbv/util/api.h>

#include <nlohmann/json.hpp>

#include <cstddef>
#include <string>

namespace sbv {
SBV_API_BEGIN

struct JsonLimits {
  int max_depth = 128;                       // objects and arrays nested at most this deep
  size_t max_bytes = size_t(64) << 20;       // files larger than this are refused before reading
};

// Parses `text` (the contents of `file`, named in errors).
nlohmann::json parse_json(const char* text, size_t size, const std::string& file, const JsonLimits& limits = {});
inline nlohmann::json parse_json(const std::string& text, const std::string& file, const JsonLimits& limits = {}) {
  return parse_json(text.data(), text.size(), file, limits);
}

// Reads and parses a regular file (read_input_file's checks: no FIFO,
// device or folder; its size within limits.max_bytes).
nlohmann::json read_json_file(const std::string& path, const JsonLimits& limits = {});

// "line L, column C" of the byte at offset `at` of `text` (1-based, as
// editors count; columns in bytes).
std::string line_column(const char* text, size_t size, size_t at);

// The JSON pointer of `key` below `parent` ("/a" + "b/c" -> "/a/b~1c").
std::string json_pointer_append(const std::string& parent, const std::string& key);

// The value at `pointer` below the document root `j`, or an sbv::Error
// at (file, pointer) saying what was expected: the typed accessors that
// readers of sbv's own files use, so a wrong type is located, never a
// library exception.
const nlohmann::json& json_pointer_at(const nlohmann::json& j, const std::string& file, const std::string& pointer);
double json_number(const nlohmann::json& v, const std::string& file, const std::string& pointer);
int json_int(const nlohmann::json& v, const std::string& file, const std::string& pointer);
const std::string& json_string(const nlohmann::json& v, const std::string& file, const std::string& pointer);
const nlohmann::json& json_array(const nlohmann::json& v, const std::string& file, const std::string& pointer);
const nlohmann::json& json_object(const nlohmann::json& v, const std::string& file, const std::string& pointer);

SBV_API_END
}  // namespace sbv
