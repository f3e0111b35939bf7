#include <sbv/app/gates.h>

#include <sbv/app/summary.h>
#include <sbv/util/atomic_file.h>
#include <sbv/util/error.h>
#include <sbv/util/json_read.h>
#include <sbv/util/json_path.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace sbv {

namespace {

const std::set<std::string> kThresholdKeys = {"metric", "method", "kind", "bound", "warn", "above", "per", "optional", "allow_nonfinite", "reason"};
const std::set<std::string> kFileKeys = {"version", "run", "thresholds", "$schema", "description"};

std::string join(const std::set<std::string>& s) {
  std::string o;
  for (const std::string& x : s) o += (o.empty() ? "" : ", ") + x;
  return o;
}

double finite_number(const nlohmann::json& t, const char* key, const std::string& path, const std::string& p, const char* what) {
  const auto& v = t[key];
  if (!v.is_number() || !std::isfinite(v.get<double>())) throw Error({path, p + "/" + key}, std::string("expected ") + what);
  return v.get<double>();
}

bool boolean(const nlohmann::json& t, const char* key, const std::string& path, const std::string& p) {
  if (!t.contains(key)) return false;
  if (!t[key].is_boolean()) throw Error({path, p + "/" + key}, "expected true or false");
  return t[key].get<bool>();
}

Threshold parse_threshold(const nlohmann::json& t, const std::string& path, const std::string& p, const GateCatalog& cat) {
  if (!t.is_object()) throw Error({path, p}, "expected an object");
  for (auto it = t.begin(); it != t.end(); ++it)
    if (!kThresholdKeys.count(it.key())) throw Error({path, p + "/" + it.key()}, "unknown field; expected one of " + join(kThresholdKeys));
  Threshold th;
  th.pointer = p;
  if (!t.contains("metric") || !t["metric"].is_string()) throw Error({path, p + "/metric"}, "expected a metric path (string)");
  th.metric = t["metric"];
  if (t.contains("method")) {
    if (!t["method"].is_string()) throw Error({path, p + "/method"}, "expected a method name or \"*\"");
    th.method = t["method"];
    if (th.method != "*" && !cat.methods.count(th.method))
      throw Error({path, p + "/method"}, "unknown method \"" + th.method + "\"; expected \"*\" or one of " + join(cat.methods));
  }
  if (t.contains("kind")) {
    if (t["kind"] != "max" && t["kind"] != "min" && t["kind"] != "fraction")
      throw Error({path, p + "/kind"}, "expected \"max\", \"min\" or \"fraction\"");
    th.kind = t["kind"];
  }
  if (th.kind == "fraction") {
    if (!cat.fraction_stats.count(th.metric))
      throw Error({path, p + "/metric"}, "a fraction gate needs a per-pixel statistic; expected one of " + join(cat.fraction_stats));
    if (!t.contains("above")) throw Error({path, p + "/above"}, "a fraction gate needs \"above\": the per-pixel error threshold");
    th.above = finite_number(t, "above", path, p, "a finite error threshold >= 0");
    if (th.above < 0) throw Error({path, p + "/above"}, "expected a finite error threshold >= 0");
    if (t.contains("per")) {
      if (t["per"] != "percent" && t["per"] != "pixels") throw Error({path, p + "/per"}, "expected \"percent\" or \"pixels\"");
      th.per = t["per"];
    }
  } else {
    if (t.contains("above") || t.contains("per")) throw Error({path, p + "/kind"}, "\"above\" and \"per\" belong to kind \"fraction\"");
    const std::string group = th.metric.substr(0, th.metric.find('.'));
    const auto g = cat.paths.find(group);
    if (g == cat.paths.end()) {
      std::set<std::string> groups;
      for (const auto& [name, paths] : cat.paths) groups.insert(name);
      throw Error({path, p + "/metric"}, "unknown metric group \"" + group + "\"; expected one of " + join(groups));
    }
    if (!g->second.count(th.metric))
      throw Error({path, p + "/metric"}, "unknown metric \"" + th.metric + "\" (group " + group + " has " + join(g->second) + ")");
  }
  // The reference's bounds are gated as "method": "reference", and only they.
  if (cat.paths.count("bounds") && (th.method == "reference") != (th.metric.rfind("bounds.", 0) == 0))
    throw Error({path, p + "/method"}, th.method == "reference" ? "method \"reference\" gates the reference's bounds only (metric \"bounds.tau.max\" and the like)"
                                                                : "the reference's bounds are gated with \"method\": \"reference\"");
  if (t.contains("bound")) th.bound = finite_number(t, "bound", path, p, "a finite number");
  if (t.contains("warn")) th.warn = finite_number(t, "warn", path, p, "a finite number");
  if (std::isnan(th.bound) && std::isnan(th.warn)) throw Error({path, p + "/bound"}, "expected a finite number (or a \"warn\" bound)");
  if (th.kind == "fraction")
    for (double b : {th.bound, th.warn})
      if (!std::isnan(b) && (b < 0 || (th.per == "percent" && b > 100)))
        throw Error({path, p + "/bound"}, th.per == "percent" ? "expected a percentage in [0, 100]" : "expected a pixel count >= 0");
  th.optional = boolean(t, "optional", path, p);
  th.allow_nonfinite = boolean(t, "allow_nonfinite", path, p);
  if (!t.contains("reason") || !t["reason"].is_string() || t["reason"].get<std::string>().empty())
    throw Error({path, p + "/reason"}, "expected a one-line reason for the bound");
  th.reason = t["reason"];
  return th;
}

}  // namespace

ThresholdsFile load_thresholds(const std::string& path, const GateCatalog& cat) {
  const nlohmann::json j = read_json_file(path);
  if (!j.is_object() || !j.contains("thresholds") || !j["thresholds"].is_array())
    throw Error({path, "/thresholds"}, "expected an object with a \"thresholds\" array");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!kFileKeys.count(it.key())) throw Error({path, "/" + it.key()}, "unknown field; expected one of " + join(kFileKeys));
  if (j.contains("version") && j["version"] != 1) throw Error({path, "/version"}, "expected version 1");
  ThresholdsFile out;
  out.path = path;
  if (j.contains("run")) {
    const auto& r = j["run"];
    if (r.is_object()) {
      for (auto it = r.begin(); it != r.end(); ++it)
        if (it.key() != "command" && !cat.run_keys.count(it.key()))
          throw Error({path, "/run/" + it.key()}, "unknown run option; expected \"command\" or one of " + join(cat.run_keys));
      out.run = r;
    } else if (!r.is_string()) {
      throw Error({path, "/run"}, "expected the options the bounds were set for (an object) or the command (a string)");
    }
  }
  for (size_t i = 0; i < j["thresholds"].size(); ++i)
    out.thresholds.push_back(parse_threshold(j["thresholds"][i], path, "/thresholds/" + std::to_string(i), cat));
  return out;
}

Threshold parse_gate(const std::string& text, const GateCatalog& cat) {
  auto fail = [&](const std::string& why) -> Error {
    return Error({"", "gate"}, "\"" + printable(text) + "\": " + why +
                                   " (expected [METHOD:]METRIC<=BOUND, [METHOD:]METRIC>=BOUND or [METHOD:]STAT>EPS<=BOUND% / <=Npx)");
  };
  auto number = [&](const std::string& s, const char* what) {
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v)) throw fail(std::string(what) + " \"" + printable(s) + "\" is not a finite number");
    return v;
  };
  nlohmann::json t = {{"reason", "--gate " + text}};
  std::string rest = text;
  const size_t colon = rest.find(':');
  if (colon != std::string::npos) t["method"] = rest.substr(0, colon), rest = rest.substr(colon + 1);
  const size_t le = rest.find("<="), ge = rest.find(">=");
  if (le == std::string::npos && ge == std::string::npos) throw fail("no <= or >=");
  const size_t op = le != std::string::npos ? le : ge;
  std::string lhs = rest.substr(0, op), bound = rest.substr(op + 2);
  const size_t gt = lhs.find('>');
  if (gt != std::string::npos) {  // a fraction: STAT>EPS<=BOUND
    if (ge != std::string::npos && le == std::string::npos) throw fail("a fraction gate bounds the share from above: use <=");
    t["kind"] = "fraction";
    t["above"] = number(lhs.substr(gt + 1), "the error threshold");
    lhs = lhs.substr(0, gt);
    if (bound.size() > 2 && bound.compare(bound.size() - 2, 2, "px") == 0) t["per"] = "pixels", bound.pop_back(), bound.pop_back();
    else if (!bound.empty() && bound.back() == '%') bound.pop_back();
    else throw fail("a fraction's bound ends in % (of the pixels) or px (pixels)");
  } else if (op == ge) {
    t["kind"] = "min";
  }
  t["metric"] = lhs;
  t["bound"] = number(bound, "the bound");
  try {
    return parse_threshold(t, "", "", cat);
  } catch (const Error& e) {
    throw fail(e.detail());
  }
}

std::map<std::string, std::set<double>> fraction_requests(const ThresholdsFile& t) {
  std::map<std::string, std::set<double>> r;
  for (const Threshold& th : t.thresholds)
    if (th.kind == "fraction") r[th.metric].insert(th.above);
  return r;
}

namespace {

bool within(const std::string& kind, double v, double b) { return std::isnan(b) || (kind == "min" ? v >= b : v <= b); }

nlohmann::json number_or_word(double x) {
  if (std::isfinite(x)) return x;
  return std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf");
}

// The gate's value in one results object (a frame or the method level),
// and the non-finite count of its statistic; false if absent.
bool gate_value(const nlohmann::json& obj, const Threshold& th, double* value, uint64_t* nonfinite, nlohmann::json* pixel,
                nlohmann::json* nonfinite_pixel) {
  if (th.kind == "fraction") {
    const nlohmann::json* stat = json_at(obj, th.metric);
    if (!stat || !stat->contains("above")) return false;
    for (const auto& a : (*stat)["above"])
      if (a.value("epsilon", double(NAN)) == th.above) {
        *value = a.value(th.per == "pixels" ? "pixels" : "percent", double(NAN));
        *nonfinite = 0;  // non-finite pixels are counted as above
        *nonfinite_pixel = nullptr;
        *pixel = stat->value("max_pixel", nlohmann::json(nullptr));
        return true;
      }
    return false;
  }
  const nlohmann::json* v = json_at(obj, th.metric);
  if (!v) return false;
  *value = v->is_number() ? v->get<double>() : NAN;
  const std::string base = th.metric.substr(0, th.metric.rfind('.'));
  const nlohmann::json* stat = json_at(obj, base);
  *nonfinite = stat && stat->is_object() && stat->contains("nonfinite") && (*stat)["nonfinite"].is_number() ? uint64_t((*stat)["nonfinite"].get<double>()) : 0;
  *nonfinite_pixel = stat && stat->is_object() ? stat->value("nonfinite_pixel", nlohmann::json(nullptr)) : nlohmann::json(nullptr);
  const nlohmann::json* px = json_at(obj, base + ".max_pixel");
  if (!px) px = json_at(obj, base + ".pixel");
  *pixel = px ? *px : nlohmann::json(nullptr);
  return true;
}

// Why a gate on `th` for `method` has nothing to evaluate, or "".
std::string not_computed(const nlohmann::json& results, const Threshold& th, const std::string& method) {
  if (method == "reference")
    return results.contains("reference") && results["reference"].contains("bounds") ? "" : "the run has no reference bounds";
  if (!results["results"].contains(method)) return "method " + method + " was not run (--methods)";
  const std::string group = th.metric.substr(0, th.metric.find('.'));
  const auto& computed = results["metrics"];
  if (std::find(computed.begin(), computed.end(), group) == computed.end()) {
    if (group == "popping" && results["times"].size() < 2)
      return "popping needs two or more frames; this run has " + std::to_string(results["times"].size());
    return "metric group " + group + " was not computed (--metrics)";
  }
  return "";
}

}  // namespace

nlohmann::json evaluate_gates(const nlohmann::json& results, const ThresholdsFile& file) {
  nlohmann::json gates = nlohmann::json::array();
  const auto& per_method = results["results"];
  for (const Threshold& th : file.thresholds) {
    std::vector<std::string> methods;
    if (th.method == "*") {
      for (auto it = per_method.begin(); it != per_method.end(); ++it) methods.push_back(it.key());
    } else {
      methods.push_back(th.method);
    }
    for (const std::string& method : methods) {
      nlohmann::json g = {{"metric", th.metric}, {"method", method}, {"kind", th.kind}, {"bound", number_or_word(th.bound)},
                          {"reason", th.reason}, {"threshold", th.pointer}};
      if (std::isnan(th.bound)) g["bound"] = nullptr;
      if (!std::isnan(th.warn)) g["warn"] = th.warn;
      if (th.kind == "fraction") {
        g["above"] = th.above;
        g["per"] = th.per;
      }
      if (th.optional) g["optional"] = true;
      auto finish = [&](const char* status, const std::string& why) {
        g["status"] = status;
        g["pass"] = std::string(status) != "failed";
        if (!why.empty()) g["why"] = why;
        gates.push_back(g);
      };
      std::string why = not_computed(results, th, method);
      // The worst value over frames (or the method-level value).
      bool found = false;
      double worst = 0;
      uint64_t nonfinite = 0;
      nlohmann::json where = nullptr, first_nonfinite = nullptr;
      if (why.empty()) {
        const auto& mr = method == "reference" ? results["reference"] : per_method[method];
        auto consider = [&](const nlohmann::json& obj, const nlohmann::json& time) {
          double v;
          uint64_t nf;
          nlohmann::json px, nf_px;
          if (!gate_value(obj, th, &v, &nf, &px, &nf_px)) return;
          nonfinite += nf;
          if (nf > 0 && first_nonfinite.is_null()) first_nonfinite = {{"time", time}, {"pixel", nf_px}};
          const bool worse = std::isnan(v) || !found || (th.kind == "min" ? v < worst : v > worst);
          if (worse && !(found && std::isnan(worst))) {
            worst = v;
            where = {{"time", time}, {"pixel", px}};
          }
          found = true;
        };
        if (mr.contains("frames"))
          for (const auto& f : mr["frames"]) consider(f, f.value("time", nlohmann::json(nullptr)));
        consider(mr, nullptr);
        // A method-level value (popping.score) has no pixel statistic: its
        // group says where it is worst ("where": time, pixel, previous_time).
        if (found && (where.is_null() || where["time"].is_null()))
          if (const nlohmann::json* w = json_at(mr, th.metric.substr(0, th.metric.find('.')) + ".where"); w && w->is_object())
            where = *w;
        if (!found) why = "\"" + th.metric + "\" is not in this run's results for " + method + " (a channel the candidate lacks?)";
      }
      if (!why.empty()) {
        finish(th.optional ? "skipped" : "failed", th.optional ? why : "not computed: " + why);
        continue;
      }
      g["value"] = number_or_word(worst);
      g["worst"] = where;
      if (nonfinite > 0) g["nonfinite"] = nonfinite;
      if (nonfinite > 0 && !th.allow_nonfinite) {
        g["worst"] = first_nonfinite;  // where to look: the first non-finite pixel of the first frame with one
        finish("failed", std::to_string(nonfinite) + " non-finite value(s) in the statistic, the first at the pixel given (allow with \"allow_nonfinite\": true)");
      } else if (std::isnan(worst) || !within(th.kind == "fraction" ? "max" : th.kind, worst, th.bound))
        finish("failed", "");
      else if (!within(th.kind == "fraction" ? "max" : th.kind, worst, th.warn))
        finish("warned", "beyond the warning bound");
      else
        finish("held", "");
    }
  }
  return gates;
}

std::vector<std::string> run_differences(const nlohmann::json& results, const ThresholdsFile& t) {
  std::vector<std::string> out;
  if (!t.run.is_object() || !results.contains("options")) return out;
  const auto& opt = results["options"];
  for (auto it = t.run.begin(); it != t.run.end(); ++it) {
    if (it.key() == "command") continue;
    const nlohmann::json have = opt.value(it.key(), nlohmann::json(nullptr));
    // More metric groups or methods than the thresholds recorded change
    // nothing that was gated: only a missing one is a difference.
    if ((it.key() == "metrics" || it.key() == "methods") && have.is_array() && it.value().is_array() &&
        std::all_of(it.value().begin(), it.value().end(), [&](const nlohmann::json& x) { return std::find(have.begin(), have.end(), x) != have.end(); }))
      continue;
    if (have != it.value())
      out.push_back(it.key() + ": thresholds set for " + it.value().dump() + ", this run has " + have.dump());
  }
  return out;
}

GateSummary summarize(const nlohmann::json& gates) {
  GateSummary s;
  for (const auto& g : gates) {
    const std::string st = g.value("status", "failed");
    if (st == "held") ++s.held;
    else if (st == "warned") ++s.warned;
    else if (st == "skipped") ++s.skipped;
    else ++s.failed;
  }
  return s;
}

GateSummary add_verdict(nlohmann::json& results, const ThresholdsFile& thresholds) {
  results["gates"] = evaluate_gates(results, thresholds);
  results["run_differences"] = run_differences(results, thresholds);
  const GateSummary sum = summarize(results["gates"]);
  results["gate_summary"] = {{"held", sum.held}, {"failed", sum.failed}, {"warned", sum.warned}, {"skipped", sum.skipped}};
  results["pass"] = sum.failed == 0;
  return sum;
}

namespace {
std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += (static_cast<unsigned char>(c) < 0x20 && c != '\n' && c != '\t') ? '?' : c;
    }
  }
  return o;
}
}  // namespace

namespace {

std::string seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", s);
  return b;
}

// The scene's name for suites and class names: its file name without the
// extension ("ground-clip").
std::string scene_name(const nlohmann::json& results) {
  std::string s = results.value("scene", std::string("scene"));
  s = s.substr(s.find_last_of('/') == std::string::npos ? 0 : s.find_last_of('/') + 1);
  return s.substr(0, s.find_last_of('.') == std::string::npos || s.find_last_of('.') == 0 ? s.size() : s.find_last_of('.'));
}

// What a method's gates cost: its render time, or the reference's.
double method_seconds(const nlohmann::json& results, const std::string& method) {
  const nlohmann::json& r = method == "reference" ? results.value("reference", nlohmann::json::object())
                                                  : results.value("results", nlohmann::json::object()).value(method, nlohmann::json::object());
  const char* key = method == "reference" ? "seconds" : "render_seconds";
  return r.contains(key) && r[key].is_number() ? r[key].get<double>() : 0.0;
}

}  // namespace

std::string junit_xml(const nlohmann::json& results) {
  const nlohmann::json gates = results.value("gates", nlohmann::json::array());
  const std::vector<std::string> diffs = results.value("run_differences", std::vector<std::string>{});
  const std::string scene = scene_name(results);
  const GateSummary s = summarize(gates);
  // Each method's time once: on its first testcase.
  std::set<std::string> timed;
  double total = 0;
  std::string cases;
  for (const auto& g : gates) {
    const std::string method = g.value("method", ""), metric = g.value("metric", ""), kind = g.value("kind", "max");
    std::string name = metric;
    if (kind == "min") name += " min";
    if (kind == "fraction") name += " above " + short_number(g.value("above", nlohmann::json(nullptr)));
    double t = 0;
    if (timed.insert(method).second) t = method_seconds(results, method), total += t;
    cases += "  <testcase classname=\"" + xml_escape(scene + "." + method) + "\" name=\"" + xml_escape(name) + "\" time=\"" + seconds(t) + "\">\n";
    const std::string st = g.value("status", "failed");
    const std::string op = kind == "min" ? ">=" : "<=";
    const std::string bound = short_number(st == "warned" && g.contains("warn") ? g["warn"] : g.value("bound", nlohmann::json(nullptr)));
    std::string where;
    if (g.contains("worst")) {
      const auto& w = g["worst"];
      if (w.contains("time") && w["time"].is_number()) where += " at t = " + short_number(w["time"]);
      if (w.contains("pixel") && w["pixel"].is_array() && w["pixel"].size() == 2)
        where += ", pixel (" + w["pixel"][0].dump() + ", " + w["pixel"][1].dump() + ")";
    }
    const std::string value = g.contains("value") ? short_number(g["value"]) : "not computed";
    const std::string message = metric + " = " + value + ", bound " + op + " " + bound + where;
    const std::string detail = "reason: " + g.value("reason", "") + (g.contains("why") ? "\nwhy: " + g["why"].get<std::string>() : "");
    if (st == "failed")
      cases += "    <failure message=\"" + xml_escape(message) + "\" type=\"" + xml_escape(kind) + "\">" + xml_escape(message + "\n" + detail) + "</failure>\n";
    else if (st == "warned")
      cases += "    <skipped/>\n    <system-out>warning: " + xml_escape(message + "\n" + detail) + "</system-out>\n";
    else if (st == "skipped")
      cases += "    <skipped/>\n    <system-out>skipped: " + xml_escape(g.value("why", std::string("not computed")) + "\n" + detail) + "</system-out>\n";
    cases += "  </testcase>\n";
  }
  for (const std::string& d : diffs)
    cases += "  <testcase classname=\"" + xml_escape(scene + ".run") + "\" name=\"" + xml_escape(d.substr(0, d.find(':'))) +
             "\" time=\"0.000\">\n    <skipped/>\n    <system-out>warning: the run differs from the thresholds' run: " + xml_escape(d) +
             "</system-out>\n  </testcase>\n";
  const std::string tests = "tests=\"" + std::to_string(gates.size() + diffs.size()) + "\" failures=\"" + std::to_string(s.failed) + "\" errors=\"0\"";
  const std::string time = " time=\"" + seconds(total) + "\"";
  // (The XSD has no skipped count on testsuites.)
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"sbv\" " + tests + time + ">\n<testsuite name=\"" + xml_escape(scene) +
         "\" " + tests + " skipped=\"" + std::to_string(s.skipped + s.warned + int(diffs.size())) + "\"" + time + ">\n" + cases +
         "</testsuite>\n</testsuites>\n";
}

}  // namespace sbv
