// Where the running code lives, for finding what is installed beside it
// (the image module, share/sbv). Internal to sbv.
#pragma once

#include <string>

namespace sbv {

// The folder of the running executable (/proc/self/exe), "." if unknown.
std::string executable_dir();

// The folder of the file that holds sbv's code: the sbv executable, or
// libsbv.so where another program links sbv's library; the path as the
// loader built it (through an RPATH such as $ORIGIN/../.., made plain).
std::string code_dir();

}  // namespace sbv
