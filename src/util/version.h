// sbv's version, from the CMake project (recorded in every output).
#pragma once

namespace sbv {

inline const char* sbv_version() { return SBV_VERSION; }

}  // namespace sbv
