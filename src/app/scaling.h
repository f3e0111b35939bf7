// Cost against scene size (`sbv scaling`, docs/run-time-vs-error.md):
// the exact reference and the renderer timed on generated scenes along
// three axes (particle count, pixels, triangles), with peak memory per
// point and the exponent of a power law fitted to each curve. The scenes
// of the particle axis have no meshes and those of the triangle axis no
// particles, so each shows what the other costs when a scene lacks it:
// nothing (no triangle BVH, no particle query).
#pragma once

#include <sbv/scene/scene.h>
#include <sbv/util/progress.h>

#include <nlohmann/json.hpp>

#include <functional>
#include <string>
#include <vector>

namespace sbv {

// One axis of the study: one row of the table in scaling.cpp.
struct ScalingAxis {
  const char* name;  // "particles", "pixels", "triangles"
  const char* help;
  std::vector<double> sizes;        // the full study
  std::vector<double> quick_sizes;  // --quick: the smaller sizes only
  Scene (*scene)(double size);      // the generated scene of one point
  int (*side)(double size);         // its square image side
};
const std::vector<ScalingAxis>& scaling_axes();
const ScalingAxis* find_scaling_axis(const std::string& name);
std::string scaling_axis_names();

struct ScalingOptions {
  std::vector<std::string> axes;  // empty: every axis
  bool quick = false;
  int repeats = 3;  // the renderer's timed renders after a warm-up (the median is kept); the reference is timed once
  ProgressFn progress;  // points done of all, the point
};

// The study as scaling.json (schema "sbv-scaling/1"). Throws sbv::Error for
// an unknown axis or repeats < 1.
nlohmann::json run_scaling(const ScalingOptions& opt);

// The exponent b of y = a x^b fitted by least squares to (log x, log y)
// over the points with x, y > 0; NaN with fewer than two.
double fitted_exponent(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace sbv
