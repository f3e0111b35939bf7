// A gated run's verdict for CI tools (docs/commands.md, "Thresholds"): a markdown
// summary (GitHub's step summary, a pull-request comment) and a CSV of
// every gated value.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace sbv {

// The verdict, the run differences and one row per gate (failed first),
// values to 4 significant digits, the worst frame and pixel named.
std::string gates_markdown(const nlohmann::json& results);

// One row per gate: scene, method, metric, kind, bound, warn, value,
// status, worst_time, worst_x, worst_y, reason (RFC 4180; numbers to 17
// significant digits, so a value reads back as the results.json's).
std::string gates_csv(const nlohmann::json& results);

// A number to `digits` significant digits ("-" for null, "nan", "inf").
std::string short_number(const nlohmann::json& v, int digits = 4);

}  // namespace sbv
