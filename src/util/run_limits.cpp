#include <sbv/util/run_limits.h>

#include <sbv/util/error.h>

#include <cmath>
#include <cstdio>

#include <unistd.h>

namespace sbv {

void check_time(double t, const std::string& option) {
  if (!std::isfinite(t)) {
    char b[64];
    std::snprintf(b, sizeof b, "%g", t);
    throw Error({"", option}, std::string("expected a finite number, got ") + b);
  }
}

void check_times(const double* t, size_t n, const std::string& option) {
  if (n > kMaxFrames) throw Error({"", option}, "more than " + std::to_string(kMaxFrames) + " frames");
  for (size_t i = 0; i < n; ++i) check_time(t[i], option);
}

double memory_limit_bytes(double max_gib) {
  const double limit = max_gib * 1073741824.0;
  if (limit > 0) return limit;
  return 0.8 * double(::sysconf(_SC_PHYS_PAGES)) * double(::sysconf(_SC_PAGE_SIZE));
}

void check_memory(double bytes, double max_gib, const Location& where, const std::string& what) {
  const double limit = memory_limit_bytes(max_gib);
  if (bytes > limit) {
    // GiB to one decimal, or MiB where the limit is below a GiB.
    const bool mib = limit < 1073741824.0;
    const double unit = mib ? 1048576.0 : 1073741824.0;
    char msg[256];
    std::snprintf(msg, sizeof msg, "%s needs about %.1f %s, more than the limit of %.1f %s (--max-memory)", what.c_str(), bytes / unit,
                  mib ? "MiB" : "GiB", limit / unit, mib ? "MiB" : "GiB");
    throw Error(where, msg);
  }
}

}  // namespace sbv
