#include <sbv/app/baseline.h>

#include <sbv/app/validation.h>
#include <sbv/util/error.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <utility>
#include <vector>

namespace sbv {

BaselineMargin parse_margin(const std::string& text) {
  BaselineMargin m;
  size_t a = 0;
  while (a <= text.size()) {
    size_t b = text.find(',', a);
    if (b == std::string::npos) b = text.size();
    const std::string part = text.substr(a, b - a);
    const size_t eq = part.find('=');
    char* end = nullptr;
    const std::string key = part.substr(0, eq == std::string::npos ? part.size() : eq);
    const double v = eq == std::string::npos ? NAN : std::strtod(part.c_str() + eq + 1, &end);
    if (eq == std::string::npos || end != part.c_str() + part.size() || !(v >= 0) || !std::isfinite(v))
      throw Error({"", "margin"}, "\"" + printable(part) + "\": expected rel=R,abs=A,ulps=U with numbers >= 0 (any of them)");
    if (key == "rel") m.relative = v;
    else if (key == "abs") m.absolute = v;
    else if (key == "ulps") m.ulps = v;
    else throw Error({"", "margin"}, "unknown margin \"" + printable(key) + "\": expected rel, abs or ulps");
    a = b + 1;
  }
  return m;
}

double margin_bound(double value, bool higher_is_better, const BaselineMargin& m) {
  const float f = float(value);
  const double ulp = double(std::nextafter(std::fabs(f), std::numeric_limits<float>::infinity())) - std::fabs(double(f));
  const double pad = std::max({m.relative * std::fabs(value), m.absolute, m.ulps * ulp});
  return higher_is_better ? value - pad : value + pad;
}

namespace {

// The bound with 3 significant digits, rounded away from the value (up
// for a maximum, down for a minimum), so the file reads well and the
// margin only grows.
double readable(double bound, bool higher_is_better) {
  if (bound == 0 || !std::isfinite(bound)) return bound;
  const double scale = std::pow(10.0, std::floor(std::log10(std::fabs(bound))) - 2);
  const double r = (higher_is_better ? std::floor(bound / scale) : std::ceil(bound / scale)) * scale;
  // The product may round to the wrong side of `bound` by an ulp.
  return higher_is_better ? std::min(r, bound) : std::max(r, bound);
}

}  // namespace

const char* baseline_reason_prefix() { return "baseline of "; }

namespace {

// What a baseline gates: each group's console columns (their headline
// values) for every method, and the reference's certified bounds.
struct Candidate {
  std::string metric, method;
  bool higher_is_better;
};

// Values where more is better: PSNR (the other headline values are errors).
bool higher_is_better(const std::string& path) { return path.size() >= 5 && path.compare(path.size() - 5, 5, ".psnr") == 0; }

std::vector<Candidate> candidates(const nlohmann::json& results) {
  std::vector<Candidate> out;
  const nlohmann::json& per = results.value("results", nlohmann::json::object());
  std::set<std::string> measured;
  for (const auto& g : results.value("metrics", nlohmann::json::array())) measured.insert(g.get<std::string>());
  for (auto it = per.begin(); it != per.end(); ++it)
    for (const MetricGroup& g : metric_groups()) {
      if (!measured.count(g.name)) continue;
      for (const ConsoleColumn& c : g.columns) out.push_back({c.path, it.key(), higher_is_better(c.path)});
    }
  if (results.contains("reference") && results["reference"].contains("bounds"))
    for (const char* ch : {"tau", "A", "distance"}) out.push_back({std::string("bounds.") + ch + ".max", "reference", false});
  return out;
}

bool is_check(const nlohmann::json& results) {
  return results["results"].size() == 1 && results["results"].contains("candidate");
}

std::string provenance_build(const nlohmann::json& results) {
  if (results.contains("provenance") && results["provenance"].contains("build")) return results["provenance"]["build"].get<std::string>();
  return results.value("sbv_version", std::string("an unknown build"));
}

std::string shown(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

}  // namespace

std::vector<HeadlineValue> headline_values(const nlohmann::json& results) {
  if (!results.contains("results") || !results["results"].is_object())
    throw Error({"", "results"}, "expected a results.json of sbv validate or sbv check (no \"results\" object)");
  ThresholdsFile probe;
  const std::vector<Candidate> cands = candidates(results);
  for (const Candidate& c : cands) {
    Threshold t;
    t.metric = c.metric, t.method = c.method, t.kind = c.higher_is_better ? "min" : "max";
    t.bound = c.higher_is_better ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
    t.optional = true, t.reason = "probe";
    probe.thresholds.push_back(t);
  }
  // One gate entry per threshold (each names its method).
  const nlohmann::json measured = evaluate_gates(results, probe);
  std::vector<HeadlineValue> out;
  for (size_t i = 0; i < measured.size() && i < cands.size(); ++i) {
    const nlohmann::json& g = measured[i];
    if (!g.contains("value") || !g["value"].is_number() || !std::isfinite(g["value"].get<double>())) continue;
    out.push_back({cands[i].metric, cands[i].method, cands[i].higher_is_better, g["value"].get<double>()});
  }
  return out;
}

nlohmann::json diff_results(const nlohmann::json& a, const nlohmann::json& b, const BaselineMargin& margin) {
  const std::vector<HeadlineValue> va = headline_values(a), vb = headline_values(b);
  nlohmann::json rows = nlohmann::json::array(), only = nlohmann::json::array();
  int regressed = 0, improved = 0;
  for (const HeadlineValue& x : va) {
    const auto y = std::find_if(vb.begin(), vb.end(), [&](const HeadlineValue& v) { return v.metric == x.metric && v.method == x.method; });
    if (y == vb.end()) {
      only.push_back({{"metric", x.metric}, {"method", x.method}, {"in", "a"}});
      continue;
    }
    const bool up = x.higher_is_better;
    const bool worse = up ? y->value < margin_bound(x.value, true, margin) : y->value > margin_bound(x.value, false, margin);
    const bool better = up ? x.value < margin_bound(y->value, true, margin) : x.value > margin_bound(y->value, false, margin);
    const char* status = worse ? "regressed" : better ? "improved" : "held";
    regressed += worse, improved += better && !worse;
    rows.push_back({{"metric", x.metric}, {"method", x.method}, {"a", x.value}, {"b", y->value}, {"change", y->value - x.value},
                    {"higher_is_better", up}, {"status", status}});
  }
  for (const HeadlineValue& y : vb)
    if (std::none_of(va.begin(), va.end(), [&](const HeadlineValue& v) { return v.metric == y.metric && v.method == y.method; }))
      only.push_back({{"metric", y.metric}, {"method", y.method}, {"in", "b"}});
  // The options that differ: the values are not measured the same way.
  nlohmann::json differs = nlohmann::json::array();
  const nlohmann::json oa = a.value("options", nlohmann::json::object()), ob = b.value("options", nlohmann::json::object());
  for (auto it = oa.begin(); it != oa.end(); ++it)
    if (ob.value(it.key(), nlohmann::json(nullptr)) != it.value())
      differs.push_back(it.key() + ": a has " + it.value().dump() + ", b has " + ob.value(it.key(), nlohmann::json(nullptr)).dump());
  for (auto it = ob.begin(); it != ob.end(); ++it)
    if (!oa.contains(it.key())) differs.push_back(it.key() + ": a has null, b has " + it.value().dump());
  return {{"rows", rows}, {"only_in_one", only}, {"option_differences", differs},
          {"summary", {{"compared", rows.size()}, {"regressed", regressed}, {"improved", improved}}}};
}

nlohmann::json make_baseline(const nlohmann::json& results, const BaselineMargin& margin, const std::string& date,
                             const nlohmann::json& previous) {
  // Stage 1: the worst value of each headline metric, as its gate reads it.
  const std::vector<HeadlineValue> measured = headline_values(results);
  // Stage 2: the hand-written gates an update keeps.
  nlohmann::json kept = nlohmann::json::array();
  std::set<std::pair<std::string, std::string>> covered;
  if (previous.is_object() && previous.contains("thresholds"))
    for (const auto& t : previous["thresholds"]) {
      if (t.value("reason", "").rfind(baseline_reason_prefix(), 0) == 0) continue;
      kept.push_back(t);
      covered.insert({t.value("metric", ""), t.value("method", "*")});
    }
  // Stage 3: one gate per measured, finite value not covered by hand.
  nlohmann::json gates = kept;
  const std::string build = provenance_build(results);
  for (const HeadlineValue& c : measured) {
    if (covered.count({c.metric, c.method}) || covered.count({c.metric, "*"})) continue;
    const double v = c.value;
    nlohmann::json t = {{"metric", c.metric}, {"method", c.method}, {"bound", readable(margin_bound(v, c.higher_is_better, margin), c.higher_is_better)},
                        {"reason", std::string(baseline_reason_prefix()) + build + " on " + date + ": measured " + shown(v)}};
    if (c.higher_is_better) t["kind"] = "min";
    gates.push_back(t);
  }
  // The run the bounds were set for: its command line and the options a
  // thresholds file may record (the catalog's run keys).
  nlohmann::json run = {{"command", results.value("command_line", std::string())}};
  const GateCatalog catalog = is_check(results) ? check_gate_catalog() : validate_gate_catalog();
  if (results.contains("options"))
    for (auto it = results["options"].begin(); it != results["options"].end(); ++it)
      if (catalog.run_keys.count(it.key())) run[it.key()] = it.value();
  return {{"version", 1}, {"run", run}, {"thresholds", gates}};
}

}  // namespace sbv
