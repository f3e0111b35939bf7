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

// Metric groups that can be asked for (`--metrics`).
extern const char* const kMetricGroups[];  // pixel fragment coverage budget clipping popping
bool is_metric_group(const std::string& g);

struct ValidateOptions {
  int camera = 0;
  std::vector<double> times{0.0};
  int width = 0, height = 0;
  std::vector<SplatMethod> methods;
  std::set<std::string> metrics;  // empty: all
  SplatOptions base;              // particle scale, storage, upsampling, fade (method is overridden)
  DensityModel density = DensityModel::article;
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
