// The particles a camera ray may meet, found by projection instead of a
// BVH. Every camera ray leaves the eye, so a particle can only be met by
// the rays of pixels that its projected disc covers. Per particle and
// pixel row, the bins take the x-range of the disc (a conic, in double)
// over the rows' sample rays, for a sphere inflated past the exact test's
// rounding, and list the particle on the pixels whose sample rays that
// range reaches; spheres the conic cannot bound safely (crossing the eye
// plane, or too small against their distance) take their raster bounds
// (sphere_raster_bounds). Binned a band of rows at a time, each pixel's
// list nearest centre first (the reference: a ray's chords arrive nearly
// in order for the sweep) or in index order (exact_pairs: its pairs in
// particle order). Callers confirm each candidate with the exact test
// (ray_sphere_chord).
#pragma once

#include <sbv/scene/camera.h>

#include <cstdint>
#include <vector>

namespace sbv {

constexpr int kSphereBinRows = 8;  // rows per band

class SphereBins {
 public:
  // Each pixel's list nearest centre first (equal distances by index), or
  // in index order.
  enum class Order { nearest_first, index };
  // The rays of pixel (x, y) are those through (x + (i + 0.5) / spp,
  // y + (j + 0.5) / spp), 0 <= i, j < spp: the reference's samples, the
  // centre for spp 1.
  SphereBins(const View& view, const std::vector<ViewParticle>& particles, int spp, Order order = Order::nearest_first);

  // One band's pixels and their candidates; reused from band to band.
  struct Span {
    const unsigned* ids;
    size_t n;
  };
  struct RowSpan {
    int x0, x1;  // pixels [x0, x1) of one row
  };
  struct Cells {
    int y0 = 0, rows = 0, width = 0;
    std::vector<uint32_t> start;   // pixel i's candidates: ids[start[i], start[i + 1]), i = (y - y0) width + x
    std::vector<unsigned> ids;
    std::vector<uint32_t> cursor;  // scratch of fill()
    std::vector<RowSpan> spans;    // scratch of fill(): per band particle and row
    Span at(int x, int y) const {
      const size_t i = size_t(y - y0) * size_t(width) + size_t(x);
      return {ids.data() + start[i], size_t(start[i + 1] - start[i])};
    }
  };
  // Band k: rows [k kSphereBinRows, min(height, (k + 1) kSphereBinRows)).
  void fill(int k, Cells* c) const;
  int bands() const { return bands_; }

  // The projected disc of one particle, for its rows' x-ranges.
  struct Disc {
    PixelRect box;         // sphere_raster_bounds
    bool conic = false;    // false: every row takes box's columns
    vec3 p{0.0};
    double r2 = 0.0;       // inflated radius, squared
    double c = 0.0;        // |p|^2 - r2 > 0
    double a = 0.0;        // Py^2 + Pz^2 - r2 > 0
    double u_lo = 0.0, u_hi = 0.0;  // the disc's x-slope range
    double w_lo = 0.0, w_hi = 0.0;  // y-slopes where it is reached
  };

 private:
  RowSpan row_span(const Disc& d, int y) const;

  View view_;
  int spp_, bands_;
  std::vector<Disc> discs_;
  std::vector<uint32_t> band_start_;  // band k's particles: band_ids_[band_start_[k], band_start_[k + 1])
  std::vector<unsigned> band_ids_;    // in the pixels' order
};

}  // namespace sbv
