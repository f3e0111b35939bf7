// Double-double arithmetic (Dekker 1971; Hida, Li, Bailey's QD library):
// a value hi + lo with |lo| <= ulp(hi) / 2, about 106 bits. sbv composes
// node transforms in it, so that a translation of 1e15 keeps 1e-17 of
// absolute precision and the eye-relative placement of particles and
// triangles is exact to double rounding at any magnitude glTF can hold
// (docs/design.md, "Placement relative to the eye").
//
// Exact error-free transformations need round-to-nearest double arithmetic
// without contraction into fused multiply-adds the compiler invents: with
// FMA hardware the product's error comes from std::fma, otherwise from
// Dekker's split.
#pragma once

#include <sbv/math/math.h>

#include <cmath>

namespace sbv {

struct dd {
  double hi = 0.0, lo = 0.0;
  dd() = default;
  constexpr dd(double h) : hi(h), lo(0.0) {}  // NOLINT: exact
  constexpr dd(double h, double l) : hi(h), lo(l) {}
  double value() const { return hi + lo; }  // rounded to double
};

// s + e = a + b exactly (Knuth's TwoSum).
inline dd two_sum(double a, double b) {
  const double s = a + b, bb = s - a;
  return {s, (a - (s - bb)) + (b - bb)};
}
// s + e = a + b exactly, given |a| >= |b| or a = 0.
inline dd quick_two_sum(double a, double b) {
  const double s = a + b;
  return {s, b - (s - a)};
}
// p + e = a b exactly.
inline dd two_prod(double a, double b) {
  const double p = a * b;
#ifdef __FMA__
  return {p, std::fma(a, b, -p)};
#else
  constexpr double kSplit = 134217729.0;  // 2^27 + 1
  const double ca = kSplit * a, ah = ca - (ca - a), al = a - ah;
  const double cb = kSplit * b, bh = cb - (cb - b), bl = b - bh;
  return {p, ((ah * bh - p) + ah * bl + al * bh) + al * bl};
#endif
}

inline dd operator-(const dd& a) { return {-a.hi, -a.lo}; }
// The accurate sum (QD's ieee_add): relative error below 2^-104.
inline dd operator+(const dd& a, const dd& b) {
  dd s = two_sum(a.hi, b.hi);
  const dd t = two_sum(a.lo, b.lo);
  s.lo += t.hi;
  s = quick_two_sum(s.hi, s.lo);
  s.lo += t.lo;
  return quick_two_sum(s.hi, s.lo);
}
inline dd operator-(const dd& a, const dd& b) { return a + (-b); }
inline dd operator*(const dd& a, const dd& b) {
  dd p = two_prod(a.hi, b.hi);
  p.lo += a.hi * b.lo + a.lo * b.hi;
  return quick_two_sum(p.hi, p.lo);
}
inline dd operator*(const dd& a, double b) {
  dd p = two_prod(a.hi, b);
  p.lo += a.lo * b;
  return quick_two_sum(p.hi, p.lo);
}
// QD's accurate division: three quotient terms.
inline dd operator/(const dd& a, const dd& b) {
  const double q1 = a.hi / b.hi;
  dd r = a - b * dd(q1);
  const double q2 = r.hi / b.hi;
  r = r - b * dd(q2);
  const double q3 = r.hi / b.hi;
  return quick_two_sum(q1, q2) + dd(q3);
}

struct dvec3 {
  dd x, y, z;
  dvec3() = default;
  dvec3(const dd& a, const dd& b, const dd& c) : x(a), y(b), z(c) {}
  explicit dvec3(const vec3& v) : x(v.x), y(v.y), z(v.z) {}
  vec3 value() const { return vec3(x.value(), y.value(), z.value()); }
  const dd& operator[](int i) const { return i == 0 ? x : i == 1 ? y : z; }
  dd& operator[](int i) { return i == 0 ? x : i == 1 ? y : z; }
};
inline dvec3 operator+(const dvec3& a, const dvec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline dvec3 operator-(const dvec3& a, const dvec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }

inline dd dot(const dvec3& a, const dvec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline dvec3 cross(const dvec3& a, const dvec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

// An affine map x -> L x + t in double-double: a node's world transform.
struct DAffine {
  dd l[3][3] = {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}};  // l[row][column]
  dvec3 t{0.0, 0.0, 0.0};
  // Rounded to a column-major double matrix (glm's layout).
  mat4 value() const {
    mat4 m(1.0);
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) m[c][r] = l[r][c].value();
    m[3] = vec4(t.value(), 1.0);
    return m;
  }
};

// The exact double matrix m (its entries are doubles) as a DAffine.
inline DAffine to_daffine(const mat4& m) {
  DAffine a;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) a.l[r][c] = m[c][r];
  a.t = dvec3(vec3(m[3]));
  return a;
}

// L p for a double point p, in double-double.
inline dvec3 linear_apply(const DAffine& a, const vec3& p) {
  dvec3 out;
  for (int r = 0; r < 3; ++r) out[r] = a.l[r][0] * p.x + a.l[r][1] * p.y + a.l[r][2] * p.z;
  return out;
}
inline dvec3 linear_apply(const DAffine& a, const dvec3& p) {
  dvec3 out;
  for (int r = 0; r < 3; ++r) out[r] = a.l[r][0] * p.x + a.l[r][1] * p.y + a.l[r][2] * p.z;
  return out;
}

// a after b: x -> a(b(x)).
inline DAffine compose(const DAffine& a, const DAffine& b) {
  DAffine c;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) c.l[r][k] = a.l[r][0] * b.l[0][k] + a.l[r][1] * b.l[1][k] + a.l[r][2] * b.l[2][k];
  c.t = linear_apply(a, b.t) + a.t;
  return c;
}

// T R S from a translation, a rotation quaternion (glm's w, x, y, z) and a
// scale, each entry in double-double from the doubles given. The rotation
// is that of q / |q|, normalised in double-double: a file's quaternion,
// written to 17 digits, is a unit one only to rounding, and glTF means the
// unit one (docs/design.md, "Placement relative to the eye").
inline DAffine trs_daffine(const vec3& t, const quat& q, const vec3& s) {
  const dd x = q.x, y = q.y, z = q.z, w = q.w;
  const dd xx = x * x, yy = y * y, zz = z * z, ww = w * w, xy = x * y, xz = x * z, yz = y * z, wx = w * x, wy = w * y,
           wz = w * z;
  const dd n = (xx + yy) + (zz + ww);
  const dd two = dd(2.0) / n;
  // Rotation, l[row][column], glm::mat3_cast's formula for q / |q|.
  const dd rot[3][3] = {{(ww + xx - yy - zz) / n, (xy - wz) * two, (xz + wy) * two},
                        {(xy + wz) * two, (ww - xx + yy - zz) / n, (yz - wx) * two},
                        {(xz - wy) * two, (yz + wx) * two, (ww - xx - yy + zz) / n}};
  DAffine a;
  const double sc[3] = {s.x, s.y, s.z};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.l[r][c] = rot[r][c] * sc[c];
  a.t = dvec3(t);
  return a;
}

}  // namespace sbv
