// Forward error bounds of the reference (docs/design.md, "Error bounds"):
// how far each double it computes for a ray may lie from the exact answer
// for the exact pixel ray, from the rounding of what it computed. The
// placement of a particle centre (docs/design.md, "Placement relative to
// the eye") is off by
// under kPlaced |P|, a pixel ray's direction by under kDirection, a
// radius by under kPlaced r; each step adds its own rounding. The bounds
// are first order in eps = 2^-53 with generous constants (twice the
// analysis' count or more); tests/test_certified.cpp checks them against
// 50-digit arithmetic at every magnitude, and that they are not vacuous.
#pragma once

#include <sbv/shade/volume.h>

#include <algorithm>
#include <cmath>

namespace sbv {

namespace bound {
constexpr double kEps = 0x1p-53;
constexpr double kPlaced = 6 * kEps;     // |P - P_exact| / |P|, and the radius'
constexpr double kDirection = 6 * kEps;  // |v - v_exact|, v unit
}  // namespace bound

// Bounds on a computed chord (ray_sphere_chord of P, r, v): its closest
// point tc, distance d, half chord w and ends tc -+ w.
struct ChordBound {
  double tc = 0.0, d = 0.0, w = 0.0, ends = 0.0;
};
inline ChordBound chord_bound(const vec3& P, double r, const SphereChord& ch) {
  using namespace bound;
  const double p = glm::length(P);
  ChordBound b;
  b.tc = (kPlaced + kDirection + 3 * kEps) * p * 2;
  b.d = (kPlaced + kDirection) * p * 2 + b.tc + 4 * kEps * p * 2;
  const double dr = kPlaced * r;
  // |w^2 - w_exact^2| <= 2 (r + d)(dd + dr): w is within the root of that,
  // and, away from tangency, within (d dd + r dr) / w.
  const double near = std::sqrt(2.0 * (r + ch.d) * (b.d + dr));
  b.w = (ch.w > 0.0 ? std::min(near, (ch.d * b.d + r * dr) / ch.w) : near) + 3 * kEps * ch.w;
  b.ends = b.tc + b.w + kEps * (std::abs(ch.tc) + ch.w);
  return b;
}

// The depth a candidate that the computed test misses (d >= r) may hide:
// if the exact ray passes within the bounds, a chord of at most twice the
// root of (r + dr)^2 - (d - dd)^2 at extinction at most tau.
inline double near_miss_bound(const vec3& P, double r, const vec3& v, double tau) {
  using namespace bound;
  const double tc = glm::dot(P, v);
  const vec3 l = P - tc * v;
  const double d = glm::length(l);
  const ChordBound b = chord_bound(P, r, SphereChord{tc, d, 0.0, true});
  const double lo = std::max(0.0, d - b.d), hi = r * (1.0 + kPlaced);
  return lo < hi ? 2.0 * tau * std::sqrt((hi - lo) * (hi + lo)) : 0.0;
}

// The bound on one piece's optical depth [a, b] of a chord, its ends
// clipped where a < chord start (near plane, bound `near_err`) and where b
// < chord end (the surface or far plane, bound `end_err`).
inline double piece_depth_bound(DensityModel model, double tau, double r, const SphereChord& ch, const ChordBound& cb,
                                const ChordPiece& piece, double depth, double near_err, double end_err) {
  using namespace bound;
  const bool clipped_a = piece.a > ch.tc - ch.w, clipped_b = piece.b < ch.tc + ch.w;
  // The length: 2w unclipped; else each end's own error.
  double dlen = (!clipped_a && !clipped_b) ? 2.0 * cb.w : (clipped_a ? near_err : cb.ends) + (clipped_b ? end_err : cb.ends);
  dlen += 2 * kEps * piece.length;
  const double dr = kPlaced * r;
  // Extinction is at most tau inside the sphere (every model), and moves
  // with d by at most tau / r per unit of d (article, linear; counted for
  // constant too, where it is 0, at a cost of 1e-15 of the depth).
  const double dsigma = tau * (cb.d + dr) / r;
  return tau * dlen + dsigma * piece.length + 16 * kEps * depth + (model->varies_along_ray ? 1e-13 * depth : 0.0);
}

}  // namespace sbv
