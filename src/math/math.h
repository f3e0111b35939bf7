// Small value types and free functions for sbv's math. Thin aliases over
// GLM: double precision for the reference and the scene, float where a
// renderer would use float.
#pragma once

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace sbv {

using vec2 = glm::dvec2;
using vec3 = glm::dvec3;
using vec4 = glm::dvec4;
using mat3 = glm::dmat3;
using mat4 = glm::dmat4;
using quat = glm::dquat;
using vec2f = glm::vec2;
using vec3f = glm::vec3;
using vec4f = glm::vec4;

constexpr double pi = 3.14159265358979323846;
constexpr double inf = std::numeric_limits<double>::infinity();

// Axis-aligned box; empty when min > max.
struct Bounds3 {
  vec3 min{inf, inf, inf};
  vec3 max{-inf, -inf, -inf};
};

inline bool empty(const Bounds3& b) { return b.min.x > b.max.x; }
inline Bounds3 merge(Bounds3 b, const vec3& p) {
  b.min = glm::min(b.min, p);
  b.max = glm::max(b.max, p);
  return b;
}
inline Bounds3 merge(Bounds3 a, const Bounds3& b) {
  if (empty(b)) return a;
  return merge(merge(a, b.min), b.max);
}

// Point and direction transforms by an affine 4x4 matrix.
inline vec3 transform_point(const mat4& m, const vec3& p) { return vec3(m * vec4(p, 1.0)); }
inline vec3 transform_vector(const mat4& m, const vec3& v) { return vec3(m * vec4(v, 0.0)); }

// The matrix that takes object normals to world normals: the inverse
// transpose of the linear part.
inline mat3 normal_matrix(const mat4& m) { return glm::transpose(glm::inverse(mat3(m))); }

// Determinant of the linear part of an affine matrix (sign: handedness).
inline double linear_det(const mat4& m) { return glm::determinant(mat3(m)); }

inline double sqr(double x) { return x * x; }

// e^r 2^n from the reduced argument r (|r| <= ln 2 / 2) and t = n + 1.5
// 2^23 (the float whose low mantissa bits hold n in [-126, 127]): Cephes'
// degree-7 minimax polynomial for e^r, and 2^n put in the exponent bits.
// The common tail of shader_exp and shader_exp2.
inline float shader_exp_tail(float r, float t) {
  float p = 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  const float er = p * r * r + r + 1.0f;
  uint32_t tb;
  std::memcpy(&tb, &t, 4);
  const uint32_t bits = (tb - 0x4B400000u + 127u) << 23;  // the biased exponent n + 127 in bits 23..30
  float scale;
  std::memcpy(&scale, &bits, 4);
  return er * scale;
}

// e^x in float as a shader computes it, written out so that it is the same
// bits on every C library and in every SIMD lane: Cody-Waite reduction
// x = n ln 2 + r, |r| <= ln 2 / 2, then shader_exp_tail. Relative error
// under 1.2e-7 (under 1 ulp; tests/test_volume.cpp checks it against
// double). exp(0) = 1 exactly. Saturates: x < -87.33 gives about 2^-126
// (the smallest normal float), x > 88 gives e^88. NaN gives NaN.
// Branch-free, so loops of it vectorise.
inline float shader_exp(float x) {
  const float xc = std::min(std::max(x, -87.33654f), 88.0f);
  const float shifter = 12582912.0f;  // 1.5 * 2^23: adding it rounds to an integer
  const float t = xc * 1.44269504088896341f + shifter;
  const float n = t - shifter;
  float r = xc - n * 0.693359375f;
  r = r - n * -2.12194440e-4f;
  return x != x ? x : shader_exp_tail(r, t);
}

// 2^x in float, as shader_exp: the reduction x = n + f, |f| <= 1/2, is
// exact, then e^(f ln 2) by the same tail. Relative error under 1.2e-7;
// exp2(0) = 1 and exp2 of an integer in [-126, 127] exact. Saturates at
// 2^-126 and 2^127.5 (just under); NaN gives NaN. Branch-free.
inline float shader_exp2(float x) {
  const float xc = std::min(std::max(x, -126.0f), 127.49998f);  // n <= 127
  const float shifter = 12582912.0f;  // 1.5 * 2^23
  const float t = xc + shifter;
  const float n = t - shifter;
  return x != x ? x : shader_exp_tail((xc - n) * 0.693147180559945309f, t);
}

// log(1 + x) in float, x > -1, the same bits everywhere and branch-free:
// u = 1 + x rounded, log u from its exponent and Cephes' degree-9
// polynomial on the mantissa in [sqrt(1/2), sqrt(2)), then Kahan's
// correction log(u) x / (u - 1) for the rounding of u (x itself where u is
// 1). Relative error under 3e-7 (tests/test_volume.cpp). +inf gives +inf,
// NaN gives NaN.
inline float shader_log1p(float x) {
  const float u = 1.0f + x;
  uint32_t ub;
  std::memcpy(&ub, &u, 4);
  // u = 2^e m, m in [1/2, 1); then m in [sqrt(1/2), sqrt(2)) by moving a factor 2.
  float e = float(int((ub >> 23) & 0xffu) - 126);
  const uint32_t mb = (ub & 0x807fffffu) | 0x3f000000u;
  float m;
  std::memcpy(&m, &mb, 4);
  const bool low = m < 0.707106781186547524f;
  e = low ? e - 1.0f : e;
  m = low ? m + m - 1.0f : m - 1.0f;
  const float z = m * m;
  float y = 7.0376836292e-2f;
  y = y * m - 1.1514610310e-1f;
  y = y * m + 1.1676998740e-1f;
  y = y * m - 1.2420140846e-1f;
  y = y * m + 1.4249322787e-1f;
  y = y * m - 1.6668057665e-1f;
  y = y * m + 2.0000714765e-1f;
  y = y * m - 2.4999993993e-1f;
  y = y * m + 3.3333331174e-1f;
  y = y * m * z;
  y = y + e * -2.12194440e-4f;
  y = y - 0.5f * z;
  const float log_u = (m + y) + e * 0.693359375f;
  const float corrected = log_u * (x / (u - 1.0f));
  const bool pass = u == 1.0f || x != x || x == std::numeric_limits<float>::infinity();
  return pass ? x : corrected;
}

// Moller-Trumbore in double for the ray o + t d and the triangle
// p0 + b1 e1 + b2 e2, given s = o - p0: the distance t to the triangle's
// plane and the barycentrics of vertices 1 and 2, whether or not they lie
// inside. det == 0: the ray is parallel to the plane (t, b1, b2 are 0).
struct TriangleHit {
  double t = 0.0, b1 = 0.0, b2 = 0.0, det = 0.0;
};
inline TriangleHit ray_triangle(const vec3& s, const vec3& d, const vec3& e1, const vec3& e2) {
  TriangleHit h;
  const vec3 pvec = glm::cross(d, e2);
  h.det = glm::dot(e1, pvec);
  if (h.det == 0.0) return h;
  const vec3 qvec = glm::cross(s, e1);
  h.t = glm::dot(e2, qvec) / h.det;
  h.b1 = glm::dot(s, pvec) / h.det;
  h.b2 = glm::dot(d, qvec) / h.det;
  return h;
}

}  // namespace sbv
