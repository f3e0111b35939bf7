// The one error type of sbv: what went wrong, and where (file and glTF
// JSON pointer, or a command-line option). Library code throws it; only
// main() turns it into an exit code.
#pragma once

#include <sbv/util/api.h>

#include <stdexcept>
#include <string>

namespace sbv {
SBV_API_BEGIN

// Where an error happened. `file` is a path as given by the user; `path` a
// JSON pointer into it (for example "/accessors/3/count") or empty.
struct Location {
  std::string file;
  std::string path;
};

// What went wrong: the input (a file, an option), an image whose size does
// not match the view it is checked against, or writing the output
// (permissions, a full disk). main() gives them different exit codes.
enum class ErrorKind { input, size, output };

class Error : public std::runtime_error {
 public:
  Error(Location where, const std::string& what, ErrorKind kind = ErrorKind::input);
  const Location& where() const { return where_; }
  // The message without the location prefix.
  const std::string& detail() const { return detail_; }
  ErrorKind kind() const { return kind_; }

 private:
  Location where_;
  std::string detail_;
  ErrorKind kind_;
};

// Formats "file: path: what" leaving out empty parts.
std::string format_error(const Location& where, const std::string& what);

// Text safe to print on a terminal: control characters (and DEL) written
// as \xNN, so a name in a file cannot move the cursor or forge a line.
std::string printable(const std::string& s);

SBV_API_END
}  // namespace sbv
