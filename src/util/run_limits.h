// The limits a run is checked against before any work, shared by the CLI
// and the Python module so that both refuse the same runs with the same
// messages (docs/bad-input.md).
#pragma once

#include <sbv/util/api.h>

#include <cstddef>
#include <string>

namespace sbv {
SBV_API_BEGIN

struct Location;

// At most this many frames (--frames, times=).
constexpr size_t kMaxFrames = 100000;

// Refuses a non-finite time at `option` ("--time": "expected a finite number, got nan").
void check_time(double t, const std::string& option);

// Refuses more than kMaxFrames times, or a non-finite one, at `option`.
void check_times(const double* t, size_t n, const std::string& option);

// The memory limit in bytes: `max_gib` GiB, or 80 % of physical memory
// where max_gib is 0.
double memory_limit_bytes(double max_gib);

// Refuses, before any work, a run estimated to need more than the limit:
// an sbv::Error at `where` (an option, or the scene file), saying `what`
// needs how much and the limit (--max-memory).
void check_memory(double bytes, double max_gib, const Location& where, const std::string& what);

// The estimates (bytes), measured on the bundled scenes with headroom: per
// pixel of the reference, of a render and of one validated method; per
// particle and per triangle of the scene, for each method rendering it.
constexpr double kReferenceBytesPerPixel = 64.0;
constexpr double kRenderBytesPerPixel = 256.0;
constexpr double kValidateBytesPerPixelMethod = 1434.0;
constexpr double kResultsBytesPerFrameMethod = 65536.0;
constexpr double kBytesPerParticle = 256.0;
constexpr double kBytesPerTriangle = 128.0;

SBV_API_END
}  // namespace sbv
