#include "io/heatmap.h"


#include "io/image_backend.h"
#include "util/error.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>

namespace sbv {
namespace {

// 3x5 pixel font: 5 rows of 3 bits per glyph, top row first.
struct Glyph {
  char c;
  uint16_t rows[5];
};
constexpr Glyph kFont[] = {
    {'0', {7, 5, 5, 5, 7}}, {'1', {2, 6, 2, 2, 7}}, {'2', {7, 1, 7, 4, 7}}, {'3', {7, 1, 7, 1, 7}}, {'4', {5, 5, 7, 1, 1}},
    {'5', {7, 4, 7, 1, 7}}, {'6', {7, 4, 7, 5, 7}}, {'7', {7, 1, 1, 1, 1}}, {'8', {7, 5, 7, 5, 7}}, {'9', {7, 5, 7, 1, 7}},
    {'A', {2, 5, 7, 5, 5}}, {'B', {6, 5, 6, 5, 6}}, {'C', {7, 4, 4, 4, 7}}, {'D', {6, 5, 5, 5, 6}}, {'E', {7, 4, 6, 4, 7}},
    {'F', {7, 4, 6, 4, 4}}, {'G', {7, 4, 5, 5, 7}}, {'H', {5, 5, 7, 5, 5}}, {'I', {7, 2, 2, 2, 7}}, {'J', {1, 1, 1, 5, 7}},
    {'K', {5, 5, 6, 5, 5}}, {'L', {4, 4, 4, 4, 7}}, {'M', {5, 7, 7, 5, 5}}, {'N', {6, 5, 5, 5, 5}}, {'O', {7, 5, 5, 5, 7}},
    {'P', {7, 5, 7, 4, 4}}, {'Q', {7, 5, 5, 7, 1}}, {'R', {7, 5, 6, 5, 5}}, {'S', {7, 4, 7, 1, 7}}, {'T', {7, 2, 2, 2, 2}},
    {'U', {5, 5, 5, 5, 7}}, {'V', {5, 5, 5, 5, 2}}, {'W', {5, 5, 7, 7, 5}}, {'X', {5, 5, 2, 5, 5}}, {'Y', {5, 5, 2, 2, 2}},
    {'Z', {7, 1, 2, 4, 7}}, {'.', {0, 0, 0, 0, 2}}, {'-', {0, 0, 7, 0, 0}}, {'+', {0, 2, 7, 2, 0}}, {'/', {1, 1, 2, 4, 4}},
    {':', {0, 2, 0, 2, 0}}, {'(', {1, 2, 2, 2, 1}}, {')', {4, 2, 2, 2, 4}}, {'%', {5, 1, 2, 4, 5}}, {' ', {0, 0, 0, 0, 0}},
};

// OpenImageIO's magma (ImageBufAlgo::color_map), sampled once at 256 levels.
const std::vector<uint8_t>& magma_lut() {
  static const std::vector<uint8_t> lut = image_backend().magma_lut();
  return lut;
}

void colour(double t, uint8_t* rgb, ColourMap map) {
  if (map == ColourMap::magma) {
    const size_t i = size_t(std::lround(std::clamp(t, 0.0, 1.0) * 255.0));
    for (int c = 0; c < 3; ++c) rgb[c] = magma_lut()[i * 3 + size_t(c)];
    return;
  }
  // Inferno-like, 6 stops (black -> purple -> red -> orange -> yellow -> white).
  static const double stops[6][3] = {{0, 0, 4}, {87, 16, 110}, {188, 55, 84}, {249, 142, 9}, {245, 219, 76}, {252, 255, 164}};
  t = std::clamp(t, 0.0, 1.0) * 5.0;
  const int i = std::min(4, int(t));
  const double f = t - i;
  for (int c = 0; c < 3; ++c) rgb[c] = uint8_t(std::lround(stops[i][c] * (1 - f) + stops[i + 1][c] * f));
}

void text(std::vector<uint8_t>& px, int w, int h, int x, int y, const std::string& s, int scale) {
  for (char ch : s) {
    const char u = char(std::toupper(static_cast<unsigned char>(ch)));
    const Glyph* g = nullptr;
    for (const auto& f : kFont)
      if (f.c == u) g = &f;
    if (g) {
      for (int r = 0; r < 5; ++r)
        for (int c = 0; c < 3; ++c)
          if (g->rows[r] & (4 >> c))
            for (int sy = 0; sy < scale; ++sy)
              for (int sx = 0; sx < scale; ++sx) {
                const int X = x + c * scale + sx, Y = y + r * scale + sy;
                if (X >= 0 && X < w && Y >= 0 && Y < h) std::fill_n(&px[(size_t(Y) * size_t(w) + size_t(X)) * 3], 3, uint8_t(255));
              }
    }
    x += 4 * scale;
  }
}

}  // namespace

void write_heatmap_png(const std::string& path, const std::vector<double>& values, int w, int h, double vmax,
                       const std::string& label, ColourMap map) {
  const int legend = 28, W = std::max(w, 160), H = h + legend;
  std::vector<uint8_t> px(size_t(W) * size_t(H) * 3, 40);
  if (!(vmax > 0)) vmax = 1.0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double v = values[size_t(y) * size_t(w) + size_t(x)];
      uint8_t* p = &px[(size_t(y) * size_t(W) + size_t(x)) * 3];
      if (!std::isfinite(v)) { p[0] = 255; p[1] = 0; p[2] = 255; continue; }
      colour(v / vmax, p, map);
    }
  // Legend: bar over the width, the scale at its ends, the label above.
  const int bar_y = h + 16, bar_x0 = 4, bar_x1 = W - 4;
  for (int y = bar_y; y < bar_y + 8 && y < H; ++y)
    for (int x = bar_x0; x < bar_x1; ++x) colour(double(x - bar_x0) / double(bar_x1 - bar_x0 - 1), &px[(size_t(y) * size_t(W) + size_t(x)) * 3], map);
  char hi[32];
  std::snprintf(hi, sizeof hi, "%.3g", vmax);
  text(px, W, H, 4, h + 4, "0", 2);
  text(px, W, H, W - 4 - 8 * int(std::string(hi).size()), h + 4, hi, 2);
  text(px, W, H, 16, h + 6, label, 1);
  image_backend().write_png_rgb8(path, W, H, px);
}

}  // namespace sbv
