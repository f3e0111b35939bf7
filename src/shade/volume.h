// Exact per-ray particle optics shared by the reference and the renderer:
// the ray-sphere interval in double (stable forms), optical depth under
// each density model, and integration of emission-absorption along a ray.
// All distances are along a ray from the eye with a unit direction.
#pragma once

#include <sbv/util/api.h>

#include <sbv/math/math.h>

#include <string>
#include <vector>

namespace sbv {
SBV_API_BEGIN

// A ray's passage through a sphere: closest-point parameter tc = P.v, its
// distance d to the centre, half chord w = sqrt(r^2 - d^2). The chord is
// [tc - w, tc + w].
struct SphereChord {
  double tc = 0.0;
  double d = 0.0;
  double w = 0.0;
  bool hit = true;  // false: the ray misses (d >= r); tc, d, w are 0
};

// Exact chord of the ray t v (origin at the eye, |v| = 1) through the
// sphere (P, r), in double. The discriminant comes from the perpendicular
// vector l = P - tc v (Ray Tracing Gems ch. 7), so it keeps its precision
// for small spheres far away.
inline SphereChord ray_sphere_chord(const vec3& P, double r, const vec3& v) {
  const double tc = glm::dot(P, v);
  const vec3 l = P - tc * v;
  const double d2 = glm::dot(l, l);
  // r^2 - d^2 = (r - d)(r + d): no cancellation near tangency.
  const double d = std::sqrt(d2);
  const double disc = (r - d) * (r + d);
  if (!(disc > 0.0)) return SphereChord{0.0, 0.0, 0.0, false};
  return SphereChord{tc, d, std::sqrt(disc), true};
}

// The textbook discriminant r^2 - (|P|^2 - (P.v)^2), which cancels for
// grazing rays far away: the fault the stress suite plants (Fault in
// trace/reference.h) to prove its grazing row can fail. Not used otherwise.
inline SphereChord ray_sphere_chord_naive(const vec3& P, double r, const vec3& v) {
  const double tc = glm::dot(P, v);
  const double d2 = glm::dot(P, P) - tc * tc;
  const double disc = r * r - d2;
  if (!(disc > 0.0)) return SphereChord{0.0, 0.0, 0.0, false};
  return SphereChord{tc, std::sqrt(std::max(d2, 0.0)), std::sqrt(disc), true};
}

// The part [a, b] of the chord inside [lo, hi] (the near plane and the
// surface) and its length: 2w when unclipped, so a tiny sphere far away
// keeps full precision; 0 when nothing is left.
struct ChordPiece {
  double a = 0.0, b = 0.0, length = 0.0;
};
inline ChordPiece clip_chord(const SphereChord& ch, double lo, double hi) {
  const double t0 = ch.tc - ch.w, t1 = ch.tc + ch.w;
  ChordPiece p{std::max(t0, lo), std::min(t1, hi), 0.0};
  if (!(p.b > p.a)) return p;
  p.length = (t0 >= lo && t1 <= hi) ? 2.0 * ch.w : p.b - p.a;
  return p;
}

// How density varies inside a particle of extinction tau and radius r: one
// row of the table in volume.cpp (`--density`).
struct DensityModelInfo {
  const char* name;
  const char* help;
  // Extinction changes along a chord: where particles overlap, the source
  // integral needs quadrature (else it is constant on every piece).
  bool varies_along_ray;
  // Optical depth over [a, b] of a chord (ray distances inside it).
  double (*depth)(double tau, double r, const SphereChord& ch, double a, double b);
  // Extinction per unit length at ray distance t.
  double (*extinction)(double tau, double r, const SphereChord& ch, double t);
};
using DensityModel = const DensityModelInfo*;

const std::vector<DensityModelInfo>& density_models();
DensityModel find_density_model(const std::string& name);  // nullptr if unknown
DensityModel density_model(const std::string& name);       // throws sbv::Error at --density if unknown
std::string density_model_names();                          // "article, constant, linear"
inline const char* to_string(DensityModel m) { return m->name; }

// Optical depth of one particle along [a, b] of its chord (a, b ray
// distances inside [tc - w, tc + w]) under `model`. For `linear` this is
// tau [(s2 - s1) - (G(s2) - G(s1)) / r], s = t - tc,
// G(s) = (s sqrt(s^2 + d^2) + d^2 asinh(s / d)) / 2 (docs/design.md, "Optical depth along a chord"), with a
// cancellation-free quadrature on short pieces.
inline double optical_depth(DensityModel model, double tau, double r, const SphereChord& ch, double a, double b) {
  return model->depth(tau, r, ch, a, b);
}

// Extinction coefficient per unit length at ray distance t.
inline double extinction_at(DensityModel model, double tau, double r, const SphereChord& ch, double t) {
  return model->extinction(tau, r, ch, t);
}

// One particle's clipped passage along a ray, ready to integrate.
struct RaySegment {
  double a = 0.0, b = 0.0;  // ray distances, a < b
  double tau = 0.0;         // particle density
  double r = 0.0;
  SphereChord chord;
  vec3 source{0.0};         // source radiance S (shade module)
  double sort_key = 0.0;    // back-to-front order key (centre distance)
  double depth = 0.0;       // optical depth over [a, b] (optical_depth)
  int id = 0;               // particle id: breaks ties so every order is total
};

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

// An event of the sweep: a segment's entry or exit distance, its particle
// id (ties) and its index in the segments.
struct SweepEvent {
  double t;
  int id, index;
};

// Reusable index buffers for integrate_exact and blend_sorted (no
// allocation per ray once warm).
struct IntegrateScratch {
  std::vector<SweepEvent> events;
  std::vector<int> order;
  std::vector<int> active;
  std::vector<double> cuts;  // piece boundaries of a varying-extinction overlap
  std::vector<double> sigma; // per-segment extinction of a constant-extinction sweep
};

// Exact emission-absorption integral along the ray (docs/design.md, "The exact integral"): splits at
// every segment end point; inside a piece each particle's extinction is
// constant (a model without varies_along_ray), so
// L_out = L_in e^{-sigma l} + S (1 - e^{-sigma l}) with S the
// extinction-weighted mean source, both sums kept running across the sweep
// (O(n log n)). Where extinction varies along the ray and particles
// overlap, the source integral is taken by adaptive Gauss-Kronrod on
// pieces split at every active closest point, depths in closed form
// (O(n log n + pieces x overlap)). The result does not depend on the order
// of `segs` (ties are broken by id).
// How overlapping particles' source integral is taken where extinction
// varies along the ray: adaptive Gauss-Kronrod to 1e-13 relative (sbv's),
// or the fixed 8-point rule it replaced (a negative control for tests).
enum class SourceQuadrature { adaptive, gauss8 };
RayIntegral integrate_exact(const std::vector<RaySegment>& segs, DensityModel model, IntegrateScratch* scratch,
                            SourceQuadrature quadrature = SourceQuadrature::adaptive);

// The article's compositing with exact per-particle alpha: sort by
// sort_key, far to near, and blend L = L (1 - a) + a S, a = 1 - e^{-depth}.
RayIntegral blend_sorted(const std::vector<RaySegment>& segs, IntegrateScratch* scratch);

SBV_API_END
}  // namespace sbv
