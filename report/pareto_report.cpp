#include "pareto_report.h"

#include <sbv/util/html.h>
#include "svg_plot.h"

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

using svg::fmt;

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

}  // namespace

// A label's box on the plot, to keep labels from overprinting.
struct Box {
  double x0, y0, x1, y1;
  bool hits(const Box& b) const { return x0 < b.x1 && b.x0 < x1 && y0 < b.y1 && b.y0 < y1; }
};

// The points of the front whose place on it is timing noise: a point off
// the front with a better error was, in some repetition, as fast (its
// fastest run is no slower than this point's slowest).
std::vector<size_t> noise_decided(const nlohmann::json& j, const std::string& measure, bool higher_is_better) {
  std::vector<size_t> out;
  const nlohmann::json& pts = j["points"];
  for (const nlohmann::json& fi : j["fronts"][measure]) {
    const size_t f = fi.get<size_t>();
    const nlohmann::json& ef = pts[f]["errors"][measure];
    if (!ef.is_number()) continue;
    for (size_t q = 0; q < pts.size(); ++q) {
      const nlohmann::json& eq = pts[q]["errors"][measure];
      if (q == f || !eq.is_number()) continue;
      const bool better = higher_is_better ? eq.get<double>() > ef.get<double>() : eq.get<double>() < ef.get<double>();
      if (better && pts[q]["seconds"]["min"].get<double>() <= pts[f]["seconds"]["max"].get<double>()) {
        out.push_back(f);
        break;
      }
    }
  }
  return out;
}

std::string pareto_svg(const nlohmann::json& j, const std::string& measure) {
  const nlohmann::json* m = measure_row(j, measure);
  if (!m) return "";
  const bool log_y = (*m)["log_axis"].get<bool>();
  std::vector<double> xs, ys, spread;  // spread: each point's min and max, in ms
  for (const nlohmann::json& p : j["points"]) {
    xs.push_back(1e3 * p["seconds"]["median"].get<double>());
    spread.push_back(1e3 * p["seconds"]["min"].get<double>());
    spread.push_back(1e3 * p["seconds"]["max"].get<double>());
    const nlohmann::json& e = p["errors"][measure];
    ys.push_back(e.is_number() ? e.get<double>() : NAN);
  }
  svg::Plot plot;
  plot.ay = svg::make_axis(ys, log_y, true);
  // Axes fitted to the points drawn (their whiskers' spread included; not
  // those a log axis cannot show, an error of 0), not widened to whole
  // decades: the points spread over the plot.
  std::vector<double> drawn;
  for (size_t k = 0; k < xs.size(); ++k)
    if (plot.ay.drawable(ys[k])) drawn.insert(drawn.end(), {spread[2 * k], spread[2 * k + 1]});
  plot.ax = svg::make_axis(drawn, true, true);
  auto X = [&](double v) { return plot.x(v); };
  auto Y = [&](double v) { return plot.y(v); };
  const std::string label = (*m)["label"].get<std::string>();
  std::string s = plot.open(label + " against frame time", "frame time (ms, log): median, whiskers min to max",
                            label + (log_y ? " (log)" : "") + ((*m)["higher_is_better"].get<bool>() ? ", higher is better" : ", lower is better"));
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
  // Points: colour by method, the front's ringed, a whisker from the
  // fastest to the slowest repetition; each names itself on hover, and is
  // labelled with its code where the label overprints no other.
  std::map<std::string, int> colour;
  for (const nlohmann::json& mname : j["grid"]["methods"]) colour.emplace(mname.get<std::string>(), int(colour.size()));
  const std::set<size_t> on_front(front.begin(), front.end());
  // Front points first, so that theirs are the labels kept.
  std::vector<size_t> order(xs.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_partition(order.begin(), order.end(), [&](size_t i) { return on_front.count(i) > 0; });
  std::vector<Box> placed;
  std::string points;
  for (size_t i : order) {
    const nlohmann::json& p = j["points"][i];
    if (!plot.ay.drawable(ys[i])) continue;
    const bool f = on_front.count(i) > 0;
    const double px = X(xs[i]), py = Y(ys[i]);
    const std::string method = p["method"].get<std::string>(), c = svg::palette(size_t(colour[method]));
    const std::string title = esc(p["label"].get<std::string>()) + " (" + esc(method) + ", particle target 1/" + num(p["particle_scale"]) + ", " +
                              esc(p["upsample"].get<std::string>()) + ", target " + esc(p["target_storage"].get<std::string>()) + ", distance map " +
                              esc(p["distance_storage"].get<std::string>()) + "): " + fmt("%.3g", xs[i]) + " ms median (" +
                              fmt("%.3g", spread[2 * i]) + " to " + fmt("%.3g", spread[2 * i + 1]) + "), " + fmt("%.4g", p["fps"].get<double>()) +
                              " fps, " + esc(label) + " " + fmt("%.4g", ys[i]) + (f ? "; on the front" : "");
    points += "<g class=\"point" + std::string(f ? " on-front" : "") + "\" data-series=\"" + esc(method) + "\"><title>" + title + "</title>" +
              "<line x1=\"" + fmt("%.1f", X(spread[2 * i])) + "\" y1=\"" + fmt("%.1f", py) + "\" x2=\"" + fmt("%.1f", X(spread[2 * i + 1])) +
              "\" y2=\"" + fmt("%.1f", py) + "\" stroke=\"" + c + "\" stroke-width=\"1\"/><circle cx=\"" + fmt("%.1f", px) + "\" cy=\"" +
              fmt("%.1f", py) + "\" r=\"" + (f ? "6" : "4") + "\" fill=\"" + c + "\"" +
              (f ? " stroke=\"#000\" stroke-width=\"1.5\"" : " fill-opacity=\"0.8\"") + "/>";
    // The label right of the point, else left, above or below; else none.
    const std::string text = code(p);
    const double w = 5.5 * double(text.size()) + 2, h = 10;
    const double cand[4][2] = {{px + 8, py - h / 2}, {px - 8 - w, py - h / 2}, {px - w / 2, py - 8 - h}, {px - w / 2, py + 8}};
    for (const auto& cxy : cand) {
      const Box b{cxy[0], cxy[1], cxy[0] + w, cxy[1] + h};
      if (b.x0 < plot.L || b.x1 > plot.W - plot.R || b.y0 < plot.T || b.y1 > plot.H - plot.B) continue;
      if (std::any_of(placed.begin(), placed.end(), [&](const Box& o) { return o.hits(b); })) continue;
      placed.push_back(b);
      points += "<text x=\"" + fmt("%.1f", b.x0 + 1) + "\" y=\"" + fmt("%.1f", b.y1 - 2) + "\" font-size=\"9\" fill=\"#444\">" + text + "</text>";
      break;
    }
    points += "</g>\n";
  }
  s += points;
  // Legend: the methods' colours; a click hides or shows a method.
  double lx = plot.L + 8;
  for (const auto& [name, c] : colour) s += plot.legend(&lx, svg::palette(size_t(c)), name, name);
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
  h += "<p>Hover a point for its configuration, times and error; click a method in a legend to hide or show it. Labels that would "
       "overprint another are left off.</p>\n";
  for (const nlohmann::json& m : j["measures"]) {
    const std::string name = m["name"];
    h += "<h2>" + esc(m["label"].get<std::string>()) + "</h2>\n<figure>" + pareto_svg(j, name) + "<figcaption>" +
         esc(m["help"].get<std::string>()) + ". Front: ";
    std::string names;
    for (const nlohmann::json& i : j["fronts"][name]) names += (names.empty() ? "" : ", ") + esc(j["points"][i.get<size_t>()]["label"].get<std::string>());
    h += (names.empty() ? "none" : names) + ".</figcaption></figure>\n";
    // Timing noise that decides the front is said, not hidden.
    const std::vector<size_t> noisy = noise_decided(j, name, m["higher_is_better"].get<bool>());
    if (!noisy.empty()) {
      std::string which;
      for (size_t i : noisy) which += (which.empty() ? "" : ", ") + esc(j["points"][i]["label"].get<std::string>());
      h += "<p class=\"noise\" data-measure=\"" + esc(name) + "\"><b>Timing noise decides part of this front</b>: " +
           std::to_string(noisy.size()) + " of its " + std::to_string(j["fronts"][name].size()) + " points (" + which +
           ") have a more accurate point whose fastest repetition was no slower than their slowest. Rerun with more "
           "<code>--repeats</code> on a quiet machine before reading an order into them.</p>\n";
    }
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
  h += "</table>\n";
  h += svg::kToggleScript;
  h += "</body></html>\n";
  return h;
}

namespace {

const nlohmann::json* axis_row(const nlohmann::json& j, const std::string& name) {
  for (const nlohmann::json& a : j["axes"])
    if (a["axis"] == name) return &a;
  return nullptr;
}

// "1e+06" -> "1e6"-style compact sizes for the table.
std::string size_text(double v) { return fmt(v >= 1e4 ? "%.0e" : "%.0f", v); }

}  // namespace

std::string scaling_svg(const nlohmann::json& j, const std::string& axis) {
  const nlohmann::json* a = axis_row(j, axis);
  if (!a) return "";
  std::vector<double> xs, ys;
  for (const nlohmann::json& p : (*a)["points"]) {
    xs.push_back(p["size"].get<double>());
    ys.push_back(1e3 * p["reference"]["seconds"].get<double>());
    ys.push_back(1e3 * p["renderer"]["median_seconds"].get<double>());
  }
  svg::Plot plot;
  plot.ax = svg::make_axis(xs, true);
  plot.ay = svg::make_axis(ys, true);
  std::string s = plot.open("cost against " + axis, axis + " (log)", "milliseconds (log)");
  const char* const series[] = {"reference", "renderer"};
  double lx = plot.L + 8;
  for (int k = 0; k < 2; ++k) {
    std::string d;
    for (const nlohmann::json& p : (*a)["points"]) {
      const double t = 1e3 * (k == 0 ? p["reference"]["seconds"].get<double>() : p["renderer"]["median_seconds"].get<double>());
      if (!plot.ay.drawable(t)) continue;
      const std::string px = fmt("%.1f", plot.x(p["size"].get<double>())), py = fmt("%.1f", plot.y(t));
      d += (d.empty() ? "M" : " L") + px + " " + py;
      s += "<circle cx=\"" + px + "\" cy=\"" + py + "\" r=\"4\" fill=\"" + svg::palette(size_t(k)) + "\"><title>" + series[k] + ", " +
           size_text(p["size"].get<double>()) + ": " + fmt("%.3g", t) + " ms</title></circle>\n";
    }
    s += "<path class=\"curve\" d=\"" + d + "\" fill=\"none\" stroke=\"" + svg::palette(size_t(k)) + "\" stroke-width=\"1.5\"/>\n";
    const nlohmann::json& b = (*a)["exponent"][series[k]];
    s += plot.legend(&lx, svg::palette(size_t(k)), std::string(series[k]) + (b.is_number() ? ": exponent " + fmt("%.2f", b.get<double>()) : ""));
  }
  s += "</svg>\n";
  return s;
}

std::string scaling_html(const nlohmann::json& j) {
  std::string h;
  h += "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>sbv scaling</title>\n<style>body{font:14px/1.4 "
       "system-ui,sans-serif;margin:2em;color:#222}table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:3px "
       "8px;text-align:right}th{background:#f3f3f3}td.l,th.l{text-align:left}figure{margin:1em 0}figcaption{font-size:12px;color:#555;"
       "max-width:760px}</style></head><body>\n<h1>Cost against scene size</h1>\n<p>Generated scenes, " + num(j["threads"]) +
       " thread(s). The reference (exact, Embree) is timed once per point; the renderer (spherical, full-resolution target) is the median "
       "of " + num(j["repeats"]) + " renders after a warm-up, its targets kept. Peak memory is the process's peak resident size while the "
       "point ran (points run smallest first; freed memory stays with the process). The exponent is b of a fitted cost = a size<sup>b</sup>."
       "</p>\n";
  for (const nlohmann::json& a : j["axes"]) {
    const std::string name = a["axis"];
    h += "<h2>" + esc(name) + "</h2>\n<figure>" + scaling_svg(j, name) + "<figcaption>" + esc(a["help"].get<std::string>()) +
         "</figcaption></figure>\n<table><tr><th>" + esc(name) + "</th><th>image</th><th>particles</th><th>triangles</th>"
         "<th>reference s</th><th>triangle BVH</th><th>particle rays</th><th>segments / ray</th><th>renderer ms</th><th>fragments</th>"
         "<th>peak MiB</th></tr>\n";
    for (const nlohmann::json& p : a["points"]) {
      const nlohmann::json& mem = p["peak_memory_bytes"];
      h += "<tr><td>" + size_text(p["size"].get<double>()) + "</td><td>" + num(p["side"]) + "&sup2;</td><td>" + num(p["particles"]) +
           "</td><td>" + num(p["triangles"]) + "</td><td>" + fmt("%.3f", p["reference"]["seconds"].get<double>()) + "</td><td>" +
           (p["reference"]["triangle_bvh"].get<bool>() ? "built" : "none") + "</td><td>" + num(p["reference"]["particle_rays"]) +
           "</td><td>" + fmt("%.2f", p["reference"]["segments_per_ray"].get<double>()) + "</td><td>" +
           fmt("%.2f", 1e3 * p["renderer"]["median_seconds"].get<double>()) + "</td><td>" + num(p["renderer"]["fragments"]) + "</td><td>" +
           (mem.is_number() ? fmt("%.0f", mem.get<double>() / 1048576.0) : "&ndash;") + "</td></tr>\n";
    }
    h += "</table>\n<p>Fitted exponents: reference " + num(a["exponent"]["reference"]) + ", renderer " + num(a["exponent"]["renderer"]) +
         ".</p>\n";
  }
  h += "</body></html>\n";
  return h;
}

}  // namespace sbv
