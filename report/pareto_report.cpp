#include "pareto_report.h"

#include "html_util.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <vector>

namespace sbv {

using html::esc;
using html::num;

namespace {

// Methods are told apart by colour (Okabe-Ito, distinguishable with the
// common colour-vision deficiencies), in grid order.
const char* const kPalette[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442"};

std::string fmt(const char* f, double x) {
  char b[64];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

// A point's short code on the plot: particle scale, then b (bilinear) or n
// (nearest-depth; a full-resolution target has no filter), then 8 (8-bit
// target) and h (float16 distance map).
std::string code(const nlohmann::json& p) {
  const int scale = p["particle_scale"].get<int>();
  std::string c = std::to_string(scale) + (scale == 1 ? "" : p["upsample"] == "bilinear" ? "b" : "n");
  if (p["target_storage"] == "8bit") c += "8";
  if (p["distance_storage"] == "float16") c += "h";
  return c;
}

const nlohmann::json* measure_row(const nlohmann::json& j, const std::string& name) {
  for (const nlohmann::json& m : j["measures"])
    if (m["name"] == name) return &m;
  return nullptr;
}

// An axis: the data range widened to whole decades (log) or to round steps.
struct Axis {
  bool log;
  double lo, hi;  // in axis units (log10 of the value when log)
  double map(double v, double a, double b) const {
    const double u = log ? std::log10(v) : v;
    return a + (std::clamp(u, lo, hi) - lo) / (hi - lo) * (b - a);
  }
};
Axis make_axis(const std::vector<double>& v, bool log) {
  double lo = INFINITY, hi = -INFINITY;
  for (double x : v) {
    if (!std::isfinite(x) || (log && !(x > 0))) continue;
    const double u = log ? std::log10(x) : x;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  if (!std::isfinite(lo)) lo = 0, hi = 1;
  if (log) {
    lo = std::floor(lo);
    hi = std::max(std::ceil(hi), lo + 1);
  } else {
    const double pad = std::max(1e-9, 0.05 * (hi - lo));
    lo -= pad, hi += pad;
    if (hi - lo < 1e-6) hi = lo + 1;
  }
  return {log, lo, hi};
}

}  // namespace

std::string pareto_svg(const nlohmann::json& j, const std::string& measure) {
  const nlohmann::json* m = measure_row(j, measure);
  if (!m) return "";
  const bool log_y = (*m)["log_axis"].get<bool>();
  const double W = 760, H = 470, L = 80, R = 20, T = 34, B = 56;
  std::vector<double> xs, ys;
  for (const nlohmann::json& p : j["points"]) {
    xs.push_back(1e3 * p["seconds"]["median"].get<double>());
    const nlohmann::json& e = p["errors"][measure];
    ys.push_back(e.is_number() ? e.get<double>() : NAN);
  }
  const Axis ax = make_axis(xs, true), ay = make_axis(ys, log_y);
  auto X = [&](double v) { return ax.map(v, L, W - R); };
  auto Y = [&](double v) { return ay.map(v, H - B, T); };
  std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + fmt("%.0f", W) + "\" height=\"" + fmt("%.0f", H) +
                  "\" viewBox=\"0 0 " + fmt("%.0f", W) + " " + fmt("%.0f", H) + "\" font-family=\"sans-serif\" font-size=\"11\" role=\"img\">\n";
  s += "<title>" + esc((*m)["label"].get<std::string>()) + " against frame time</title>\n";
  s += "<rect x=\"" + fmt("%.0f", L) + "\" y=\"" + fmt("%.0f", T) + "\" width=\"" + fmt("%.0f", W - L - R) + "\" height=\"" +
       fmt("%.0f", H - T - B) + "\" fill=\"#fff\" stroke=\"#888\"/>\n";
  // Grid and ticks: decades on log axes, five steps on a linear one.
  for (double u = ax.lo; u <= ax.hi + 1e-9; u += 1) {
    const double x = L + (u - ax.lo) / (ax.hi - ax.lo) * (W - L - R);
    s += "<line x1=\"" + fmt("%.1f", x) + "\" y1=\"" + fmt("%.0f", T) + "\" x2=\"" + fmt("%.1f", x) + "\" y2=\"" + fmt("%.0f", H - B) +
         "\" stroke=\"#eee\"/><text x=\"" + fmt("%.1f", x) + "\" y=\"" + fmt("%.0f", H - B + 16) + "\" text-anchor=\"middle\">" +
         fmt("%g", std::pow(10.0, u)) + "</text>\n";
  }
  const int ysteps = log_y ? int(std::lround(ay.hi - ay.lo)) : 5;
  for (int k = 0; k <= ysteps; ++k) {
    const double u = ay.lo + (ay.hi - ay.lo) * k / ysteps;
    const double y = H - B - (u - ay.lo) / (ay.hi - ay.lo) * (H - T - B);
    s += "<line x1=\"" + fmt("%.0f", L) + "\" y1=\"" + fmt("%.1f", y) + "\" x2=\"" + fmt("%.0f", W - R) + "\" y2=\"" + fmt("%.1f", y) +
         "\" stroke=\"#eee\"/><text x=\"" + fmt("%.0f", L - 6) + "\" y=\"" + fmt("%.1f", y + 4) + "\" text-anchor=\"end\">" +
         (log_y ? fmt("%g", std::pow(10.0, u)) : fmt("%.3g", u)) + "</text>\n";
  }
  s += "<text x=\"" + fmt("%.0f", (L + W - R) / 2) + "\" y=\"" + fmt("%.0f", H - 12) +
       "\" text-anchor=\"middle\">median frame time (ms, log)</text>\n";
  s += "<text transform=\"translate(16 " + fmt("%.0f", (T + H - B) / 2) + ") rotate(-90)\" text-anchor=\"middle\">" +
       esc((*m)["label"].get<std::string>()) + (log_y ? " (log)" : "") + ((*m)["higher_is_better"].get<bool>() ? ", higher is better" : ", lower is better") +
       "</text>\n";
  // The front, as a staircase in time order.
  std::vector<size_t> front;
  for (const nlohmann::json& i : j["fronts"][measure]) front.push_back(i.get<size_t>());
  std::sort(front.begin(), front.end(), [&](size_t a, size_t b) { return xs[a] < xs[b]; });
  if (!front.empty()) {
    std::string d = "M" + fmt("%.1f", X(xs[front[0]])) + " " + fmt("%.1f", Y(ys[front[0]]));
    for (size_t k = 1; k < front.size(); ++k)
      d += " H" + fmt("%.1f", X(xs[front[k]])) + " V" + fmt("%.1f", Y(ys[front[k]]));
    s += "<path class=\"front\" d=\"" + d + "\" fill=\"none\" stroke=\"#222\" stroke-width=\"1.5\" stroke-dasharray=\"4 3\"/>\n";
  }
  // Points: colour by method, the front's ringed; each labelled with its code.
  std::map<std::string, int> colour;
  for (const nlohmann::json& mname : j["grid"]["methods"]) colour.emplace(mname.get<std::string>(), int(colour.size()) % 8);
  const std::set<size_t> on_front(front.begin(), front.end());
  for (size_t i = 0; i < xs.size(); ++i) {
    const nlohmann::json& p = j["points"][i];
    if (!std::isfinite(ys[i]) || (log_y && !(ys[i] > 0))) continue;
    const bool f = on_front.count(i) > 0;
    const std::string cx = fmt("%.1f", X(xs[i])), cy = fmt("%.1f", Y(ys[i]));
    s += "<g class=\"point" + std::string(f ? " on-front" : "") + "\"><circle cx=\"" + cx + "\" cy=\"" + cy + "\" r=\"" + (f ? "6" : "4") +
         "\" fill=\"" + kPalette[colour[p["method"].get<std::string>()]] + "\"" + (f ? " stroke=\"#000\" stroke-width=\"1.5\"" : " fill-opacity=\"0.8\"") +
         "><title>" + esc(p["label"].get<std::string>()) + ": " + fmt("%.3g", xs[i]) + " ms, " + fmt("%.4g", ys[i]) + "</title></circle>" +
         "<text x=\"" + fmt("%.1f", X(xs[i]) + 7) + "\" y=\"" + fmt("%.1f", Y(ys[i]) + 3) + "\" font-size=\"9\" fill=\"#444\">" + code(p) +
         "</text></g>\n";
  }
  // Legend: the methods' colours.
  double lx = L + 8;
  for (const auto& [name, c] : colour) {
    s += "<circle cx=\"" + fmt("%.0f", lx) + "\" cy=\"" + fmt("%.0f", T - 14) + "\" r=\"4\" fill=\"" + kPalette[c] + "\"/><text x=\"" +
         fmt("%.0f", lx + 7) + "\" y=\"" + fmt("%.0f", T - 10) + "\">" + esc(name) + "</text>\n";
    lx += 14 + 6.5 * double(name.size());
  }
  s += "</svg>\n";
  return s;
}

std::string pareto_html(const nlohmann::json& j) {
  std::string h;
  h += "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>sbv pareto: " + esc(j.value("scene", "")) +
       "</title>\n<style>body{font:14px/1.4 system-ui,sans-serif;margin:2em;color:#222}table{border-collapse:collapse;margin:1em 0}"
       "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f3f3f3}td.l,th.l{text-align:left}"
       "tr.front td{background:#eef6ee}figure{margin:1em 0}figcaption{font-size:12px;color:#555;max-width:760px}</style></head><body>\n";
  h += "<h1>Run time against error</h1>\n<p>Scene <code>" + esc(j.value("scene", "")) + "</code>, camera <code>" + esc(j.value("camera", "")) +
       "</code>, " + num(j["size"][0]) + "&times;" + num(j["size"][1]) + " pixels, " + std::to_string(j["times"].size()) +
       " frame(s), reference density model <code>" + esc(j.value("density", "")) + "</code>. Each point is one configuration: its median "
       "frame time over " + num(j["repeats"]) + " renders after a warm-up, on " + num(j["threads"]) +
       " thread(s), in this one process, against its error averaged over the frames. A point's code is its particle scale (1/s of the "
       "output), then <b>b</b> bilinear or <b>n</b> nearest-depth upsampling, <b>8</b> an 8-bit particle target, <b>h</b> a float16 "
       "distance map. Ringed points and the dashed staircase are the Pareto front: no other point is as fast and as accurate.</p>\n";
  for (const nlohmann::json& m : j["measures"]) {
    const std::string name = m["name"];
    h += "<h2>" + esc(m["label"].get<std::string>()) + "</h2>\n<figure>" + pareto_svg(j, name) + "<figcaption>" +
         esc(m["help"].get<std::string>()) + ". Front: ";
    std::string names;
    for (const nlohmann::json& i : j["fronts"][name]) names += (names.empty() ? "" : ", ") + esc(j["points"][i.get<size_t>()]["label"].get<std::string>());
    h += (names.empty() ? "none" : names) + ".</figcaption></figure>\n";
  }
  // Fig. 5.1.8.
  h += "<h2>Frame rate per particle target (the article's Fig. 5.1.8)</h2>\n<p>The article renders its explosion at 512&times;512 "
       "with particle targets of 512, 256, 128 and 64 pixels at 30, 40, 50 and 60 fps (a 2006 GPU). Here: each method's frame rate "
       "at each target, its ratio to the full-resolution target beside the article's, and the error each target costs.</p>\n"
       "<table><tr><th class=l>method</th><th>target</th><th>fps</th><th>ratio</th><th>article fps</th><th>article ratio</th>";
  for (const nlohmann::json& m : j["measures"]) h += "<th>" + esc(m["label"].get<std::string>()) + "</th>";
  h += "</tr>\n";
  for (const nlohmann::json& f : j["article_fig_5_1_8"])
    for (const nlohmann::json& r : f["targets"]) {
      h += "<tr><td class=l>" + esc(f["method"].get<std::string>()) + "</td><td>" + num(r["target"][0]) + "&times;" + num(r["target"][1]) +
           "</td><td>" + num(r["fps"]) + "</td><td>" + num(r.value("ratio", nlohmann::json(nullptr))) + "</td><td>" + num(r["article_fps"]) +
           "</td><td>" + num(r["article_ratio"]) + "</td>";
      for (const nlohmann::json& m : j["measures"]) h += "<td>" + num(r["errors"][m["name"].get<std::string>()]) + "</td>";
      h += "</tr>\n";
    }
  h += "</table>\n";
  // Every point, fastest first.
  std::vector<size_t> order(j["points"].size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return j["points"][a]["seconds"]["median"].get<double>() < j["points"][b]["seconds"]["median"].get<double>();
  });
  h += "<h2>Every configuration</h2>\n<table><tr><th class=l>configuration</th><th>median ms</th><th>min ms</th><th>max ms</th>"
       "<th>M fragments/s</th>";
  for (const nlohmann::json& m : j["measures"]) h += "<th>" + esc(m["label"].get<std::string>()) + "</th>";
  h += "<th class=l>on the front of</th></tr>\n";
  for (size_t i : order) {
    const nlohmann::json& p = j["points"][i];
    std::string fronts;
    for (const nlohmann::json& m : j["measures"]) {
      const std::string name = m["name"];
      for (const nlohmann::json& k : j["fronts"][name])
        if (k.get<size_t>() == i) fronts += (fronts.empty() ? "" : ", ") + name;
    }
    h += std::string("<tr") + (fronts.empty() ? "" : " class=\"front\"") + "><td class=l>" + esc(p["label"].get<std::string>()) + "</td><td>" +
         fmt("%.2f", 1e3 * p["seconds"]["median"].get<double>()) + "</td><td>" + fmt("%.2f", 1e3 * p["seconds"]["min"].get<double>()) +
         "</td><td>" + fmt("%.2f", 1e3 * p["seconds"]["max"].get<double>()) + "</td><td>" +
         fmt("%.1f", 1e-6 * p["fragments_per_second"].get<double>()) + "</td>";
    for (const nlohmann::json& m : j["measures"]) h += "<td>" + num(p["errors"][m["name"].get<std::string>()]) + "</td>";
    h += "<td class=l>" + esc(fronts) + "</td></tr>\n";
  }
  h += "</table>\n</body></html>\n";
  return h;
}

}  // namespace sbv
