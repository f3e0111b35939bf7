// sbv's version and build id (recorded in every output and cache key).
#pragma once

#include <sbv/util/api.h>

namespace sbv {
SBV_API_BEGIN

// The CMake project's version, for example "0.1.0".
const char* sbv_version();

// Version, commit and build type, fixed when the build was configured:
// "0.1.0+g1a2b3c4d5e6f Release" ("+unknown" outside a git checkout,
// ".dirty" after the commit where tracked files were changed). Two
// builds with different ids never share a reference-cache entry or merge.
const char* sbv_build_id();

SBV_API_END
}  // namespace sbv
