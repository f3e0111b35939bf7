#include "util/version.h"

namespace sbv {

const char* sbv_version() { return SBV_VERSION; }

}  // namespace sbv
