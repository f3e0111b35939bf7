// Exact per-ray particle optics shared by the reference and the renderer:
// the ray-sphere interval in double (stable forms), optical depth under
// each density model, and integration of emission-absorption along a ray.
// All distances are along a ray from the eye with a unit direction.
#pragma once

#include "math/math.h"

#include <string>
#include <vector>

namespace sbv {

// How density varies inside a particle of extinction tau and radius r.
enum class DensityModel {
  article,   // the article's heuristic: tau (1 - d/r) per unit length along the ray
  constant,  // tau
  linear,    // true radial falloff rho(x) = tau (1 - |x - P| / r)
};

const char* to_string(DensityModel m);
// Parses "article", "constant" or "linear"; returns false otherwise.
bool parse_density_model(const std::string& s, DensityModel* out);

// A ray's passage through a sphere: closest-point parameter tc = P.v, its
// distance d to the centre, half chord w = sqrt(r^2 - d^2). The chord is
// [tc - w, tc + w].
struct SphereChord {
  double tc = 0.0;
  double d = 0.0;
  double w = 0.0;
};

// Exact chord of the ray t v (origin at the eye, |v| = 1) through the
// sphere (P, r), in double. The discriminant comes from the perpendicular
// vector l = P - tc v (Ray Tracing Gems ch. 7), so it keeps its precision
// for small spheres far away. Returns false if the ray misses (d >= r).
inline bool ray_sphere_chord(const vec3& P, double r, const vec3& v, SphereChord* out) {
  const double tc = glm::dot(P, v);
  const vec3 l = P - tc * v;
  const double d2 = glm::dot(l, l);
  // r^2 - d^2 = (r - d)(r + d): no cancellation near tangency.
  const double d = std::sqrt(d2);
  const double disc = (r - d) * (r + d);
  if (!(disc > 0.0)) return false;
  out->tc = tc;
  out->d = d;
  out->w = std::sqrt(disc);
  return true;
}

// The chord's entry and exit by the stable quadratic roots
// q = b + sign(b) sqrt(disc), t0 = c / q, t1 = q (b = tc,
// c = |P|^2 - r^2 computed as (|P| - r)(|P| + r)); sorted.
inline void chord_roots(const vec3& P, double r, const SphereChord& ch, double* t0, double* t1) {
  const double len = glm::length(P);
  const double c = (len - r) * (len + r);
  const double q = ch.tc + std::copysign(ch.w, ch.tc);
  double a = q != 0.0 ? c / q : -ch.w, b = q;
  if (a > b) std::swap(a, b);
  *t0 = a;
  *t1 = b;
}

// Length of the chord inside [lo, hi] (the near plane and the surface):
// 2w when unclipped, so a tiny sphere far away keeps full precision.
inline double clipped_length(const SphereChord& ch, double lo, double hi, double* a, double* b) {
  const double t0 = ch.tc - ch.w, t1 = ch.tc + ch.w;
  *a = std::max(t0, lo);
  *b = std::min(t1, hi);
  if (!(*b > *a)) return 0.0;
  if (t0 >= lo && t1 <= hi) return 2.0 * ch.w;
  return *b - *a;
}

// Optical depth of one particle along [a, b] of its chord (a, b ray
// distances inside [tc - w, tc + w]) under `model`. For `linear` this is
// tau [(s2 - s1) - (G(s2) - G(s1)) / r], s = t - tc,
// G(s) = (s sqrt(s^2 + d^2) + d^2 asinh(s / d)) / 2 (DESIGN §3.5), with a
// cancellation-free quadrature on short pieces.
double optical_depth(DensityModel model, double tau, double r, const SphereChord& ch, double a, double b);

// Extinction coefficient per unit length along the ray, for models where
// it is constant along the chord (article, constant); for `linear`, the
// value at parameter t.
double extinction_at(DensityModel model, double tau, double r, const SphereChord& ch, double t);

// One particle's clipped passage along a ray, ready to integrate.
struct RaySegment {
  double a = 0.0, b = 0.0;  // ray distances, a < b
  double tau = 0.0;         // particle density
  double r = 0.0;
  SphereChord chord;
  vec3 source{0.0};         // source radiance S (shade module)
  double sort_key = 0.0;    // back-to-front order key (centre distance)
  double depth = 0.0;       // optical depth over [a, b] (optical_depth)
  double em1 = 0.0;         // expm1(-depth) = -alpha: set by set_depth()
  int id = 0;               // particle id: breaks ties so every order is total
};

// Sets a segment's optical depth and its cached expm1(-depth).
inline void set_depth(RaySegment* s, double depth) {
  s->depth = depth;
  s->em1 = std::expm1(-depth);
}

// Radiance leaving the segments towards the eye, and their transmittance.
// Transmittance and opacity both come from the summed depth, as exp(-tau)
// and -expm1(-tau), so neither loses its digits at the other's extreme
// (alpha for tau < 1e-8, transmittance for tau > 37).
struct RayIntegral {
  vec3 radiance{0.0};        // in-scattered + emitted, not including the background
  double transmittance = 1.0;
  double alpha = 0.0;        // 1 - transmittance, computed as -expm1(-tau)
  double tau = 0.0;          // summed optical depth
};

// Reusable index buffers for integrate_exact and blend_sorted (no
// allocation per ray once warm).
struct IntegrateScratch {
  std::vector<int> order;
  std::vector<int> active;
};

// Exact emission-absorption integral along the ray (DESIGN §4): splits at
// every segment end point; inside a piece each particle's extinction is
// constant (article, constant), so L_out = L_in e^{-sigma l} + S (1 - e^{-sigma l})
// with S the extinction-weighted mean source. For `linear`, where
// particles overlap, the source integral is taken by Gauss-Legendre on
// pieces split at each closest point, depths in closed form. The result does not depend on the order
// of `segs` (ties are broken by id); O(n log n + pieces x overlap).
RayIntegral integrate_exact(const std::vector<RaySegment>& segs, DensityModel model, IntegrateScratch* scratch);

// The article's compositing with exact per-particle alpha: sort by
// sort_key, far to near, and blend L = L (1 - a) + a S, a = 1 - e^{-depth}.
RayIntegral blend_sorted(const std::vector<RaySegment>& segs, IntegrateScratch* scratch);

}  // namespace sbv
