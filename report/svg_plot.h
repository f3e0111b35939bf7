// What the SVG plots share: number formatting, a colour palette, axes
// (log decades or linear steps) and the frame, grid and labels around a
// plot area.
#pragma once

#include <sbv/util/html.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace sbv::svg {

inline std::string fmt(const char* f, double x) {
  char b[64];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

// Okabe-Ito, distinguishable with the common colour-vision deficiencies.
inline const char* palette(size_t i) {
  static const char* const kColours[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442"};
  return kColours[i % 8];
}

// An axis: the data range widened to whole decades (log) or padded by 5 %.
struct Axis {
  bool log = true;
  double lo = 0, hi = 1;  // in axis units (log10 of the value when log)
  bool drawable(double v) const { return std::isfinite(v) && (!log || v > 0); }
  // v mapped to [a, b] (clamped to the range).
  double map(double v, double a, double b) const {
    const double u = log ? std::log10(v) : v;
    return a + (std::clamp(u, lo, hi) - lo) / (hi - lo) * (b - a);
  }
  // Tick positions in axis units, at most `most` of them: whole decades
  // (every k-th when there are many), or round linear steps (1, 2 or 5
  // times a power of ten), so that labels name the values they sit on.
  std::vector<double> ticks(int most) const {
    std::vector<double> u;
    most = std::max(most, 2);
    if (log && std::abs(lo - std::round(lo)) < 1e-9 && std::abs(hi - std::round(hi)) < 1e-9) {
      const int n = int(std::lround(hi - lo)), every = std::max(1, (n + most - 2) / (most - 1));
      for (int k = 0; k <= n; k += every) u.push_back(lo + k);
      return u;
    }
    if (log) {  // a fitted log axis: its decades, else 1-2-5 or every digit of them
      auto inside = [&](const std::vector<int>& mantissas) {
        std::vector<double> c;
        for (double k = std::floor(lo); k <= std::ceil(hi); k += 1)
          for (int m : mantissas)
            if (const double t = k + std::log10(double(m)); t >= lo - 1e-12 && t <= hi + 1e-12) c.push_back(t);
        return c;
      };
      u = inside({1});
      if (u.size() >= 3) {
        std::vector<double> thin;
        const size_t every = std::max<size_t>(1, (u.size() + size_t(most) - 2) / size_t(most - 1));
        for (size_t k = 0; k < u.size(); k += every) thin.push_back(u[k]);
        return thin;
      }
      for (const std::vector<int>& m : {std::vector<int>{1, 2, 5}, {1, 2, 3, 4, 5, 6, 7, 8, 9}}) {
        const std::vector<double> c = inside(m);
        if (int(c.size()) > most) break;
        u = c;
        if (u.size() >= 3) break;
      }
      return u;
    }
    const double raw = (hi - lo) / (most - 1), p = std::pow(10.0, std::floor(std::log10(raw)));
    const double step = raw <= p ? p : raw <= 2 * p ? 2 * p : raw <= 5 * p ? 5 * p : 10 * p;
    for (double k = std::ceil(lo / step); k * step <= hi + 1e-9 * step; k += 1) u.push_back(k * step);
    return u;
  }
  // A tick's label: 0.001 to 10000 as plain numbers, other decades as 1e-7.
  std::string label(double u) const {
    char b[32];
    if (!log) {
      std::snprintf(b, sizeof b, "%.6g", std::abs(u) < 1e-12 * std::max(std::abs(lo), std::abs(hi)) ? 0.0 : u);
      return b;
    }
    const long k = std::lround(std::floor(u + 1e-9));
    const int m = int(std::lround(std::pow(10.0, u - double(k))));
    if (k >= -3 && k <= 4) std::snprintf(b, sizeof b, "%g", double(m) * std::pow(10.0, double(k)));
    else std::snprintf(b, sizeof b, "%de%ld", m, k);
    return b;
  }
};
// tight: a log axis fitted to the data (5 % of its span, at least a tenth
// of a decade, each side) instead of widened to whole decades.
inline Axis make_axis(const std::vector<double>& v, bool log, bool tight = false) {
  Axis a;
  a.log = log;
  double lo = INFINITY, hi = -INFINITY;
  for (double x : v) {
    if (!a.drawable(x)) continue;
    const double u = log ? std::log10(x) : x;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  if (!std::isfinite(lo)) lo = 0, hi = 1;
  if (log && tight) {
    const double pad = std::max(0.1, 0.05 * (hi - lo));
    lo -= pad, hi += pad;
  } else if (log) {
    lo = std::floor(lo);
    hi = std::max(std::ceil(hi), lo + 1);
  } else {
    const double pad = std::max(1e-9, 0.05 * (hi - lo));
    lo -= pad, hi += pad;
  }
  a.lo = lo, a.hi = hi;
  return a;
}

// A W x H plot: margins, axes, and the opening <svg> with frame, grid,
// tick labels and axis titles; points are placed with x() and y().
struct Plot {
  double W = 760, H = 470, L = 80, R = 20, T = 34, B = 56;
  Axis ax, ay;
  double x(double v) const { return ax.map(v, L, W - R); }
  double y(double v) const { return ay.map(v, H - B, T); }

  std::string open(const std::string& title, const std::string& xlabel, const std::string& ylabel) const {
    using html::esc;
    std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + fmt("%.0f", W) + "\" height=\"" + fmt("%.0f", H) +
                    "\" viewBox=\"0 0 " + fmt("%.0f", W) + " " + fmt("%.0f", H) + "\" font-family=\"sans-serif\" font-size=\"11\" role=\"img\">\n";
    s += "<title>" + esc(title) + "</title>\n";
    // The frame carries its axes' ranges (in log10 units on a log axis), so
    // that a test can read back where a point lies on them.
    s += "<rect class=\"frame\" data-x=\"" + fmt("%.17g", ax.lo) + " " + fmt("%.17g", ax.hi) + " " + (ax.log ? "log" : "linear") +
         "\" data-y=\"" + fmt("%.17g", ay.lo) + " " + fmt("%.17g", ay.hi) + " " + (ay.log ? "log" : "linear") + "\" x=\"" + fmt("%.0f", L) +
         "\" y=\"" + fmt("%.0f", T) + "\" width=\"" + fmt("%.0f", W - L - R) + "\" height=\"" + fmt("%.0f", H - T - B) +
         "\" fill=\"#fff\" stroke=\"#888\"/>\n";
    // About one label per 70 px across, per 30 px up.
    for (double u : ax.ticks(int((W - L - R) / 70))) {
      const double px = L + (u - ax.lo) / (ax.hi - ax.lo) * (W - L - R);
      s += "<line x1=\"" + fmt("%.1f", px) + "\" y1=\"" + fmt("%.0f", T) + "\" x2=\"" + fmt("%.1f", px) + "\" y2=\"" + fmt("%.0f", H - B) +
           "\" stroke=\"#eee\"/><text class=\"xtick\" data-v=\"" + fmt("%.17g", ax.log ? std::pow(10.0, u) : u) + "\" x=\"" +
           fmt("%.1f", px) + "\" y=\"" + fmt("%.0f", H - B + 16) + "\" text-anchor=\"middle\">" +
           ax.label(u) + "</text>\n";
    }
    for (double u : ay.ticks(int((H - T - B) / 30))) {
      const double py = H - B - (u - ay.lo) / (ay.hi - ay.lo) * (H - T - B);
      s += "<line x1=\"" + fmt("%.0f", L) + "\" y1=\"" + fmt("%.1f", py) + "\" x2=\"" + fmt("%.0f", W - R) + "\" y2=\"" + fmt("%.1f", py) +
           "\" stroke=\"#eee\"/><text x=\"" + fmt("%.0f", L - 6) + "\" y=\"" + fmt("%.1f", py + 4) + "\" text-anchor=\"end\">" +
           ay.label(u) + "</text>\n";
    }
    s += "<text x=\"" + fmt("%.0f", (L + W - R) / 2) + "\" y=\"" + fmt("%.0f", H - 12) + "\" text-anchor=\"middle\">" + esc(xlabel) + "</text>\n";
    s += "<text transform=\"translate(16 " + fmt("%.0f", (T + H - B) / 2) + ") rotate(-90)\" text-anchor=\"middle\">" + esc(ylabel) +
         "</text>\n";
    return s;
  }

  // A legend entry above the plot area, at *lx (advanced past it). With a
  // series name, a click on it hides and shows the plot's elements of
  // that data-series (kToggleScript).
  std::string legend(double* lx, const char* colour, const std::string& name, const std::string& series = "") const {
    const std::string s = (series.empty() ? "<g>" : "<g class=\"legend-item\" data-series=\"" + html::esc(series) + "\" style=\"cursor:pointer\">") +
                          "<circle cx=\"" + fmt("%.0f", *lx) + "\" cy=\"" + fmt("%.0f", T - 14) + "\" r=\"4\" fill=\"" + colour +
                          "\"/><text x=\"" + fmt("%.0f", *lx + 7) + "\" y=\"" + fmt("%.0f", T - 10) + "\">" + html::esc(name) + "</text></g>\n";
    *lx += 14 + 6.5 * double(name.size());
    return s;
  }
};

// Once per page: a click on a legend item (class legend-item) hides or
// shows its plot's elements with the same data-series, and dims the item.
inline const char* const kToggleScript =
    "<script>document.addEventListener('click',e=>{const g=e.target.closest&&e.target.closest('.legend-item');if(!g)return;"
    "const off=g.classList.toggle('off');g.style.opacity=off?0.35:1;"
    "for(const el of g.ownerSVGElement.querySelectorAll('[data-series]'))"
    "if(el!==g&&!el.classList.contains('legend-item')&&el.dataset.series===g.dataset.series)el.style.display=off?'none':'';});</script>\n";

}  // namespace sbv::svg
