// Regression gates: thresholds files and their evaluation on results.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace sbv {

// One bound: `metric` is a dotted path into a method's per-frame results
// (for example "pixel.alpha.rmse", "fragment.negative_alpha") or a
// method-level one ("popping.score"); `method` a method name or "*".
// kind "max": value <= bound must hold (worst over frames: the largest);
// kind "min": value >= bound (worst: the smallest).
struct Threshold {
  std::string metric;
  std::string method = "*";
  std::string kind = "max";
  double bound = 0.0;
  std::string reason;
};

// Reads a thresholds file (README: "Thresholds"). Throws sbv::Error with
// the file and the JSON pointer of a bad field.
std::vector<Threshold> load_thresholds(const std::string& path);

// Evaluates every threshold against results["results"]; returns one entry
// per (threshold, method): metric, method, value, bound, kind, pass,
// reason, and the worst frame and pixel where known. A metric that was not
// computed is reported with "skipped": true. An unknown metric throws.
nlohmann::json evaluate_gates(const nlohmann::json& results, const std::vector<Threshold>& thresholds, const std::string& file);

// True if no evaluated gate failed.
bool gates_pass(const nlohmann::json& gates);

}  // namespace sbv
