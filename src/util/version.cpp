#include <sbv/util/version.h>

namespace sbv {

const char* sbv_version() { return SBV_VERSION; }

const char* sbv_build_id() { return SBV_VERSION "+" SBV_COMMIT " " SBV_BUILD_TYPE; }

}  // namespace sbv
