// A deterministic, watertight triangle rasterizer as a GPU runs one:
// vertices snapped to 1/256 pixel, exact integer edge functions, pixel
// centres at (i + 0.5, j + 0.5), the top-left fill rule; and clipping of
// camera-space polygons against the near plane.
#pragma once

#include <sbv/math/math.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <tuple>

namespace sbv {

constexpr int kSubpixelBits = 8;  // 1/256 pixel, like common GPUs

// Screen-space barycentrics of a covered pixel centre.
struct Fragment {
  int x = 0, y = 0;
  double b0 = 0, b1 = 0, b2 = 0;  // sum to 1, linear in screen space
};

// Calls frag(const Fragment&) for every pixel centre inside the triangle
// (raster coordinates, any winding), restricted to rows [row0, row1) and
// columns [0, width). A pixel centre on an edge shared by two triangles is
// drawn by exactly one of them.
template <class F>
void raster_triangle(const vec2& p0, const vec2& p1, const vec2& p2, int width, int row0, int row1, F&& frag);

// The pixels of an axis-aligned screen rectangle: [x0, x1) x [y0, y1).
struct PixelBox {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

// If the four raster points q (in order around) snap to an axis-aligned
// rectangle, writes to `box` exactly the pixels that raster_triangle draws
// for the fan (q0, q1, q2), (q0, q2, q3), clamped to [0, width) x
// [0, height), and returns true: a pixel centre on the left or top edge is
// in, one on the right or bottom edge is out (the top-left rule). Lets a
// camera-facing quad be drawn as spans, with the same fragments.
bool snapped_box(const vec2 q[4], int width, int height, PixelBox* box);

// A camera-space polygon vertex carrying up to 8 floats of attributes that
// are interpolated linearly in camera space when clipping.
struct ClipVertex {
  vec3 p{0.0};
  float attr[8] = {0, 0, 0, 0, 0, 0, 0, 0};
};

// Clips a convex polygon (n <= 8 vertices) to view depth -p.z >= znear.
// Writes at most n + 1 vertices to out; returns their count. The cut point
// of an edge does not depend on the edge's direction, so two polygons that
// share an edge share its cut point bit for bit.
int clip_near(const ClipVertex* in, int n, double znear, ClipVertex* out);

// ---- implementation ------------------------------------------------------

namespace detail {
using i128 = __int128;
inline int64_t snap(double v) {
  // Clamp far outside any image (the guard band) so products stay exact.
  const double lim = double(int64_t(1) << 40);
  return int64_t(std::llround(std::clamp(v * (1 << kSubpixelBits), -lim, lim)));
}
inline i128 edge(int64_t ax, int64_t ay, int64_t bx, int64_t by, int64_t px, int64_t py) {
  return i128(bx - ax) * i128(py - ay) - i128(by - ay) * i128(px - ax);
}
// Top-left rule for y-down raster with positive-area orientation: a top
// edge is horizontal going right, a left edge goes up.
inline bool top_left(int64_t ax, int64_t ay, int64_t bx, int64_t by) {
  return (ay == by && bx > ax) || by < ay;
}
}  // namespace detail

template <class F>
void raster_triangle(const vec2& p0, const vec2& p1, const vec2& p2, int width, int row0, int row1, F&& frag) {
  using namespace detail;
  int64_t x[3] = {snap(p0.x), snap(p1.x), snap(p2.x)};
  int64_t y[3] = {snap(p0.y), snap(p1.y), snap(p2.y)};
  i128 area = edge(x[0], y[0], x[1], y[1], x[2], y[2]);
  if (area == 0) return;
  int idx[3] = {0, 1, 2};
  if (area < 0) {
    std::swap(idx[1], idx[2]);
    area = -area;
  }
  const int64_t ax = x[idx[0]], ay = y[idx[0]], bx = x[idx[1]], by = y[idx[1]], cx = x[idx[2]], cy = y[idx[2]];
  const int64_t one = int64_t(1) << kSubpixelBits, half = one / 2;
  // Pixel range whose centres may be inside.
  auto lo = [&](int64_t v) { return int64_t(std::floor(double(v - half) / double(one))); };
  const int64_t minx = std::max<int64_t>(0, lo(std::min({ax, bx, cx})));
  const int64_t maxx = std::min<int64_t>(width - 1, lo(std::max({ax, bx, cx})) + 1);
  const int64_t miny = std::max<int64_t>(row0, lo(std::min({ay, by, cy})));
  const int64_t maxy = std::min<int64_t>(row1 - 1, lo(std::max({ay, by, cy})) + 1);
  if (minx > maxx || miny > maxy) return;
  const bool tl0 = top_left(bx, by, cx, cy), tl1 = top_left(cx, cy, ax, ay), tl2 = top_left(ax, ay, bx, by);
  const double inv_area = 1.0 / double(area);
  Fragment f;
  for (int64_t j = miny; j <= maxy; ++j) {
    const int64_t py = j * one + half;
    for (int64_t i = minx; i <= maxx; ++i) {
      const int64_t px = i * one + half;
      const i128 w0 = edge(bx, by, cx, cy, px, py);
      const i128 w1 = edge(cx, cy, ax, ay, px, py);
      const i128 w2 = edge(ax, ay, bx, by, px, py);
      if (w0 < 0 || w1 < 0 || w2 < 0) continue;
      if ((w0 == 0 && !tl0) || (w1 == 0 && !tl1) || (w2 == 0 && !tl2)) continue;
      f.x = int(i);
      f.y = int(j);
      double b[3];
      b[idx[0]] = double(w0) * inv_area;
      b[idx[1]] = double(w1) * inv_area;
      b[idx[2]] = double(w2) * inv_area;
      f.b0 = b[0];
      f.b1 = b[1];
      f.b2 = b[2];
      frag(f);
    }
  }
}

}  // namespace sbv
