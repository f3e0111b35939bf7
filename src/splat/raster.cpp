#include <sbv/splat/raster.h>

namespace sbv {

namespace {
// The point where segment (a, b) meets depth znear, computed from the
// endpoints in a canonical order so that (a, b) and (b, a) agree exactly.
ClipVertex cut(const ClipVertex& a, const ClipVertex& b, double znear) {
  const bool swap = std::make_tuple(a.p.x, a.p.y, a.p.z) > std::make_tuple(b.p.x, b.p.y, b.p.z);
  const ClipVertex& u = swap ? b : a;
  const ClipVertex& v = swap ? a : b;
  const double du = -u.p.z - znear, dv = -v.p.z - znear;
  const double t = du / (du - dv);
  ClipVertex out;
  out.p = u.p + (v.p - u.p) * t;
  out.p.z = -znear;  // exactly on the plane
  for (int k = 0; k < 8; ++k) out.attr[k] = float(u.attr[k] + (v.attr[k] - u.attr[k]) * t);
  return out;
}
}  // namespace

bool snapped_box(const vec2 q[4], int width, int height, PixelBox* box) {
  using detail::snap;
  int64_t x[4], y[4];
  for (int k = 0; k < 4; ++k) {
    x[k] = snap(q[k].x);
    y[k] = snap(q[k].y);
  }
  // Two orders around an axis-aligned rectangle: edge 0-1 horizontal or vertical.
  const bool h01 = y[0] == y[1] && x[1] == x[2] && y[2] == y[3] && x[3] == x[0];
  const bool v01 = x[0] == x[1] && y[1] == y[2] && x[2] == x[3] && y[3] == y[0];
  if (!h01 && !v01) return false;
  const int64_t one = int64_t(1) << kSubpixelBits, half = one / 2;
  // First pixel index i whose centre i * one + half is >= v.
  auto first_at_or_after = [&](int64_t v) {
    const int64_t n = v - half;  // i >= n / one, rounded up
    return n >= 0 ? (n + one - 1) / one : -((-n) / one);
  };
  const int64_t X0 = std::min({x[0], x[1], x[2], x[3]}), X1 = std::max({x[0], x[1], x[2], x[3]});
  const int64_t Y0 = std::min({y[0], y[1], y[2], y[3]}), Y1 = std::max({y[0], y[1], y[2], y[3]});
  box->x0 = int(std::clamp<int64_t>(first_at_or_after(X0), 0, width));
  box->x1 = int(std::clamp<int64_t>(first_at_or_after(X1), 0, width));
  box->y0 = int(std::clamp<int64_t>(first_at_or_after(Y0), 0, height));
  box->y1 = int(std::clamp<int64_t>(first_at_or_after(Y1), 0, height));  // X0 <= X1, Y0 <= Y1: never inverted
  return true;
}

int clip_near(const ClipVertex* in, int n, double znear, ClipVertex* out) {
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const ClipVertex& a = in[i];
    const ClipVertex& b = in[(i + 1) % n];
    const bool ina = -a.p.z >= znear, inb = -b.p.z >= znear;
    if (ina) out[m++] = a;
    if (ina != inb) out[m++] = cut(a, b, znear);
  }
  return m;
}

}  // namespace sbv
