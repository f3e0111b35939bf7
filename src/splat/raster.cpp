#include "splat/raster.h"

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
