// Thresholds from a run (`sbv baseline`, docs/commands.md, "Thresholds"): every
// headline value a run measured (each metric group's console columns, and
// the reference's certified bounds) becomes a gate at that value plus a
// margin, with a generated reason; an update keeps hand-written gates.
#pragma once

#include <sbv/util/api.h>

#include <sbv/app/gates.h>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace sbv {
SBV_API_BEGIN

// How far above a measured value v (below, for a value where higher is
// better) a baseline bound lies: v + max(relative |v|, absolute, ulps x
// ulp(v) in float32). Parsed from "rel=0.1,abs=1e-7,ulps=16".
struct BaselineMargin {
  double relative = 0.1;
  double absolute = 1e-7;
  double ulps = 16;
};
BaselineMargin parse_margin(const std::string& text);  // throws sbv::Error at --margin
double margin_bound(double value, bool higher_is_better, const BaselineMargin& m);

// A run's headline values: each metric group's console columns per
// method, and the reference's certified bounds, at their worst frame (as
// a gate reads them); not computed or non-finite values are left out.
struct HeadlineValue {
  std::string metric, method;
  bool higher_is_better = false;
  double value = 0.0;
};
std::vector<HeadlineValue> headline_values(const nlohmann::json& results);

// Two runs compared (`sbv diff A B`): for each headline value both
// measured, A's and B's value and whether B regressed (worse than A
// beyond `margin`, as a baseline of A would bound it), improved (A worse
// than B beyond it) or held; values only one run has are listed, and the
// options that differ. Rows: metric, method, a, b, change, status.
nlohmann::json diff_results(const nlohmann::json& a, const nlohmann::json& b, const BaselineMargin& margin);

// The reason every generated gate carries starts with this; an update
// replaces exactly those gates.
const char* baseline_reason_prefix();

// The thresholds document (version 1, "run", "thresholds") for
// `results` (a validate or check results.json): one gate per measured
// (metric, method), the run's options recorded. `previous` (a thresholds
// document, or null) is an update: its hand-written gates are kept as
// they are, and a (metric, method) they cover gets no generated gate.
// `date` is written into the reasons ("2026-12-23").
nlohmann::json make_baseline(const nlohmann::json& results, const BaselineMargin& margin, const std::string& date,
                             const nlohmann::json& previous = nullptr);

SBV_API_END
}  // namespace sbv
