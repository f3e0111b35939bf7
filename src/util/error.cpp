#include "util/error.h"

namespace sbv {

std::string format_error(const Location& where, const std::string& what) {
  std::string s;
  if (!where.file.empty()) s += where.file + ": ";
  if (!where.path.empty()) s += where.path + ": ";
  return s + what;
}

Error::Error(Location where, const std::string& what)
    : std::runtime_error(format_error(where, what)), where_(std::move(where)), detail_(what) {}

}  // namespace sbv
