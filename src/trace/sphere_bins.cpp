#include <sbv/trace/sphere_bins.h>

#include <sbv/util/radix_sort.h>

#include <algorithm>
#include <cmath>

namespace sbv {

namespace {

bool empty(const PixelRect& b) { return b.x1 <= b.x0 || b.y1 <= b.y0; }

// Margins: the sphere grows by 1e-7 r + 1e-9 |P| (far past the exact
// test's rounding, ~1e-16 |P|, and past the rounding of the roots below
// near a row's tangency, where the inflation keeps the discriminant well
// above its error); the ranges by 1e-3 pixel.
constexpr double kInflate = 1e-7, kInflateDistance = 1e-9, kPixelMargin = 1e-3;

// The disc of a sphere of radius r at p (camera space, in front of the eye
// with room to spare) in slope coordinates (u, w): direction (u, w, -1).
SphereBins::Disc make_disc(const View& view, const vec3& p, double r) {
  SphereBins::Disc d;
  d.box = sphere_raster_bounds(view, p, r);
  const double len = glm::length(p), depth = -p.z;
  const double ri = r * (1.0 + kInflate) + kInflateDistance * len;
  // The conic is well conditioned when the sphere is clear of the eye plane
  // and not vanishingly small against its distance; else the box.
  if (!d.box.bounded || empty(d.box) || !(depth - ri > 1e-3 * (depth + ri)) || !(r > 1e-6 * len) || !std::isfinite(len))
    return d;
  d.conic = true;
  d.p = p;
  d.r2 = ri * ri;
  d.c = (len - ri) * (len + ri);
  const double h = std::hypot(p.y, p.z);
  d.a = (h - ri) * (h + ri);
  // Extreme x-slopes: tangent planes x + s z = 0 through the y axis,
  // (Px - s depth)^2 = ri^2 (1 + s^2); stable roots as in
  // sphere_raster_bounds. Each touches the sphere at T = p - (n.p) n,
  // n = (1, 0, s) / |.|, whose y-slope is where the disc reaches it.
  const double A = (depth - ri) * (depth + ri), B = p.x * depth, D = ri * std::sqrt(A + p.x * p.x),
               C = (p.x - ri) * (p.x + ri);
  const double big = B >= 0.0 ? B + D : B - D;
  const double s1 = big / A, s2 = big != 0.0 ? C / big : s1;
  d.u_lo = std::min(s1, s2);
  d.u_hi = std::max(s1, s2);
  auto w_at = [&](double s) {
    const double norm = std::sqrt(1.0 + s * s), np = (p.x + s * p.z) / norm;
    return p.y / -(p.z - np * s / norm);
  };
  d.w_lo = w_at(d.u_lo);
  d.w_hi = w_at(d.u_hi);
  return d;
}

// The disc's x-slopes at y-slope w: [*lo, *hi]; false if it has none.
bool roots_at(const SphereBins::Disc& d, double w, double* lo, double* hi) {
  // (Px u + k)^2 >= c (u^2 + w^2 + 1), k = Py w - Pz: a u^2 - 2 Px k u - C <= 0.
  const double k = d.p.y * w - d.p.z;
  const double C = k * k - d.c * (w * w + 1.0), b = d.p.x * k;
  const double disc = b * b + d.a * C;
  if (!(disc >= 0.0)) return false;
  const double q = b >= 0.0 ? b + std::sqrt(disc) : b - std::sqrt(disc);
  const double u1 = q / d.a, u2 = q != 0.0 ? -C / q : u1;
  *lo = std::min(u1, u2);
  *hi = std::max(u1, u2);
  return true;
}

}  // namespace

SphereBins::SphereBins(const View& view, const std::vector<ViewParticle>& particles, int spp, Order pixel_order)
    : view_(view), spp_(std::max(1, spp)), bands_((view.height + kSphereBinRows - 1) / kSphereBinRows) {
  discs_.resize(particles.size());
  for (size_t i = 0; i < particles.size(); ++i) discs_[i] = make_disc(view, particles[i].p, particles[i].r);
  // Nearest centre first, equal distances by index (a stable sort): one
  // order. Or the index's.
  std::vector<RadixItem> order(particles.size()), tmp;
  for (size_t i = 0; i < particles.size(); ++i)
    order[i] = RadixItem{pixel_order == Order::nearest_first ? radix_key(particles[i].distance) : 0u, uint32_t(i)};
  radix_sort(order, tmp);
  // Each band's particles in that order: counted, then filled.
  band_start_.assign(size_t(bands_) + 1, 0);
  for (const RadixItem& it : order) {
    const PixelRect& b = discs_[it.index].box;
    if (empty(b)) continue;
    for (int k = b.y0 / kSphereBinRows; k <= (b.y1 - 1) / kSphereBinRows; ++k) ++band_start_[size_t(k) + 1];
  }
  for (int k = 0; k < bands_; ++k) band_start_[size_t(k) + 1] += band_start_[size_t(k)];
  band_ids_.resize(band_start_.back());
  std::vector<uint32_t> at(band_start_.begin(), band_start_.end() - 1);
  for (const RadixItem& it : order) {
    const PixelRect& b = discs_[it.index].box;
    if (empty(b)) continue;
    for (int k = b.y0 / kSphereBinRows; k <= (b.y1 - 1) / kSphereBinRows; ++k) band_ids_[at[size_t(k)]++] = it.index;
  }
}

SphereBins::RowSpan SphereBins::row_span(const Disc& d, int y) const {
  if (!d.conic) return {d.box.x0, d.box.x1};
  // The row's sample rays: y-slopes [wa, wb] (raster y grows downwards).
  const double first = 0.5 / spp_, last = 1.0 - 0.5 / spp_;
  auto w_of = [&](double yr) { return (1.0 - 2.0 * yr / view_.height) * view_.tan_half_y; };
  const double wa = w_of(y + last), wb = w_of(y + first);
  // A convex disc's x-range over a band of w: each extreme where the disc
  // reaches it if that lies in the band, else at the band's nearer edge.
  constexpr double kW = 1e-12;
  double lo, hi, l2, h2;
  if (d.w_hi >= wa - kW && d.w_hi <= wb + kW) {
    hi = d.u_hi;
  } else if (!roots_at(d, d.w_hi < wa ? wa : wb, &l2, &hi)) {
    return {0, 0};
  }
  if (d.w_lo >= wa - kW && d.w_lo <= wb + kW) {
    lo = d.u_lo;
  } else if (!roots_at(d, d.w_lo < wa ? wa : wb, &lo, &h2)) {
    return {0, 0};
  }
  // Pixels whose sample columns [x + first, x + last] meet [lo, hi].
  auto raster = [&](double u) { return (u / view_.tan_half_x + 1.0) * 0.5 * view_.width; };
  const double f0 = raster(lo) - kPixelMargin, f1 = raster(hi) + kPixelMargin;
  const double x0 = std::ceil(f0 - last), x1 = std::floor(f1 - first) + 1.0;
  RowSpan s;
  s.x0 = int(std::clamp(x0, double(d.box.x0), double(d.box.x1)));
  s.x1 = int(std::clamp(x1, double(d.box.x0), double(d.box.x1)));
  if (s.x1 < s.x0) s.x1 = s.x0;
  return s;
}

void SphereBins::fill(int k, Cells* c) const {
  c->y0 = k * kSphereBinRows;
  c->rows = std::min(kSphereBinRows, view_.height - c->y0);
  c->width = view_.width;
  const size_t w = size_t(view_.width), rows = size_t(c->rows);
  c->start.assign(w * rows + 1, 0);
  const uint32_t first = band_start_[size_t(k)], last = band_start_[size_t(k) + 1];
  // Each particle's columns on each row of the band (empty off its box).
  c->spans.resize(size_t(last - first) * rows);
  for (uint32_t j = first; j < last; ++j) {
    const Disc& d = discs_[band_ids_[j]];
    RowSpan* s = &c->spans[size_t(j - first) * rows];
    for (int r = 0; r < c->rows; ++r) {
      const int y = c->y0 + r;
      s[r] = y >= d.box.y0 && y < d.box.y1 ? row_span(d, y) : RowSpan{0, 0};
    }
  }
  // Counts (pixel i's in start[i + 1]), their prefix sums, then the ids.
  uint32_t* count = c->start.data() + 1;
  for (size_t j = 0; j < size_t(last - first); ++j)
    for (size_t r = 0; r < rows; ++r) {
      const RowSpan& s = c->spans[j * rows + r];
      for (int x = s.x0; x < s.x1; ++x) ++count[r * w + size_t(x)];
    }
  for (size_t i = 1; i < c->start.size(); ++i) c->start[i] += c->start[i - 1];
  c->ids.resize(c->start.back());
  c->cursor.assign(c->start.begin(), c->start.end() - 1);
  for (size_t j = 0; j < size_t(last - first); ++j) {
    const unsigned id = band_ids_[first + j];
    for (size_t r = 0; r < rows; ++r) {
      const RowSpan& s = c->spans[j * rows + r];
      for (int x = s.x0; x < s.x1; ++x) c->ids[c->cursor[r * w + size_t(x)]++] = id;
    }
  }
}

}  // namespace sbv
