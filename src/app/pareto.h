// Run time against error (`sbv pareto`, docs/run-time-vs-error.md):
// every configuration of a grid of renderer options (method x particle
// scale x upsampling x target storage x distance storage), each timed in
// one process at one thread count (the median over repeats after a
// warm-up) and measured against the exact reference; the Pareto front per
// error measure; the article's Fig. 5.1.8 (frame rate per particle target).
#pragma once

#include <sbv/app/validation.h>

#include <nlohmann/json.hpp>

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace sbv {

// An error measure of the sweep: one row of the table in pareto.cpp. Its
// value for a configuration is read from the validation results at `path`:
// in each frame (the mean over frames is taken) or, `method_level`, once
// per method.
struct ParetoMeasure {
  const char* name;   // the key in pareto.json, e.g. "alpha_rmse"
  const char* label;  // for plots and tables
  const char* help;
  const char* group;  // the metric group that computes it
  const char* path;   // dotted path in a frame's (or the method's) results
  bool method_level;
  bool higher_is_better;  // PSNR; the front then maximises it
  bool log_axis;          // plotted on a log scale
  int min_frames;         // frames it needs (popping: 2)
};
const std::vector<ParetoMeasure>& pareto_measures();
const ParetoMeasure* find_pareto_measure(const std::string& name);
std::string pareto_measure_names();

struct ParetoOptions {
  int camera = 0;
  std::vector<double> times{0.0};
  int width = 0, height = 0;
  std::vector<SplatMethod> methods;                   // empty: every method
  std::vector<int> scales{1, 2, 4, 8};                // particle target at 1/s
  std::vector<Upsample> upsample{Upsample::bilinear, Upsample::nearest_depth};
  std::vector<bool> target_8bit{false, true};         // particle target storage: float (false), 8 bits (true)
  std::vector<bool> distance_half{false, true};       // distance map: float32 (false), float16 (true)
  std::vector<std::string> measures;                  // empty: every measure the frames allow
  int repeats = 5;                                    // timed renders after one warm-up
  DensityModel density = density_model("article");
  ProgressFn progress;  // grid points done of all, the point, its stage
};

// The sweep as pareto.json (schema "sbv-pareto/1", report/schemas).
// Throws sbv::Error for an empty grid axis, a scale other than 1, 2, 4, 8,
// repeats < 1, or a measure the frames cannot give.
nlohmann::json run_pareto(const Scene& scene, const ParetoOptions& opt);

// Which of the points (time, error), both minimised, no other point
// beats: a point is dominated when another has time and error no larger
// and one of them smaller. Points with a non-finite coordinate are never
// on the front and dominate nothing.
std::vector<bool> pareto_front(const std::vector<std::pair<double, double>>& points);

}  // namespace sbv
