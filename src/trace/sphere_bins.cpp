#include "trace/sphere_bins.h"

#include "util/radix_sort.h"

#include <algorithm>

namespace sbv {

namespace {

bool empty(const PixelRect& b) { return b.x1 <= b.x0 || b.y1 <= b.y0; }

}  // namespace

SphereBins::SphereBins(const std::vector<ViewParticle>& particles, const std::vector<PixelRect>& bounds, int width, int height)
    : bounds_(bounds), width_(width), height_(height), bands_((height + kSphereBinRows - 1) / kSphereBinRows) {
  // Nearest centre first; equal distances by index (a stable sort): one order.
  std::vector<RadixItem> order(particles.size()), tmp;
  for (size_t i = 0; i < particles.size(); ++i) order[i] = RadixItem{radix_key(particles[i].distance), uint32_t(i)};
  radix_sort(order, tmp);
  // Each band's particles in that order: counted, then filled.
  band_start_.assign(size_t(bands_) + 1, 0);
  for (const RadixItem& it : order) {
    const PixelRect& b = bounds_[it.index];
    if (empty(b)) continue;
    for (int k = b.y0 / kSphereBinRows; k <= (b.y1 - 1) / kSphereBinRows; ++k) ++band_start_[size_t(k) + 1];
  }
  for (int k = 0; k < bands_; ++k) band_start_[size_t(k) + 1] += band_start_[size_t(k)];
  band_ids_.resize(band_start_.back());
  std::vector<uint32_t> at(band_start_.begin(), band_start_.end() - 1);
  for (const RadixItem& it : order) {
    const PixelRect& b = bounds_[it.index];
    if (empty(b)) continue;
    for (int k = b.y0 / kSphereBinRows; k <= (b.y1 - 1) / kSphereBinRows; ++k) band_ids_[at[size_t(k)]++] = it.index;
  }
}

void SphereBins::fill(int k, Cells* c) const {
  c->y0 = k * kSphereBinRows;
  c->rows = std::min(kSphereBinRows, height_ - c->y0);
  c->width = width_;
  const size_t w = size_t(width_);
  c->start.assign(w * size_t(c->rows) + 1, 0);
  const uint32_t first = band_start_[size_t(k)], last = band_start_[size_t(k) + 1];
  auto rows_of = [&](const PixelRect& b, int* r0, int* r1) {
    *r0 = std::max(b.y0, c->y0) - c->y0;
    *r1 = std::min(b.y1, c->y0 + c->rows) - c->y0;
  };
  // Counts (pixel i's in start[i + 1]), their prefix sums, then the ids.
  uint32_t* count = c->start.data() + 1;
  for (uint32_t j = first; j < last; ++j) {
    const PixelRect& b = bounds_[band_ids_[j]];
    int r0, r1;
    rows_of(b, &r0, &r1);
    for (int r = r0; r < r1; ++r)
      for (int x = b.x0; x < b.x1; ++x) ++count[size_t(r) * w + size_t(x)];
  }
  for (size_t i = 1; i < c->start.size(); ++i) c->start[i] += c->start[i - 1];
  c->ids.resize(c->start.back());
  c->cursor.assign(c->start.begin(), c->start.end() - 1);
  for (uint32_t j = first; j < last; ++j) {
    const unsigned id = band_ids_[j];
    const PixelRect& b = bounds_[id];
    int r0, r1;
    rows_of(b, &r0, &r1);
    for (int r = r0; r < r1; ++r)
      for (int x = b.x0; x < b.x1; ++x) c->ids[c->cursor[size_t(r) * w + size_t(x)]++] = id;
  }
}

}  // namespace sbv
