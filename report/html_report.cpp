#include "html_report.h"

#include "html_util.h"

#include "util/json_path.h"

#include <cmath>
#include <map>
#include <cstdio>

namespace sbv {

using html::esc;
using html::num;

std::string html_report(const nlohmann::json& r) {
  std::string h;
  h += "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>sbv report: " + esc(r.value("scene", "")) +
       "</title>\n<style>body{font:14px/1.4 system-ui,sans-serif;margin:2em;color:#222}table{border-collapse:collapse;margin:1em 0}"
       "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f3f3f3}td.l,th.l{text-align:left}"
       ".fail{background:#fdd}.pass{background:#dfd}.bar{background:#7a5cc7;height:10px;display:inline-block}"
       "figure{display:inline-block;margin:0 1em 1em 0}figcaption{font-size:12px;color:#555}</style></head><body>\n";
  h += "<h1>sbv validation report</h1>\n<p>Scene <code>" + esc(r.value("scene", "")) + "</code>, camera <code>" +
       esc(r.value("camera", "")) + "</code>, " + num(r["size"][0]) + "&times;" + num(r["size"][1]) + " pixels, " +
       std::to_string(r["times"].size()) + " frame(s), reference density model <code>" + esc(r.value("density", "")) +
       "</code>, particle target 1/" + num(r["particle_scale"]) + ". Errors are absolute, against the exact reference; "
       "&alpha; and optical depth are dimensionless, radiance is linear scene radiance.</p>\n";
  // Gates.
  if (r.contains("gates")) {
    const bool pass = r.value("pass", true);
    h += std::string("<h2>Regression gates: ") + (pass ? "all hold" : "<span class=\"fail\">FAILED</span>") + "</h2>\n<table><tr><th class=l>metric</th><th class=l>method</th><th>value</th><th>bound</th><th class=l>result</th><th class=l>reason</th></tr>\n";
    for (const auto& g : r["gates"]) {
      const bool skipped = g.value("skipped", false), ok = g.value("pass", true);
      h += std::string("<tr class=\"") + (skipped ? "" : ok ? "pass" : "fail") + "\"><td class=l>" + esc(g.value("metric", "")) +
           "</td><td class=l>" + esc(g.value("method", "")) + "</td><td>" + num(json_get(g, "value")) + "</td><td>" +
           (g.value("kind", "max") == "max" ? "&le; " : "&ge; ") + num(g["bound"]) + "</td><td class=l>" +
           (skipped ? "not computed" : ok ? "holds" : "exceeded") + "</td><td class=l>" + esc(g.value("reason", "")) + "</td></tr>\n";
    }
    h += "</table>\n";
  }
  // Summary per method (first frame).
  h += "<h2>Summary (first frame)</h2>\n<table><tr><th class=l>method</th><th>&alpha; RMSE</th><th>&alpha; max</th><th>&tau; RMSE</th>"
       "<th>radiance PSNR (dB)</th><th>negative &alpha; fragments</th><th>coverage missed</th><th>clipping</th><th>popping</th><th>render s</th></tr>\n";
  for (auto it = r["results"].begin(); it != r["results"].end(); ++it) {
    const auto& f = it.value()["frames"][0];
    h += "<tr><td class=l>" + esc(it.key()) + "</td><td>" + num(json_get(f, "pixel.alpha.rmse")) + "</td><td>" +
         num(json_get(f, "pixel.alpha.max")) + "</td><td>" + num(json_get(f, "pixel.tau.rmse")) + "</td><td>" +
         num(json_get(f, "pixel.radiance.psnr")) + "</td><td>" + num(json_get(f, "fragment.negative_alpha")) + "</td><td>" +
         num(json_get(f, "coverage.missed_fraction")) + "</td><td>" + num(json_get(f, "clipping.score")) + "</td><td>" +
         num(json_get(it.value(), "popping.score")) + "</td><td>" + num(json_get(it.value(), "render_seconds")) + "</td></tr>\n";
  }
  h += "</table>\n";
  // Pictures.
  h += "<h2>Pictures (first frame)</h2>\n<figure><img src=\"reference.png\" alt=\"reference\"><figcaption>exact reference</figcaption></figure>\n";
  for (auto it = r["results"].begin(); it != r["results"].end(); ++it) {
    const std::string m = esc(it.key());
    h += "<div><h3>" + m + "</h3><figure><img src=\"" + m + "/render.png\" alt=\"" + m + " render\"><figcaption>" + m +
         " render</figcaption></figure><figure><img src=\"" + m + "/alpha_error.png\" alt=\"" + m +
         " alpha error\"><figcaption>|&alpha; &minus; &alpha;<sub>exact</sub>|, legend in the image</figcaption></figure></div>\n";
  }
  // The budget that adds up: one stacked bar per method (Shapley shares of
  // the alpha MSE, plus the residual), as inline SVG.
  {
    static const char* const kColours[] = {"#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948", "#b07aa1", "#ff9da7", "#9c755f"};
    std::string bars;
    std::map<std::string, int> colour_of;
    int row = 0;
    for (auto it = r["results"].begin(); it != r["results"].end(); ++it) {
      const auto& sh = json_get(it.value()["frames"][0], "budget.shapley");
      if (sh.is_null()) continue;
      const double total = sh.value("total", 0.0);
      double x = 0;
      const int y = 22 * row++;
      bars += "<text x=\"0\" y=\"" + std::to_string(y + 14) + "\" font-size=\"12\">" + esc(it.key()) + "</text>";
      auto segment = [&](const std::string& stage, double value) {
        if (!(total > 0) || !(value > 0)) return;
        if (!colour_of.count(stage)) colour_of[stage] = int(colour_of.size());
        const double w = 400.0 * value / total;
        char rect[256];
        std::snprintf(rect, sizeof rect, "<rect x=\"%.2f\" y=\"%d\" width=\"%.2f\" height=\"16\" fill=\"%s\"><title>", 140 + x, y + 2, w,
                      kColours[colour_of[stage] % 9]);
        bars += rect + esc(stage) + ": " + num(value / total) + "</title></rect>";
        x += w;
      };
      for (const auto& st : sh["stages"]) segment(st.value("stage", ""), st.value("alpha_mse", 0.0));
      segment("residual (float rounding)", sh.value("residual", 0.0));
      bars += "<text x=\"548\" y=\"" + std::to_string(y + 14) + "\" font-size=\"12\">MSE " + num(sh["total"]) + "</text>";
    }
    if (row > 0) {
      h += "<h2>Error budget that adds up (first frame)</h2>\n<p>Shapley shares of each method's &alpha; MSE: every stage's average "
           "reduction over all orders in which the stages are made exact; the shares and the residual sum to the total.</p>\n"
           "<svg id=\"budget-bars\" width=\"640\" height=\"" + std::to_string(22 * row + 4) + "\">" + bars + "</svg>\n<p>";
      for (const auto& [stage, c] : colour_of)
        h += "<span style=\"display:inline-block;width:10px;height:10px;background:" + std::string(kColours[c % 9]) + "\"></span> " +
             esc(stage) + " &nbsp; ";
      h += "</p>\n";
    }
  }
  // FLIP histograms (first frame, HDR-FLIP, error-weighted), inline SVG.
  {
    std::string plots;
    for (auto it = r["results"].begin(); it != r["results"].end(); ++it) {
      const auto& wh = json_get(it.value()["frames"][0], "flip.hdr.weighted_histogram");
      if (!wh.is_array() || wh.empty()) continue;
      double top = 0;
      for (const auto& v : wh) top = std::max(top, v.get<double>());
      std::string bars;
      for (size_t b = 0; b < wh.size(); ++b) {
        const double hgt = top > 0 ? 60.0 * wh[b].get<double>() / top : 0.0;
        char rect[160];
        std::snprintf(rect, sizeof rect, "<rect x=\"%zu\" y=\"%.2f\" width=\"9\" height=\"%.2f\" fill=\"#7a5cc7\"/>", 10 * b, 64 - hgt, hgt);
        bars += rect;
      }
      plots += "<figure><svg class=\"flip-histogram\" width=\"200\" height=\"80\">" + bars +
               "<text x=\"0\" y=\"78\" font-size=\"10\">0</text><text x=\"190\" y=\"78\" font-size=\"10\">1</text></svg><figcaption>" +
               esc(it.key()) + ": HDR-&#42763;LIP mean " + num(json_get(it.value()["frames"][0], "flip.hdr.mean")) + "</figcaption></figure>";
    }
    if (!plots.empty())
      h += "<h2>&#42763;LIP (first frame)</h2>\n<p>Error-weighted histograms of HDR-&#42763;LIP over [0, 1] (20 bins), as NVIDIA's tool "
           "shows them; the maps are <code>METHOD/flip.png</code>.</p>\n<div>" + plots + "</div>\n";
  }
  // Error budget, one stage at a time.
  bool any_budget = false;
  for (auto it = r["results"].begin(); it != r["results"].end(); ++it) {
    const auto& b = json_get(it.value()["frames"][0], "budget");
    if (b.is_null()) continue;
    if (!any_budget) {
      h += "<h2>Error budget (first frame)</h2>\n<p>Each row replaces one approximation by its exact counterpart; <em>share</em> is the "
           "fraction of the method's &alpha; RMSE that goes away. Shares need not add up to 1: stages interact.</p>\n";
      any_budget = true;
    }
    // The budget may run at a fraction of the output (--budget-scale).
    const std::string at = b.contains("size") && b["size"] != r["size"]
                               ? " at " + std::to_string(b["size"][0].get<int>()) + "&times;" + std::to_string(b["size"][1].get<int>())
                               : std::string();
    h += "<h3>" + esc(it.key()) + ": &alpha; RMSE " + num(b["alpha_rmse"]) + ", radiance RMSE " + num(b["radiance_rmse"]) + at +
         "</h3>\n<table><tr><th class=l>stage made exact</th><th>&alpha; RMSE</th><th>radiance RMSE</th><th>share</th><th class=l></th><th class=l>note</th></tr>\n";
    for (const auto& s : b["stages"]) {
      const double share = s.value("share", 0.0);
      h += "<tr><td class=l>" + esc(s.value("stage", "")) + "</td><td>" + num(s["alpha_rmse"]) + "</td><td>" + num(s["radiance_rmse"]) +
           "</td><td>" + num(s["share"]) + "</td><td class=l><span class=bar style=\"width:" +
           std::to_string(int(std::round(std::max(0.0, std::min(1.0, share)) * 200))) + "px\"></span></td><td class=l>" +
           esc(s.value("note", "")) + "</td></tr>\n";
    }
    h += "</table>\n";
  }
  const auto& rf = json_get(r, "reference.frames");
  if (rf.is_array() && !rf.empty() && rf[0].contains("density_model")) {
    h += "<h2>Method-independent stages</h2>\n<table><tr><th class=l>stage</th><th>RMSE</th><th>max</th></tr>\n<tr><td class=l>density model "
         "(article &tau;(1&minus;d/r) vs true linear falloff), &alpha;</td><td>" + num(rf[0]["density_model"]["alpha"]["rmse"]) + "</td><td>" +
         num(rf[0]["density_model"]["alpha"]["max"]) + "</td></tr>\n<tr><td class=l>compositing (sorted blend vs exact integration), radiance</td><td>" +
         num(rf[0]["compositing"]["radiance"]["rmse"]) + "</td><td>" + num(rf[0]["compositing"]["radiance"]["max"]) + "</td></tr>\n</table>\n";
  }
  h += "<p>Machine-readable: <a href=\"results.json\">results.json</a> (schema " + esc(r.value("schema", "")) + ").</p>\n</body></html>\n";
  return h;
}

}  // namespace sbv
