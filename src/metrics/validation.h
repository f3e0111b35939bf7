// The validation pipeline behind `sbv validate` and `sbv check`: the exact
// reference once per camera and time, shared by every method; each method
// rendered and measured; the error budget; clipping and popping; results
// as JSON (schema "sbv-results/1", README) and error images.
#pragma once

#include "metrics/metrics.h"
#include "shade/volume.h"

#include <functional>
#include <map>
#include <set>
#include <string>

namespace sbv {

struct FrameRef;     // one frame's exact reference and what methods share
struct MethodFrame;  // one method's render of one frame and what derives from it
struct Sequence;     // what a method carries from frame to frame

// A column of the console summary: a dotted path into a method's first
// frame, or into its method-level results.
struct ConsoleColumn {
  const char* label;
  const char* path;
  bool method_level;
};

// A metric group (`--metrics`): one row of the registry in validation.cpp.
struct MetricGroup {
  const char* name;
  const char* help;
  int min_frames;           // frames it needs (popping: 2)
  bool needs_fragment_log;  // renders record every fragment
  void (*prepare)(FrameRef&);                                  // per frame, shared by methods; may be nullptr
  void (*frame)(MethodFrame&, Sequence&, nlohmann::json& frame_results);  // per method and frame
  void (*sequence)(const Sequence&, nlohmann::json& method_results);      // after the last frame; may be nullptr
  std::vector<ConsoleColumn> columns;
};

// Every group, in table order (the order of results.json's "metrics").
const std::vector<MetricGroup>& metric_groups();
const MetricGroup* find_metric_group(const std::string& name);  // nullptr if unknown
std::string metric_group_names();                               // "pixel, fragment, ..."

struct ValidateOptions {
  int camera = 0;
  std::vector<double> times{0.0};
  int width = 0, height = 0;
  std::vector<SplatMethod> methods;
  std::set<std::string> metrics;  // empty: all
  SplatOptions base;              // particle scale, storage, upsampling, fade (method is overridden)
  DensityModel density = density_model("article");
  std::function<void(const std::string&)> progress;
};

// Per method, what people look at: the first frame's render and errors.
struct MethodImages {
  ChannelImage render;
  ChannelImage error;  // A_error (signed), tau_error (signed), radiance_error
};

struct ValidateOutput {
  nlohmann::json results;
  ChannelImage reference;  // first frame
  std::map<std::string, MethodImages> images;
};

ValidateOutput run_validation(const Scene& scene, const ValidateOptions& opt);

// Pixel metrics of any candidate image against a reference image of the
// same size, over the channels the candidate has (A or transmittance
// required; tau, R G B, distance optional). Throws sbv::Error naming a
// missing channel or a non-finite value (`file` names the candidate).
nlohmann::json candidate_metrics(const ChannelImage& candidate, const ChannelImage& reference, const std::string& file);

// The error image of m against ref: A_error, tau_error (m - ref), radiance_error.
ChannelImage error_image(const ChannelImage& m, const ChannelImage& ref);

}  // namespace sbv
