// Regression gates: thresholds files, checked before any work, and their
// evaluation on results (docs/commands.md, "Thresholds").
#pragma once

#include <sbv/util/api.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace sbv {
SBV_API_BEGIN

// One bound. `metric` is a dotted path into a method's per-frame results
// ("pixel.alpha.rmse", "fragment.negative_alpha") or a method-level one
// ("popping.score"); `method` a method name or "*".
// kind "max": the worst frame's value (the largest) must be <= bound;
// kind "min": the worst (smallest) must be >= bound;
// kind "fraction": `metric` names a per-pixel statistic ("pixel.alpha") and
// at most `bound` percent of the pixels (or `bound` pixels, per = "pixels")
// may have an error above `above` (idiff's -failpercent / -allowfailures).
// `warn`: a second, softer bound of the same kind; beyond it the gate warns.
struct Threshold {
  std::string metric;
  std::string method = "*";
  std::string kind = "max";
  double bound = NAN;  // NaN: only a warning bound
  double warn = NAN;   // NaN: none
  double above = NAN;  // kind "fraction": the error threshold epsilon
  std::string per = "percent";  // kind "fraction": "percent" or "pixels"
  bool optional = false;         // not computed: skipped instead of failed
  bool allow_nonfinite = false;  // NaN/Inf in the statistic do not fail it
  std::string reason;
  std::string pointer;  // its JSON pointer in the file ("/thresholds/3")
};

// What a run can gate on: its method names and, per metric group, the
// dotted paths it writes (validation.h: gateable_metrics()).
struct GateCatalog {
  std::set<std::string> methods;
  std::map<std::string, std::set<std::string>> paths;  // group -> paths
  std::set<std::string> fraction_stats;                 // statistics with per-pixel errors ("pixel.alpha")
  std::set<std::string> run_keys;                       // option names a thresholds file's "run" may record
};

struct ThresholdsFile {
  std::string path;
  std::vector<Threshold> thresholds;
  nlohmann::json run;  // the options the bounds were set for (an object), or null
};

// Reads and checks a thresholds file against the catalog: unknown metric
// paths, methods not in the run's table, missing reasons, wrong kinds or
// types, unknown "run" keys. Throws sbv::Error with the file and the JSON
// pointer of the bad field, before any rendering.
ThresholdsFile load_thresholds(const std::string& path, const GateCatalog& catalog);

// A gate from the command line (`--gate`, idiff's -fail / -failpercent in
// one grammar): "[METHOD:]METRIC<=BOUND" (kind max), "[METHOD:]METRIC>=BOUND"
// (min), "[METHOD:]STAT>EPS<=BOUND%" or "…<=Npx" (fraction: at most BOUND
// percent, or N pixels, above EPS). Checked as a file's gate is; its
// reason is "--gate TEXT". Throws sbv::Error at --gate.
Threshold parse_gate(const std::string& text, const GateCatalog& catalog);

// The per-pixel error thresholds the fraction gates need: statistic path
// ("pixel.alpha") -> epsilons, for the metrics to count.
std::map<std::string, std::set<double>> fraction_requests(const ThresholdsFile& t);

// Evaluates every threshold against results["results"]: one entry per
// (threshold, method) with metric, method, kind, bound, warn, reason,
// value, status ("held", "warned", "failed", "skipped") and why, and the
// worst frame and pixel where known. A gate that was not computed fails
// (status "failed", why says why) unless it is optional ("skipped"). A
// statistic with non-finite values fails unless allow_nonfinite.
nlohmann::json evaluate_gates(const nlohmann::json& results, const ThresholdsFile& thresholds);

// Options of results["options"] that differ from the thresholds' "run":
// one line each ("size: thresholds set for [256,256], run [128,128]").
// A run with more metric groups or methods than "run" records does not
// differ (what was gated is unchanged); one with fewer does.
std::vector<std::string> run_differences(const nlohmann::json& results, const ThresholdsFile& thresholds);

struct GateSummary {
  int held = 0, failed = 0, warned = 0, skipped = 0;
};
GateSummary summarize(const nlohmann::json& gates);

// The verdict on a run's results, added to them: "gates" (evaluate_gates),
// "run_differences", "gate_summary" and "pass" (no gate failed). What
// `sbv validate` and `sbv check` write to results.json and the Python
// module returns.
GateSummary add_verdict(nlohmann::json& results, const ThresholdsFile& thresholds);

// JUnit XML as CI tools read it (checked against the Jenkins JUnit XSD):
// a testsuite per scene (its file name), a testcase per gate, classname
// SCENE.METHOD and name METRIC (" min", " above EPS" for other kinds),
// each method's render time on its first testcase; a failure's message
// has the value, the bound and the worst frame and pixel; warned and
// skipped gates and run differences are <skipped/> with the text in
// <system-out>.
std::string junit_xml(const nlohmann::json& results);

SBV_API_END
}  // namespace sbv
