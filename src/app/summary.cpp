#include <sbv/app/summary.h>

#include <algorithm>
#include <cstdio>
#include <vector>

namespace sbv {

std::string short_number(const nlohmann::json& v, int digits) {
  if (v.is_string()) return v.get<std::string>();
  if (!v.is_number()) return "-";
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", digits, v.get<double>());
  return b;
}

namespace {

int rank(const nlohmann::json& g) {
  const std::string st = g.value("status", "failed");
  return st == "failed" ? 0 : st == "warned" ? 1 : st == "held" ? 2 : 3;
}

// The gates, failed first, then warned, held, skipped (stable).
std::vector<const nlohmann::json*> ordered(const nlohmann::json& results) {
  std::vector<const nlohmann::json*> out;
  if (!results.contains("gates")) return out;
  for (const auto& g : results["gates"]) out.push_back(&g);  // pointers into results, not into a copy
  std::stable_sort(out.begin(), out.end(), [](const nlohmann::json* a, const nlohmann::json* b) { return rank(*a) < rank(*b); });
  return out;
}

std::string where(const nlohmann::json& g) {
  if (!g.contains("worst")) return "";
  const auto& w = g["worst"];
  std::string s;
  if (w.contains("time") && w["time"].is_number()) s += "t = " + short_number(w["time"], 6);
  if (w.contains("pixel") && w["pixel"].is_array() && w["pixel"].size() == 2)
    s += (s.empty() ? "" : ", ") + std::string("pixel (") + w["pixel"][0].dump() + ", " + w["pixel"][1].dump() + ")";
  return s;
}

std::string bound_text(const nlohmann::json& g) {
  const std::string k = g.value("kind", "max");
  const std::string op = k == "min" ? "≥ " : "≤ ";
  std::string b = g.contains("bound") && !g["bound"].is_null() ? op + short_number(g["bound"]) : "";
  if (k == "fraction") b += g.value("per", "percent") == "pixels" ? " px" : " %";
  if (g.contains("warn") && !g["warn"].is_null()) b += (b.empty() ? "" : ", ") + std::string("warn ") + op + short_number(g["warn"]);
  return b;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string full(const nlohmann::json& v) {
  if (v.is_null()) return "";
  if (v.is_number_integer()) return v.dump();
  return short_number(v, 17);
}

}  // namespace

std::string gates_markdown(const nlohmann::json& results) {
  const auto& s = results.value("gate_summary", nlohmann::json::object());
  const bool pass = results.value("pass", true);
  std::string m = std::string("### sbv: ") + (pass ? "pass" : "**FAIL**") + " — `" + results.value("scene", std::string()) + "`, " +
                  std::to_string(results.value("gates", nlohmann::json::array()).size()) + " gates: " + std::to_string(s.value("held", 0)) +
                  " held, " + std::to_string(s.value("failed", 0)) + " failed, " + std::to_string(s.value("warned", 0)) + " warned, " +
                  std::to_string(s.value("skipped", 0)) + " skipped\n\n";
  for (const auto& d : results.value("run_differences", nlohmann::json::array()))
    m += "> **Warning**: the run differs from the thresholds' run: " + d.get<std::string>() + "\n";
  if (!results.value("run_differences", nlohmann::json::array()).empty()) m += "\n";
  const auto gates = ordered(results);
  if (gates.empty()) return m;
  m += "| result | method | metric | value | bound | worst | reason |\n|---|---|---|---:|---|---|---|\n";
  for (const nlohmann::json* g : gates) {
    const std::string st = g->value("status", "failed");
    m += "| " + (st == "failed" ? std::string("**FAIL**") : st == "warned" ? std::string("warn") : st == "held" ? std::string("ok") : std::string("skipped")) +
         " | " + g->value("method", std::string()) + " | `" + g->value("metric", std::string()) + "` | " +
         short_number(g->value("value", nlohmann::json(nullptr))) + " | " + bound_text(*g) + " | " + where(*g) + " | " +
         g->value("reason", std::string()) + (g->contains("why") ? " (" + (*g)["why"].get<std::string>() + ")" : "") + " |\n";
  }
  return m;
}

std::string gates_csv(const nlohmann::json& results) {
  std::string c = "scene,method,metric,kind,bound,warn,value,status,worst_time,worst_x,worst_y,reason\n";
  const std::string scene = results.value("scene", std::string());
  for (const nlohmann::json* g : ordered(results)) {
    const nlohmann::json none = nullptr;
    const nlohmann::json& w = g->contains("worst") ? (*g)["worst"] : none;
    const bool px = w.is_object() && w.contains("pixel") && w["pixel"].is_array() && w["pixel"].size() == 2;
    c += csv_field(scene) + "," + csv_field(g->value("method", std::string())) + "," + csv_field(g->value("metric", std::string())) + "," +
         g->value("kind", std::string("max")) + "," + full(g->value("bound", none)) + "," + full(g->value("warn", none)) + "," +
         full(g->value("value", none)) + "," + g->value("status", std::string("failed")) + "," +
         (w.is_object() ? full(w.value("time", none)) : "") + "," + (px ? w["pixel"][0].dump() : "") + "," + (px ? w["pixel"][1].dump() : "") +
         "," + csv_field(g->value("reason", std::string())) + "\n";
  }
  return c;
}

}  // namespace sbv
