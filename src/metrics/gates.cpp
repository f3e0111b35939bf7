#include "metrics/gates.h"

#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_path.h"

#include <algorithm>
#include <cmath>

namespace sbv {

std::vector<Threshold> load_thresholds(const std::string& path) {
  const std::string text = read_file(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw Error({path, ""}, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object() || !j.contains("thresholds") || !j["thresholds"].is_array())
    throw Error({path, "/thresholds"}, "expected an object with a \"thresholds\" array");
  if (j.contains("version") && j["version"] != 1) throw Error({path, "/version"}, "expected version 1");
  std::vector<Threshold> out;
  for (size_t i = 0; i < j["thresholds"].size(); ++i) {
    const auto& t = j["thresholds"][i];
    const std::string p = "/thresholds/" + std::to_string(i);
    if (!t.is_object()) throw Error({path, p}, "expected an object");
    Threshold th;
    if (!t.contains("metric") || !t["metric"].is_string()) throw Error({path, p + "/metric"}, "expected a metric name (string)");
    th.metric = t["metric"];
    if (t.contains("method")) {
      if (!t["method"].is_string()) throw Error({path, p + "/method"}, "expected a method name or \"*\"");
      th.method = t["method"];
    }
    if (t.contains("kind")) {
      if (t["kind"] != "max" && t["kind"] != "min") throw Error({path, p + "/kind"}, "expected \"max\" or \"min\"");
      th.kind = t["kind"];
    }
    if (!t.contains("bound") || !t["bound"].is_number() || !std::isfinite(t["bound"].get<double>()))
      throw Error({path, p + "/bound"}, "expected a finite number");
    th.bound = t["bound"];
    if (!t.contains("reason") || !t["reason"].is_string() || t["reason"].get<std::string>().empty())
      throw Error({path, p + "/reason"}, "expected a one-line reason for the bound");
    th.reason = t["reason"];
    out.push_back(th);
  }
  return out;
}


nlohmann::json evaluate_gates(const nlohmann::json& results, const std::vector<Threshold>& thresholds, const std::string& file) {
  nlohmann::json gates = nlohmann::json::array();
  const auto& per_method = results["results"];
  for (size_t i = 0; i < thresholds.size(); ++i) {
    const Threshold& th = thresholds[i];
    bool any_method = false;
    for (auto it = per_method.begin(); it != per_method.end(); ++it) {
      if (th.method != "*" && th.method != it.key()) continue;
      any_method = true;
      const std::string group = th.metric.substr(0, th.metric.find('.'));
      nlohmann::json g = {{"metric", th.metric}, {"method", it.key()}, {"bound", th.bound}, {"kind", th.kind}, {"reason", th.reason}};
      const auto& computed = results["metrics"];
      if (std::find(computed.begin(), computed.end(), group) == computed.end()) {
        g["skipped"] = true;
        g["pass"] = true;
        gates.push_back(g);
        continue;
      }
      // Worst value over frames (or the method-level value).
      bool found = false;
      double worst = th.kind == "max" ? -INFINITY : INFINITY;
      nlohmann::json where = nullptr;
      auto consider = [&](const nlohmann::json& obj, const nlohmann::json& time) {
        const nlohmann::json* v = json_at(obj, th.metric);
        if (!v) return;
        found = true;
        const double x = v->is_number() ? v->get<double>() : NAN;
        const bool worse = std::isnan(x) || (th.kind == "max" ? x > worst : x < worst);
        if (worse || where.is_null()) {
          worst = std::isnan(x) ? NAN : x;
          const std::string base = th.metric.substr(0, th.metric.rfind('.'));
          const nlohmann::json* px = json_at(obj, base + ".max_pixel");
          if (!px) px = json_at(obj, base + ".pixel");
          where = {{"time", time}, {"pixel", px ? *px : nlohmann::json(nullptr)}};
        }
      };
      for (const auto& f : it.value()["frames"]) consider(f, f["time"]);
      consider(it.value(), nullptr);
      if (!found) {
        if (th.metric.rfind("popping", 0) == 0) {  // one frame: nothing to pop
          g["skipped"] = true;
          g["pass"] = true;
          gates.push_back(g);
          continue;
        }
        throw Error({file, "/thresholds/" + std::to_string(i) + "/metric"}, "unknown metric \"" + th.metric + "\" for method " + it.key());
      }
      const bool pass = !std::isnan(worst) && (th.kind == "max" ? worst <= th.bound : worst >= th.bound);
      g["value"] = std::isfinite(worst) ? nlohmann::json(worst) : nlohmann::json(std::isnan(worst) ? "nan" : (worst > 0 ? "inf" : "-inf"));
      g["pass"] = pass;
      g["worst"] = where;
      gates.push_back(g);
    }
    if (!any_method && th.method != "*") {
      gates.push_back({{"metric", th.metric}, {"method", th.method}, {"bound", th.bound}, {"kind", th.kind}, {"reason", th.reason},
                       {"skipped", true}, {"pass", true}, {"note", "method not validated in this run"}});
    }
  }
  return gates;
}

bool gates_pass(const nlohmann::json& gates) {
  for (const auto& g : gates)
    if (!g.value("pass", true)) return false;
  return true;
}

}  // namespace sbv
