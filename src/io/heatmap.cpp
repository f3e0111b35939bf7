#include <sbv/io/heatmap.h>

#include <sbv/io/image_backend.h>
#include <sbv/util/error.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <mutex>

namespace sbv {
namespace {

// Each map sampled once from OpenImageIO at 256 levels.
const std::vector<uint8_t>& lut(ColourMap m) {
  static std::array<std::vector<uint8_t>, 3> luts;
  static std::once_flag once[3];
  const size_t i = size_t(m);
  std::call_once(once[i], [&] { luts[i] = image_backend().colour_map_lut(to_string(m)); });
  return luts[i];
}

void colour(double t, const std::vector<uint8_t>& l, uint8_t* rgb) {
  const size_t i = size_t(std::lround(std::clamp(t, 0.0, 1.0) * 255.0));
  for (int c = 0; c < 3; ++c) rgb[c] = l[i * 3 + size_t(c)];
}

}  // namespace

const char* to_string(ColourMap m) {
  switch (m) {
    case ColourMap::inferno: return "inferno";
    case ColourMap::magma: return "magma";
    case ColourMap::viridis: return "viridis";
  }
  return "inferno";
}

double heat_position(double v, const HeatScale& s) {
  if (!std::isfinite(v)) return std::nan("");
  const double top = s.max > 0 ? s.max : 1.0;
  if (s.decades <= 0) return std::clamp(v / top, 0.0, 1.0);
  if (!(v > 0)) return 0.0;
  return std::clamp(1.0 + std::log10(v / top) / double(s.decades), 0.0, 1.0);
}

void write_heatmap_png(const std::string& path, const std::vector<double>& values, int w, int h, const HeatScale& scale,
                       ColourMap map, const std::string& description) {
  const std::vector<uint8_t>& l = lut(map);
  std::vector<uint8_t> px(size_t(w) * size_t(h) * 3);
  for (size_t i = 0; i < size_t(w) * size_t(h); ++i) {
    const double t = heat_position(values[i], scale);
    uint8_t* p = &px[i * 3];
    if (std::isnan(t)) p[0] = 255, p[1] = 0, p[2] = 255;
    else colour(t, l, p);
  }
  image_backend().write_png_rgb8(path, w, h, px, description);
}

void write_colour_bar_png(const std::string& path, ColourMap map) {
  const std::vector<uint8_t>& l = lut(map);
  const int w = 256, h = 12;
  std::vector<uint8_t> px(size_t(w) * size_t(h) * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) colour(double(x) / 255.0, l, &px[(size_t(y) * w + size_t(x)) * 3]);
  image_backend().write_png_rgb8(path, w, h, px, std::string("colour bar of ") + to_string(map) + ", 0 at the left");
}

}  // namespace sbv
