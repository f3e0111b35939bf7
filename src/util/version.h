// sbv's version, from the CMake project (recorded in every output).
#pragma once

namespace sbv {

const char* sbv_version();

}  // namespace sbv
