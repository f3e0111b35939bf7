// The particles a camera ray may meet, found by projection instead of a
// BVH: every camera ray leaves the eye, so the particles that any ray
// through a pixel (its centre or a sample) can meet are among those whose
// projected raster bounds hold the pixel (sphere_raster_bounds: the whole
// projection and a pixel to spare). Binned a band of rows at a time, each
// pixel's list nearest centre first, so that a ray's chords arrive nearly
// in order for the sweep. Callers confirm each candidate with the exact
// test (ray_sphere_chord).
#pragma once

#include "scene/camera.h"

#include <cstdint>
#include <vector>

namespace sbv {

constexpr int kSphereBinRows = 8;  // rows per band

class SphereBins {
 public:
  // `bounds[i]` is sphere_raster_bounds of particles[i] in a width x height
  // view. Keeps a reference to `bounds`.
  SphereBins(const std::vector<ViewParticle>& particles, const std::vector<PixelRect>& bounds, int width, int height);

  // One band's pixels and their candidates; reused from band to band.
  struct Span {
    const unsigned* ids;
    size_t n;
  };
  struct Cells {
    int y0 = 0, rows = 0, width = 0;
    std::vector<uint32_t> start;   // pixel i's candidates: ids[start[i], start[i + 1]), i = (y - y0) width + x
    std::vector<unsigned> ids;
    std::vector<uint32_t> cursor;  // scratch of fill()
    Span at(int x, int y) const {
      const size_t i = size_t(y - y0) * size_t(width) + size_t(x);
      return {ids.data() + start[i], size_t(start[i + 1] - start[i])};
    }
  };
  // Band k: rows [k kSphereBinRows, min(height, (k + 1) kSphereBinRows)).
  void fill(int k, Cells* c) const;
  int bands() const { return bands_; }

 private:
  const std::vector<PixelRect>& bounds_;
  int width_, height_, bands_;
  std::vector<uint32_t> band_start_;  // band k's particles: band_ids_[band_start_[k], band_start_[k + 1])
  std::vector<unsigned> band_ids_;    // nearest centre first
};

}  // namespace sbv
