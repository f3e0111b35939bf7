#include <sbv/util/error.h>

namespace sbv {

std::string format_error(const Location& where, const std::string& what) {
  std::string s;
  if (!where.file.empty()) s += where.file + ": ";
  if (!where.path.empty()) s += where.path + ": ";
  return s + what;
}

Error::Error(Location where, const std::string& what, ErrorKind kind)
    : std::runtime_error(format_error(where, what)), where_(std::move(where)), detail_(what), kind_(kind) {}

std::string printable(const std::string& s) {
  static const char* hex = "0123456789abcdef";
  std::string out;
  out.reserve(s.size());
  for (unsigned char c : s) {
    if (c < 0x20 || c == 0x7f) {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    } else {
      out += char(c);
    }
  }
  return out;
}

}  // namespace sbv
