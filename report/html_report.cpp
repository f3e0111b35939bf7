#include "html_report.h"

#include <sbv/util/html.h>
#include "svg_plot.h"

#include <sbv/util/json_path.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

namespace sbv {

using html::esc;
using html::num;

namespace {

// The sections of the page, in order; each appends to h.
struct Page {
  const nlohmann::json& r;
  const ImageSource& src;
  std::string h;

  std::string img(const std::string& rel) const { return src ? src(rel) : rel; }
  int width() const { return r["size"][0].get<int>(); }
  int height() const { return r["size"][1].get<int>(); }
  // Small images are shown larger, pixel for pixel (CSS pixelated).
  int zoom() const { return std::clamp(320 / std::max(1, width()), 1, 8); }
  std::string sized() const {
    return " width=\"" + std::to_string(width() * zoom()) + "\" height=\"" + std::to_string(height() * zoom()) + "\"";
  }

  void header();
  void differences();
  void warnings();
  void gates();
  void summary();
  void plots();
  void frame_curve(const char* id, const char* path, const std::string& label, const std::string& axis, bool log, const char* pictures);
  void worst_frames();
  void pictures();
  std::string colour_bar(double top, int decades, const char* cls) const;
  std::string crop(const std::string& file, int x, int y) const;
};

const char* const kStyle =
    "body{font:14px/1.4 system-ui,sans-serif;margin:2em;color:#222}table{border-collapse:collapse;margin:1em 0}"
    "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f3f3f3}td.l,th.l{text-align:left}"
    ".fail{background:#fdd}.warn{background:#ffe9c2}.pass{background:#dfd}.bar{background:#7a5cc7;height:10px;display:inline-block}"
    "figure{display:inline-block;margin:0 1em 1em 0;vertical-align:top}figcaption{font-size:12px;color:#555;max-width:340px}"
    "img.px{image-rendering:pixelated}"
    // The viewer: the reference swiped over the render from the left, a
    // magnifier that follows the pointer, the values under it.
    ".stack{position:relative;display:inline-block;line-height:0}.stack .ref{position:absolute;left:0;top:0;clip-path:inset(0 100% 0 0)}"
    ".swipe input{display:block;width:100%;margin:4px 0}.probe{font:12px ui-monospace,monospace;min-height:1.4em;margin:0 0 1em}"
    "#lens{position:fixed;pointer-events:none;display:none;border:1px solid #333;background:#fff;z-index:10}"
    ".zoom{position:relative;display:inline-block;width:128px;height:128px;border:1px solid #888;background-repeat:no-repeat;"
    "image-rendering:pixelated}.zoom b{position:absolute;left:60px;top:60px;width:8px;height:8px;outline:2px solid #0f0}"
    ".legend{display:inline-block;font-size:11px}.legend .ticks{display:flex;justify-content:space-between;width:256px}"
    ".cbar{font-size:10px;color:#555;margin:2px 0;line-height:1.2}.cbar img{display:block}.cbar .ticks{display:flex;justify-content:space-between;width:256px}"
    // Each method's |alpha error| on its own scale; the shared one on a tick.
    ".pics .shared{display:none}#shared-scale:checked~.pics .shared{display:inline}#shared-scale:checked~.pics .own{display:none}"
    "#shared-scale:checked~.pics div.shared{display:block}";

// The image viewer (offline, no server): each method's row gets the
// reference beside its render and error; the pointer on any of them shows
// a magnifier of the same pixel in each and, where values.js was written,
// the alpha of the reference and the method there (float32, exact).
const char* const kViewerScript = R"js(<script>(() => {
const V = window.sbvValues, ref = document.getElementById('reference-img');
const f32 = b => { const s = atob(b), u = new Uint8Array(s.length); for (let i = 0; i < s.length; ++i) u[i] = s.charCodeAt(i); return new Float32Array(u.buffer); };
const vals = V ? {ref: f32(V.reference), m: Object.fromEntries(Object.entries(V.methods).map(([k, v]) => [k, f32(v)]))} : null;
// Exposure: the renders and the reference redrawn from linear radiance
// times 2^stops, sRGB-encoded as the PNGs are (which exposure 0 restores).
const exposure = document.getElementById('exposure');
if (exposure && V && V.radiance) {
  const rad = {ref: f32(V.radiance.reference), m: Object.fromEntries(Object.entries(V.radiance.methods).map(([k, v]) => [k, f32(v)]))};
  const srgb = c => c <= 0.0031308 ? 12.92 * c : 1.055 * Math.pow(c, 1 / 2.4) - 0.055;
  const url = (L, k) => {
    const c = document.createElement('canvas'); c.width = V.width; c.height = V.height;
    const g = c.getContext('2d'), d = g.createImageData(V.width, V.height), s = Math.pow(2, k);
    for (let p = 0; p < V.width * V.height; ++p) {
      for (let i = 0; i < 3; ++i) d.data[4 * p + i] = Math.round(255 * Math.min(1, Math.max(0, srgb(Math.max(0, L[3 * p + i] * s) || 0))));
      d.data[4 * p + 3] = 255;
    }
    g.putImageData(d, 0, 0);
    return c.toDataURL();
  };
  const targets = () => [...document.querySelectorAll('#reference-img, .ref-copy, .stack .ref')].map(i => [i, rad.ref])
    .concat([...document.querySelectorAll('.viewer')].map(v => [v.querySelector('.stack .main'), rad.m[v.dataset.method]]));
  exposure.disabled = false;
  exposure.addEventListener('input', () => {
    const k = +exposure.value, shown = document.getElementById('exposure-value');
    if (shown) shown.textContent = (k > 0 ? '+' : '') + k;
    const cache = {};
    for (const [img, L] of targets()) {
      if (!img || !L) continue;
      if (!img.dataset.png) img.dataset.png = img.src;
      if (k === 0) { img.src = img.dataset.png; continue; }
      const key = L === rad.ref ? 'ref' : img.closest('.viewer').dataset.method;
      img.src = cache[key] || (cache[key] = url(L, k));
    }
  });
}
const lens = document.createElement('canvas');
lens.id = 'lens'; lens.width = 3 * 124 - 4; lens.height = 120; document.body.appendChild(lens);
for (const v of document.querySelectorAll('.viewer')) {
  const m = v.dataset.method;
  if (ref) {
    const f = document.createElement('figure'), c = ref.cloneNode(), cap = document.createElement('figcaption');
    c.removeAttribute('id'); c.classList.add('ref-copy'); cap.textContent = 'exact reference';
    f.append(c, cap); v.insertBefore(f, v.querySelector('figure'));
  }
  const slider = v.querySelector('.swipe-pos'), top = v.querySelector('.stack .ref');
  if (slider && top) slider.addEventListener('input', () => { top.style.clipPath = `inset(0 ${100 - slider.value}% 0 0)`; });
  const probe = v.querySelector('.probe');
  v.addEventListener('mousemove', e => {
    const img = e.target;
    if (img.tagName !== 'IMG') return;
    const r = img.getBoundingClientRect(), W = img.naturalWidth, H = img.naturalHeight;
    const x = Math.max(0, Math.min(W - 1, Math.floor((e.clientX - r.left) / r.width * W)));
    const y = Math.max(0, Math.min(H - 1, Math.floor((e.clientY - r.top) / r.height * H)));
    const panels = [...v.querySelectorAll('img')].filter(i => i.offsetParent !== null && !i.classList.contains('ref')).slice(0, 3);
    const g = lens.getContext('2d');
    g.imageSmoothingEnabled = false; g.fillStyle = '#fff'; g.fillRect(0, 0, lens.width, lens.height);
    panels.forEach((p, k) => { g.drawImage(p, x - 7, y - 7, 15, 15, k * 124, 0, 120, 120); g.strokeStyle = '#0f0'; g.strokeRect(k * 124 + 56, 56, 8, 8); });
    lens.style.left = (e.clientX + 16) + 'px'; lens.style.top = (e.clientY + 16) + 'px'; lens.style.display = 'block';
    let t = `pixel (${x}, ${y})`;
    if (vals && vals.m[m] && V.width === W && V.height === H) {
      const i = y * W + x, a = vals.ref[i], b = vals.m[m][i];
      t += `: alpha reference ${a.toPrecision(7)}, ${m} ${b.toPrecision(7)}, difference ${(b - a).toExponential(3)}`;
    } else t += ': values not in this report (too large an image); read error.exr';
    probe.textContent = t; probe.dataset.x = x; probe.dataset.y = y;
  });
  v.addEventListener('mouseleave', () => { lens.style.display = 'none'; });
}
})();</script>
)js";

// Gate rows by status: failed first, then warned, held, skipped.
int status_rank(const nlohmann::json& g) {
  const std::string st = g.value("status", g.value("pass", true) ? "held" : "failed");
  return st == "failed" ? 0 : st == "warned" ? 1 : st == "held" ? 2 : 3;
}

void Page::header() {
  h += "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>sbv report: " + esc(r.value("scene", "")) +
       "</title>\n<style>" + kStyle + html::kMirrorStyle + "</style></head><body>\n";
  const bool check = r.contains("candidates");
  const bool gated = r.contains("gates") && !r["gates"].empty();
  h += std::string("<h1>sbv ") + (check ? "check" : "validation") + " report</h1>\n";
  // The verdict and what made this page, first.
  h += std::string("<p id=\"verdict\" class=\"") + (!gated ? "" : r.value("pass", true) ? "pass" : "fail") + "\"><b>" +
       (!gated ? "No gates: the run was given no thresholds" : r.value("pass", true) ? "PASS: every gate held" : "FAIL: a gate failed") +
       "</b></p>\n";
  if (r.contains("command_line") && r["command_line"].is_string())
    h += "<p id=\"command\">Command: <code>" + esc(r["command_line"].get<std::string>()) + "</code></p>\n";
  if (const nlohmann::json* b = json_at(r, "provenance.build"); b && b->is_string())
    h += "<p id=\"build\">sbv " + esc(b->get<std::string>()) + "</p>\n";
  if (const nlohmann::json* run = json_at(r, "run"); run && run->is_object())
    h += "<p id=\"run\">Run " + esc(run->value("date", "")) + " on " + esc(run->value("host", "")) + " (" + esc(run->value("cpu", "")) + ", " +
         num(run->value("threads", nlohmann::json())) + " threads) in " + svg::fmt("%.1f", run->value("wall_seconds", 0.0)) + " s</p>\n";
  h += "<p>Scene <code>" + esc(r.value("scene", "")) + "</code>, camera <code>" +
       esc(r.value("camera", "")) + "</code>, " + num(r["size"][0]) + "&times;" + num(r["size"][1]) + " pixels, " +
       std::to_string(r["times"].size()) + " frame(s), reference density model <code>" + esc(r.value("density", "")) +
       "</code>, particle target 1/" + num(r["particle_scale"]) + ". Errors are absolute, against the exact reference; "
       "&alpha; and optical depth are dimensionless, radiance is linear scene radiance.</p>\n";
}

// The gates, failures first; a failed gate with a worst pixel links to it,
// shown magnified (8 pixels a pixel) in the method's error and render.
// Options that differ from those the thresholds were set for, at the top:
// they change what the gates measure, so they come before the verdict.
void Page::differences() {
  if (!r.contains("run_differences") || r["run_differences"].empty()) return;
  h += "<div class=\"warn\" id=\"run-differences\"><b>This run differs from the run its thresholds were set for</b>, so its gated "
       "values are not comparable with the bounds' measurements:<ul>";
  for (const auto& d : r["run_differences"]) h += "<li>" + esc(d.get<std::string>()) + "</li>";
  h += "</ul></div>\n";
}

// What the reader must know before trusting any number (run_warnings).
void Page::warnings() {
  if (!r.contains("warnings") || r["warnings"].empty()) return;
  h += "<div class=\"warn\" id=\"warnings\"><b>Read this first</b><ul>";
  for (const auto& w : r["warnings"]) h += "<li>" + esc(w.get<std::string>()) + "</li>";
  h += "</ul></div>\n";
}

void Page::gates() {
  if (!r.contains("gates")) return;
  const bool pass = r.value("pass", true);
  std::vector<size_t> order(r["gates"].size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return status_rank(r["gates"][a]) < status_rank(r["gates"][b]); });
  if (r["gates"].empty()) {
    h += "<h2>Regression gates</h2>\n<p id=\"no-gates\">None: give <code>--thresholds FILE</code> or <code>--gate</code> "
         "(<code>sbv baseline</code> makes a file from a run).</p>\n";
    return;
  }
  h += std::string("<h2>Regression gates: ") + (pass ? "all hold" : "<span class=\"fail\">FAILED</span>") +
       "</h2>\n<table id=\"gates\"><tr><th class=l>metric</th><th class=l>method</th><th>value</th><th>bound</th><th class=l>result</th>"
       "<th class=l>reason</th><th class=l>worst</th></tr>\n";
  std::string zooms;
  for (size_t i : order) {
    const auto& g = r["gates"][i];
    const int rank = status_rank(g);
    const char* cls = rank == 0 ? "fail" : rank == 1 ? "warn" : rank == 2 ? "pass" : "";
    const char* result = rank == 0 ? "exceeded" : rank == 1 ? "warning" : rank == 2 ? "holds" : "not computed";
    std::string worst;
    const std::string method = g.value("method", "");
    if (g.contains("worst") && g["worst"].contains("pixel") && g["worst"]["pixel"].is_array() && r["results"].contains(method)) {
      const int x = g["worst"]["pixel"][0].get<int>(), y = g["worst"]["pixel"][1].get<int>();
      const std::string id = "worst-" + std::to_string(i);
      const nlohmann::json& prev = g["worst"].value("previous_time", nlohmann::json());
      const nlohmann::json* pics = json_at(r["results"][method], "popping.pictures");
      worst = (prev.is_number() ? "t = " + num(prev) + " &rarr; " : std::string("")) + "t = " + num(g["worst"]["time"]) + ", pixel (" +
              std::to_string(x) + ", " + std::to_string(y) + ")";
      if (rank == 0) {
        worst = "<a href=\"#" + id + "\">" + worst + "</a>";
        const bool first = g["worst"]["time"] == r["times"][0];
        const std::string at = ", pixel (" + std::to_string(x) + ", " + std::to_string(y) + "), 8&times;";
        if (prev.is_number() && pics && pics->is_object())  // a pop: the pair's two frames
          zooms += "<figure id=\"" + id + "\" class=\"pop-pair\">" + crop(method + "/popping_before.png", x, y) + " " +
                   crop(method + "/popping_after.png", x, y) + "<figcaption>" + esc(method) + ": " + esc(g.value("metric", "")) +
                   " worst between t = " + num(prev) + " and t = " + num(g["worst"]["time"]) + at +
                   "; &alpha; of each frame (black 0, white 1), rendered with exact coverage as the score measures it</figcaption></figure>\n";
        else
          zooms += "<figure id=\"" + id + "\">" + crop(method + "/alpha_error.png", x, y) + " " + crop(method + "/render.png", x, y) + "<figcaption>" +
                   esc(method) + ": " + esc(g.value("metric", "")) + " worst at t = " + num(g["worst"]["time"]) + at +
                   (first ? "" : " (the images are of the first frame, t = " + num(r["times"][0]) + ")") + "</figcaption></figure>\n";
      }
    }
    h += std::string("<tr class=\"") + cls + "\" data-status=\"" + std::to_string(rank) + "\"><td class=l>" + esc(g.value("metric", "")) +
         "</td><td class=l>" + esc(method) + "</td><td>" + num(json_get(g, "value")) + "</td><td>" +
         (g.value("kind", "max") == "min" ? "&ge; " : "&le; ") + num(g["bound"]) + "</td><td class=l>" + result + "</td><td class=l>" +
         esc(g.value("reason", "")) + "</td><td class=l>" + worst + "</td></tr>\n";
  }
  h += "</table>\n";
  if (!zooms.empty()) h += "<h3>Where the failed gates are worst</h3>\n" + zooms;
}

// A magnified crop (8 pixels a pixel, 16x16 pixels) of an image at (x, y).
std::string Page::crop(const std::string& file, int x, int y) const {
  char style[256];
  std::snprintf(style, sizeof style, "background-size:%dpx %dpx;background-position:%dpx %dpx", width() * 8, height() * 8,
                64 - 8 * x - 4, 64 - 8 * y - 4);
  return "<span class=\"zoom\" style=\"background-image:url('" + img(file) + "');" + style + "\"><b></b></span>";
}

// A small colour bar under an |alpha error| picture: its own scale's
// ticks on the run's inferno bar (heatmaps.alpha_error.legend).
std::string Page::colour_bar(double top, int decades, const char* cls) const {
  const nlohmann::json* legend = json_at(r, "heatmaps.alpha_error.legend");
  if (!legend || !legend->is_string()) return "";
  std::string ticks;
  for (int k = decades; k >= 0; --k) ticks += "<span>" + svg::fmt("%.2g", top * std::pow(10.0, -k)) + "</span>";
  return std::string("<div class=\"cbar ") + cls + "\"><img src=\"" + img(legend->get<std::string>()) +
         "\" width=\"256\" height=\"8\" alt=\"colour bar\"><div class=\"ticks\">" + ticks + "</div></div>";
}

void Page::summary() {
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
  // A method whose alpha is exact to rounding but whose radiance is not: the
  // error is the blend's (sorted compositing against the exact integral),
  // not the method's chords; without this note its PSNR reads as a failure.
  const nlohmann::json* rf = json_at(r, "reference.frames");
  const nlohmann::json& blend = rf && rf->is_array() && !rf->empty() ? json_get((*rf)[0], "compositing.radiance.rmse") : nlohmann::json();
  for (auto it = r["results"].begin(); it != r["results"].end(); ++it) {
    const auto& f = it.value()["frames"][0];
    const nlohmann::json &a = json_get(f, "pixel.alpha.rmse"), &p = json_get(f, "pixel.radiance.psnr");
    if (a.is_number() && p.is_number() && a.get<double>() < 1e-5 && p.get<double>() < 60)
      h += "<p class=\"note\" data-method=\"" + esc(it.key()) + "\"><code>" + esc(it.key()) + "</code>: &alpha; is exact to rounding (RMSE " +
           num(a) + "), so its radiance PSNR of " + svg::fmt("%.1f", p.get<double>()) +
           " dB is compositing, not the chord: particles blended one after another in sort order, where the reference integrates "
           "their overlap exactly (the reference stage <code>compositing</code> of the error budget" +
           (blend.is_number() ? ": the sorted blend of exact alphas has radiance RMSE " + num(blend) + " here" : std::string()) + ").</p>\n";
  }
  // The yardstick's own certified error (docs/design.md, "Error bounds").
  if (const nlohmann::json* b = r.contains("reference") ? json_at(r["reference"], "bounds") : nullptr) {
    h += "<p>The reference's certified error bounds (largest over every pixel measured; channels distance.bound, tau.bound, "
         "A.bound): distance &le; " + num(json_get(*b, "distance.max")) + ", &tau; &le; " + num(json_get(*b, "tau.max")) +
         ", &alpha; &le; " + num(json_get(*b, "A.max"));
    const double unbounded = json_get(*b, "distance.unbounded_pixels").is_number() ? json_get(*b, "distance.unbounded_pixels").get<double>() : 0;
    if (unbounded > 0) h += "; " + num(unbounded) + " pixels have no distance bound (a hit or miss that rounding could flip)";
    h += ".</p>\n";
  }
}

// Inline SVG: alpha RMSE per method (first frame) as bars on a log scale,
// and with two or more frames alpha RMSE per frame, one curve per method.
void Page::plots() {
  std::vector<std::pair<std::string, double>> rmse;
  for (auto it = r["results"].begin(); it != r["results"].end(); ++it) {
    const auto& v = json_get(it.value()["frames"][0], "pixel.alpha.rmse");
    if (v.is_number()) rmse.push_back({it.key(), v.get<double>()});
  }
  if (rmse.empty()) return;
  h += "<h2>Error per method</h2>\n";
  {
    std::vector<double> vs;
    for (const auto& [m, v] : rmse) vs.push_back(v);
    const svg::Axis ax = svg::make_axis(vs, true);
    const double L = 140, W = 640, row = 20;
    std::string s = "<svg id=\"method-errors\" class=\"plot\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" + svg::fmt("%.0f", W + 90) +
                    "\" height=\"" + svg::fmt("%.0f", row * double(rmse.size()) + 24) + "\" font-family=\"sans-serif\" font-size=\"11\">";
    for (size_t k = 0; k < rmse.size(); ++k) {
      const double y = row * double(k), w = ax.drawable(rmse[k].second) ? ax.map(rmse[k].second, 0, W - L) : 0.0;
      s += "<text x=\"0\" y=\"" + svg::fmt("%.0f", y + 14) + "\">" + esc(rmse[k].first) + "</text><rect x=\"" + svg::fmt("%.0f", L) +
           "\" y=\"" + svg::fmt("%.0f", y + 3) + "\" width=\"" + svg::fmt("%.1f", w) + "\" height=\"14\" fill=\"" + svg::palette(0) +
           "\"><title>" + esc(rmse[k].first) + ": " + svg::fmt("%.4g", rmse[k].second) + "</title></rect><text x=\"" +
           svg::fmt("%.1f", L + w + 4) + "\" y=\"" + svg::fmt("%.0f", y + 14) + "\">" + svg::fmt("%.3g", rmse[k].second) + "</text>";
    }
    const double yb = row * double(rmse.size()) + 14;
    for (double u : ax.ticks(int((W - L) / 60)))
      s += "<text x=\"" + svg::fmt("%.1f", L + (u - ax.lo) / (ax.hi - ax.lo) * (W - L)) + "\" y=\"" + svg::fmt("%.0f", yb) +
           "\" text-anchor=\"middle\" fill=\"#666\">" + ax.label(u) + "</text>";
    h += "<figure>" + s + "</svg><figcaption>&alpha; RMSE of the first frame, log scale.</figcaption></figure>\n";
  }
  if (r["times"].size() < 2) return;
  // Sequences: one curve per method and frame of each per-frame measure.
  h += "<h2>Per frame</h2>\n";
  struct Curve {
    const char* id;
    const char* path;  // in a frame's results
    const char* label;
    const char* axis;
    bool log;
    const char* pictures;  // the method-level group whose worst frame has pictures (worst_frames), or nullptr
  };
  for (const Curve& c : {Curve{"frame-curves", "pixel.alpha.rmse", "alpha RMSE", "alpha RMSE", true, "pixel"},
                         Curve{"frame-temporal-flip", "flip.temporal.n1", "temporal LDR-FLIP n1 beyond the reference's", "temporal LDR-FLIP n1", false,
                               nullptr},
                         Curve{"frame-popping", "popping.pair", "popping: alpha change beyond the reference's, from the frame before", "popping",
                               false, "popping"}})
    frame_curve(c.id, c.path, c.label, c.axis, c.log, c.pictures);
  worst_frames();
}

// Each method's worst frame of a sequence, the targets of the per-frame
// curves' rings: the |alpha error| of the frame with the largest alpha
// RMSE on its own scale, and the worst popping pair's two frames (whole,
// and 8x at the pixel).
void Page::worst_frames() {
  std::string s;
  for (auto it = r["results"].begin(); it != r["results"].end(); ++it) {
    const std::string m = esc(it.key());
    const nlohmann::json* w = json_at(it.value(), "pixel.worst_frame");
    if (w && json_at(it.value(), "pixel.pictures")) {
      double top = 0;
      for (const auto& f : it.value()["frames"])
        if (f["time"] == (*w)["time"] && json_get(f, "pixel.alpha.max").is_number()) top = json_get(f, "pixel.alpha.max").get<double>();
      top = std::max(1e-6, top);  // own_alpha_scale's
      s += "<figure id=\"worst-pixel-" + m + "\" class=\"worst-frame\" data-time=\"" + svg::fmt("%.17g", (*w)["time"].get<double>()) +
           "\"><img class=\"px\" src=\"" + img(it.key() + "/worst_alpha_error.png") + "\"" + sized() + " alt=\"" + m +
           " alpha error of its worst frame\">" + colour_bar(top, 4, "") + "<figcaption>" + m + ": the largest &alpha; RMSE, " +
           svg::fmt("%.4g", (*w)["alpha_rmse"].get<double>()) + ", at t = " + num((*w)["time"]) + "; |&alpha; &minus; &alpha;<sub>exact</sub>| on its own log scale, " +
           svg::fmt("%.2g", top * 1e-4) + " to " + svg::fmt("%.2g", top) + "</figcaption></figure>\n";
    }
    const nlohmann::json* where = json_at(it.value(), "popping.where");
    if (where && where->is_object() && where->contains("previous_time") && json_at(it.value(), "popping.pictures")) {
      const int x = (*where)["pixel"][0].get<int>(), y = (*where)["pixel"][1].get<int>();
      s += "<figure id=\"worst-popping-" + m + "\" class=\"worst-frame\" data-time=\"" + svg::fmt("%.17g", (*where)["time"].get<double>()) +
           "\"><img class=\"px\" src=\"" + img(it.key() + "/popping_before.png") + "\"" + sized() + " alt=\"" + m +
           " alpha before its worst pop\"> <img class=\"px\" src=\"" + img(it.key() + "/popping_after.png") + "\"" + sized() + " alt=\"" + m +
           " alpha after its worst pop\"><br>" + crop(it.key() + "/popping_before.png", x, y) + " " + crop(it.key() + "/popping_after.png", x, y) +
           "<figcaption>" + m + ": the worst popping pair, t = " + num((*where)["previous_time"]) + " &rarr; " + num((*where)["time"]) +
           " (score " + num(json_get(it.value(), "popping.score")) + "), pixel (" + std::to_string(x) + ", " + std::to_string(y) +
           "); &alpha; of each frame (black 0, white 1), whole and 8&times; at the pixel</figcaption></figure>\n";
    }
  }
  if (!s.empty()) h += "<h3 id=\"worst-frames\">Worst frames</h3>\n" + s;
}

// One per-frame measure: a curve per method, each frame a point that names
// itself on hover, each method's worst frame ringed; a click on a method in
// the legend hides it. Nothing when no frame has the measure.
void Page::frame_curve(const char* id, const char* path, const std::string& label, const std::string& axis, bool log, const char* pictures) {
  std::vector<double> ts, vs;
  for (const auto& t : r["times"]) ts.push_back(t.get<double>());
  for (auto it = r["results"].begin(); it != r["results"].end(); ++it)
    for (const auto& f : it.value()["frames"]) {
      const auto& v = json_get(f, path);
      if (v.is_number()) vs.push_back(v.get<double>());
    }
  if (vs.empty()) return;
  svg::Plot plot;
  plot.H = 300;
  plot.ax = svg::make_axis(ts, false);
  plot.ay = svg::make_axis(vs, log);
  std::string s = plot.open(label + " per frame", "time (s)", axis + (log ? " (log)" : ""));
  s.insert(4, std::string(" id=\"") + id + "\" class=\"plot\"");
  double lx = plot.L + 8;
  size_t k = 0;
  for (auto it = r["results"].begin(); it != r["results"].end(); ++it, ++k) {
    std::string d, dots;
    double worst = -1, wx = 0, wy = 0, wt = 0;
    for (const auto& f : it.value()["frames"]) {
      const auto& v = json_get(f, path);
      if (!v.is_number() || !plot.ay.drawable(v.get<double>())) continue;
      const double t = f["time"].get<double>(), px = plot.x(t), py = plot.y(v.get<double>());
      d += (d.empty() ? "M" : " L") + svg::fmt("%.1f", px) + " " + svg::fmt("%.1f", py);
      dots += "<circle data-t=\"" + svg::fmt("%.17g", t) + "\" cx=\"" + svg::fmt("%.1f", px) + "\" cy=\"" + svg::fmt("%.1f", py) +
              "\" r=\"3\" fill=\"" + svg::palette(k) + "\"><title>" + esc(it.key()) + ", t = " + svg::fmt("%.6g", t) + " s: " + esc(path) + " " +
              svg::fmt("%.4g", v.get<double>()) + "</title></circle>";
      if (v.get<double>() > worst) worst = v.get<double>(), wx = px, wy = py, wt = t;
    }
    s += "<g class=\"series\" data-series=\"" + esc(it.key()) + "\"><path d=\"" + d + "\" fill=\"none\" stroke=\"" + svg::palette(k) +
         "\" stroke-width=\"1.5\"/>" + dots;
    // The ring links to the worst frame's pictures, where the run wrote them.
    const bool linked = pictures && json_at(it.value(), std::string(pictures) + ".pictures");
    if (worst >= 0)
      s += (linked ? "<a class=\"worst-link\" href=\"#worst-" + std::string(pictures) + "-" + esc(it.key()) + "\">" : std::string()) +
           "<circle class=\"worst\" data-t=\"" + svg::fmt("%.17g", wt) + "\" cx=\"" + svg::fmt("%.1f", wx) + "\" cy=\"" + svg::fmt("%.1f", wy) +
           "\" r=\"7\" fill=\"" + (linked ? "transparent" : "none") + "\" stroke=\"" + svg::palette(k) + "\" stroke-width=\"1.5\"><title>" +
           esc(it.key()) + ": worst frame, t = " + svg::fmt("%.6g", wt) + " s" + (linked ? "; click for its pictures" : "") + "</title></circle>" +
           (linked ? "</a>" : "");
    s += "</g>\n";
    s += plot.legend(&lx, svg::palette(k), it.key(), it.key());
  }
  h += "<figure>" + s + "</svg><figcaption>" + esc(label) +
       " per frame, per method; a ring marks each method's worst frame" +
       (pictures ? std::string(" (a click on it shows that frame's pictures, under Worst frames)") : std::string()) +
       ", a point names itself on hover, a click on a method in the legend hides or shows it.</figcaption></figure>\n";
}

// The first frame's pictures, one viewer per method (kViewerScript): its
// render (the reference laid over it by a slider), its |alpha error| on
// its own scale (one tick away: every method on the run's shared scale)
// and HDR-FLIP, with the legends.
void Page::pictures() {
  h += "<h2>Pictures (first frame)</h2>\n";
  auto range = [](const nlohmann::json& sc) {
    const double top = sc["max"].get<double>();
    const int dec = sc["decades"].get<int>();
    return dec > 0 ? "log, " + svg::fmt("%.2g", top * std::pow(10.0, -dec)) + " to " + svg::fmt("%.2g", top) : "linear, 0 to " + svg::fmt("%.3g", top);
  };
  auto legend = [&](const nlohmann::json& sc, const std::string& what, const std::string& whose) {
    if (!sc.is_object()) return std::string();
    const double top = sc["max"].get<double>();
    const int dec = sc["decades"].get<int>();
    std::string ticks;
    if (dec > 0)
      for (int k = dec; k >= 0; --k) ticks += "<span>" + svg::fmt("%.2g", top * std::pow(10.0, -k)) + "</span>";
    else
      ticks = "<span>0</span><span>" + svg::fmt("%.3g", top / 2) + "</span><span>" + svg::fmt("%.3g", top) + "</span>";
    return "<figure class=\"legend\"><img src=\"" + img(sc["legend"].get<std::string>()) + "\" width=\"256\" height=\"12\" alt=\"" + esc(what) +
           " colour bar\"><div class=\"ticks\">" + ticks + "</div><figcaption>" + esc(what) + ": " +
           (dec > 0 ? "log scale over " + std::to_string(dec) + " decades" : std::string("linear")) + ", " +
           esc(sc["colour_map"].get<std::string>()) + " (OpenImageIO), " + whose + "</figcaption></figure>\n";
  };
  const nlohmann::json none;
  const nlohmann::json& heat = r.contains("heatmaps") ? r["heatmaps"] : none;
  const nlohmann::json& shared = heat.is_object() ? heat.value("alpha_error", none) : none;
  const nlohmann::json& own = heat.is_object() ? heat.value("alpha_error_by_method", none) : none;
  // Methods whose own scale is not the shared one (their shared picture is
  // alpha_error_shared.png); with none, there is nothing to toggle.
  auto differs = [&](const std::string& m) {
    return own.contains(m) && shared.is_object() && (own[m]["max"] != shared["max"] || own[m]["decades"] != shared["decades"]);
  };
  bool toggle = false;
  for (auto it = r["results"].begin(); it != r["results"].end(); ++it) toggle |= differs(it.key());
  if (heat.is_object()) {
    h += legend(shared, "|alpha error|", toggle ? "the shared scale: the largest error of any method" : "shared by every method");
    if (heat.contains("flip")) h += legend(heat["flip"], "HDR-FLIP", "shared by every method");
  }
  if (toggle)
    // A sibling of .pics, which the CSS rule #shared-scale:checked~.pics needs.
    h += "<br><input type=\"checkbox\" id=\"shared-scale\"><label for=\"shared-scale\"> Every method's |&alpha; error| on the shared "
         "scale (the legend's). Unticked, each method has its own scale, 4 decades below its largest error.</label>\n";
  h += "<p><label for=\"exposure\">Exposure of the renders and the reference: </label><input type=\"range\" id=\"exposure\" min=\"-8\" "
       "max=\"8\" step=\"0.5\" value=\"0\" disabled> <span id=\"exposure-value\">0</span> stops (from linear radiance in values.js; "
       "disabled where the images were too large for it)</p>\n";
  h += "<div class=\"pics\"><div><figure><img class=\"px\" id=\"reference-img\" src=\"" + img("reference.png") + "\"" + sized() +
       " alt=\"reference\"><figcaption>exact reference</figcaption></figure></div>\n";
  for (auto it = r["results"].begin(); it != r["results"].end(); ++it) {
    const std::string m = esc(it.key());
    h += "<div class=\"viewer\" data-method=\"" + m + "\"><h3>" + m + "</h3><figure class=\"swipe\"><div class=\"stack\"><img class=\"px main\" src=\"" +
         img(it.key() + "/render.png") + "\"" + sized() + " alt=\"" + m + " render\"><img class=\"px ref\" src=\"" + img("reference.png") +
         "\"" + sized() + " alt=\"reference over the render\"></div><input type=\"range\" class=\"swipe-pos\" min=\"0\" max=\"100\" value=\"0\" "
         "aria-label=\"" + m + ": how much of the reference to show over the render\"><figcaption>" + m +
         " render; drag the slider to lay the reference over it from the left</figcaption></figure><figure>";
    if (differs(it.key()))
      h += "<img class=\"px own\" src=\"" + img(it.key() + "/alpha_error.png") + "\"" + sized() + " alt=\"" + m +
           " alpha error, own scale\"><img class=\"px shared\" src=\"" + img(it.key() + "/alpha_error_shared.png") + "\"" + sized() + " alt=\"" +
           m + " alpha error, shared scale\">" + colour_bar(own[it.key()]["max"].get<double>(), own[it.key()]["decades"].get<int>(), "own") +
           colour_bar(shared["max"].get<double>(), shared["decades"].get<int>(), "shared") + "<figcaption>|&alpha; &minus; &alpha;<sub>exact</sub>|: <span class=\"own\">own scale, " +
           range(own[it.key()]) + "</span><span class=\"shared\">shared scale</span>";
    else
      h += "<img class=\"px\" src=\"" + img(it.key() + "/alpha_error.png") + "\"" + sized() + " alt=\"" + m +
           " alpha error\">" +
           (own.contains(it.key()) ? colour_bar(own[it.key()]["max"].get<double>(), own[it.key()]["decades"].get<int>(), "") : std::string()) +
           "<figcaption>|&alpha; &minus; &alpha;<sub>exact</sub>|" + (own.contains(it.key()) ? ": " + range(own[it.key()]) : "");
    h += "</figcaption></figure>";
    if (json_get(it.value()["frames"][0], "flip.hdr.mean").is_number() && heat.contains("flip"))
      h += "<figure><img class=\"px\" src=\"" + img(it.key() + "/flip.png") + "\"" + sized() + " alt=\"" + m +
           " HDR-FLIP\"><figcaption>HDR-" + std::string(html::kFlip) + "</figcaption></figure>";
    h += "<p class=\"probe\">Point at a picture: a magnifier (15&times;15 pixels, 8&times;) of each, and the pixel's &alpha;.</p></div>\n";
  }
  h += "</div>\n<script src=\"" + img("values.js") + "\"></script>\n" + kViewerScript;
}

}  // namespace

std::string html_report(const nlohmann::json& r, const ImageSource& src, const std::vector<ReportSection>& sections) {
  Page page{r, src, {}};
  page.header();
  page.differences();
  page.warnings();
  page.gates();
  page.summary();
  page.plots();
  page.pictures();
  std::string& h = page.h;
  // The metric groups' own sections (MetricGroup::report), in table order.
  for (const ReportSection& section : sections) h += section(r);
  h += "<p>Machine-readable: <a href=\"results.json\">results.json</a> (schema " + esc(r.value("schema", "")) + ").</p>\n";
  h += svg::kToggleScript;
  h += "</body></html>\n";
  return h;
}

}  // namespace sbv
