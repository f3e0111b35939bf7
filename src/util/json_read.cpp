#include <sbv/util/json_read.h>

#include <sbv/util/atomic_file.h>
#include <sbv/util/error.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>
#include <vector>

namespace sbv {

std::string json_pointer_append(const std::string& parent, const std::string& key) {
  std::string out = parent + "/";
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

std::string line_column(const char* text, size_t size, size_t at) {
  at = std::min(at, size);
  size_t line = 1, col = 1;
  for (size_t i = 0; i < at; ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(col);
}

namespace {

// The first pass: nlohmann's SAX events, checked. The reader stops at the
// first problem, which `error` then holds with its location.
class Checker {
 public:
  using json = nlohmann::json;
  Checker(const char* text, size_t size, const std::string& file, const JsonLimits& limits)
      : text_(text), size_(size), file_(file), limits_(limits) {}

  bool null() { return value(); }
  bool boolean(bool) { return value(); }
  bool number_integer(json::number_integer_t) { return value(); }
  bool number_unsigned(json::number_unsigned_t) { return value(); }
  bool number_float(json::number_float_t v, const std::string& s) {
    if (!std::isfinite(v)) return fail(here(), "the number " + s.substr(0, 40) + " is outside the range of a double");
    return value();
  }
  bool string(json::string_t&) { return value(); }
  bool binary(json::binary_t&) { return value(); }
  bool start_object(std::size_t) { return open(true); }
  bool start_array(std::size_t) { return open(false); }
  bool end_object() { return close(); }
  bool end_array() { return close(); }
  bool key(json::string_t& k) {
    Level& l = stack_.back();
    if (!l.keys.insert(k).second)
      return fail(json_pointer_append(pointer_of(stack_.size() - 1), k),
                  "the key \"" + printable(k.substr(0, 80)) + "\" is given twice in one object (which one counts is undefined)");
    l.key = k;
    return true;
  }
  bool parse_error(std::size_t position, const std::string& last_token, const nlohmann::detail::exception& ex) {
    // nlohmann's text: "[json.exception.parse_error.101] parse error at line
    // L, column C: WHAT"; keep WHAT and say where in sbv's words.
    std::string what = ex.what();
    if (what.rfind("[json.exception.", 0) == 0 && what.find("] ") != std::string::npos) what = what.substr(what.find("] ") + 2);
    if (what.rfind("parse error", 0) == 0 && what.find(": ") != std::string::npos) what = what.substr(what.find(": ") + 2);
    if (what.rfind("number overflow", 0) == 0) what = "a number outside the range of a double (" + what + ")";
    // The position is just past the character that failed; a number is
    // shown from its first digit.
    (void)last_token;
    size_t at = position > 0 ? std::min(position - 1, size_) : 0;
    auto in_number = [&](size_t i) { return i < size_ && std::strchr("0123456789+-.eE", text_[i]) && text_[i] != '\0'; };
    if (in_number(at))
      while (at > 0 && in_number(at - 1)) --at;
    return fail("", line_column(text_, size_, at) + ": " + what);
  }

  bool failed() const { return failed_; }
  Error error() const { return Error({file_, where_}, what_); }

 private:
  struct Level {
    bool object;
    size_t index = 0;  // arrays: the next element's index
    std::string key;   // objects: the current key
    std::set<std::string> keys;
  };

  // The pointer of the value that level `n` (0: the root's container) is at.
  std::string pointer_of(size_t n) const {
    std::string p;
    for (size_t i = 0; i < n; ++i) {
      const Level& l = stack_[i];
      p = l.object ? json_pointer_append(p, l.key) : p + "/" + std::to_string(l.index);
    }
    return p;
  }
  std::string here() const { return pointer_of(stack_.size()); }

  bool value() {
    if (!stack_.empty() && !stack_.back().object) ++stack_.back().index;
    return true;
  }
  bool open(bool object) {
    if (int(stack_.size()) >= limits_.max_depth)
      return fail(here(), "nests deeper than sbv's limit of " + std::to_string(limits_.max_depth) + " levels");
    stack_.push_back(Level{object, 0, {}, {}});
    return true;
  }
  bool close() {
    stack_.pop_back();
    return value();
  }
  bool fail(const std::string& where, const std::string& what) {
    failed_ = true;
    where_ = where;
    what_ = what;
    return false;
  }

  const char* text_;
  size_t size_;
  std::string file_;
  JsonLimits limits_;
  std::vector<Level> stack_;
  bool failed_ = false;
  std::string where_, what_;
};

const char* type_word(const nlohmann::json& v) {
  switch (v.type()) {
    case nlohmann::json::value_t::null: return "null";
    case nlohmann::json::value_t::boolean: return "a boolean";
    case nlohmann::json::value_t::string: return "a string";
    case nlohmann::json::value_t::array: return "an array";
    case nlohmann::json::value_t::object: return "an object";
    case nlohmann::json::value_t::discarded: return "nothing";
    default: return "a number";
  }
}

[[noreturn]] void wrong_type(const nlohmann::json& v, const std::string& file, const std::string& pointer, const char* expected) {
  throw Error({file, pointer}, std::string("expected ") + expected + ", got " + type_word(v));
}

}  // namespace

nlohmann::json parse_json(const char* text, size_t size, const std::string& file, const JsonLimits& limits) {
  if (size > limits.max_bytes)
    throw Error({file, ""}, "the file holds " + std::to_string(size) + " bytes, more than sbv reads as JSON (" +
                                std::to_string(limits.max_bytes) + ")");
  Checker check(text, size, file, limits);
  const bool ok = nlohmann::json::sax_parse(text, text + size, &check, nlohmann::json::input_format_t::json, false);
  if (!ok || check.failed()) {
    if (check.failed()) throw check.error();
    throw Error({file, ""}, "not JSON");
  }
  // The second pass builds the document, which the first proved sound.
  nlohmann::json j = nlohmann::json::parse(text, text + size, nullptr, false);
  if (j.is_discarded()) throw Error({file, ""}, "not JSON");
  return j;
}

nlohmann::json read_json_file(const std::string& path, const JsonLimits& limits) {
  const std::string text = read_input_file(path, limits.max_bytes);
  return parse_json(text, path, limits);
}

const nlohmann::json& json_pointer_at(const nlohmann::json& j, const std::string& file, const std::string& pointer) {
  const nlohmann::json* v = &j;
  size_t at = 0;
  std::string walked;
  while (at < pointer.size()) {
    const size_t next = pointer.find('/', at + 1);
    std::string token = pointer.substr(at + 1, next == std::string::npos ? std::string::npos : next - at - 1);
    for (size_t k; (k = token.find("~1")) != std::string::npos;) token.replace(k, 2, "/");
    for (size_t k; (k = token.find("~0")) != std::string::npos;) token.replace(k, 2, "~");
    if (v->is_object()) {
      const auto it = v->find(token);
      if (it == v->end()) throw Error({file, json_pointer_append(walked, token)}, "missing");
      v = &*it;
      walked = json_pointer_append(walked, token);
    } else if (v->is_array()) {
      char* end = nullptr;
      const unsigned long i = std::strtoul(token.c_str(), &end, 10);
      if (token.empty() || *end || i >= v->size()) throw Error({file, walked + "/" + token}, "missing");
      v = &(*v)[i];
      walked += "/" + token;
    } else {
      wrong_type(*v, file, walked, "an object or an array");
    }
    at = next == std::string::npos ? pointer.size() : next;
  }
  return *v;
}

double json_number(const nlohmann::json& v, const std::string& file, const std::string& pointer) {
  if (!v.is_number()) wrong_type(v, file, pointer, "a number");
  return v.get<double>();
}

int json_int(const nlohmann::json& v, const std::string& file, const std::string& pointer) {
  if (!v.is_number_integer()) wrong_type(v, file, pointer, "an integer");
  const int64_t i = v.get<int64_t>();
  if (i < INT32_MIN || i > INT32_MAX) throw Error({file, pointer}, "expected an integer of at most 10 digits");
  return int(i);
}

const std::string& json_string(const nlohmann::json& v, const std::string& file, const std::string& pointer) {
  if (!v.is_string()) wrong_type(v, file, pointer, "a string");
  return v.get_ref<const std::string&>();
}

const nlohmann::json& json_array(const nlohmann::json& v, const std::string& file, const std::string& pointer) {
  if (!v.is_array()) wrong_type(v, file, pointer, "an array");
  return v;
}

const nlohmann::json& json_object(const nlohmann::json& v, const std::string& file, const std::string& pointer) {
  if (!v.is_object()) wrong_type(v, file, pointer, "an object");
  return v;
}

}  // namespace sbv
