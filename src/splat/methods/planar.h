// planar: the classic billboard. A quad through the centre, depth-tested at
// its own point; opacity from the full chord 2 sqrt(r^2 - d^2), as if the
// sphere were never cut (article, Fig. 5.1.3).
#pragma once

#include "splat/method.h"

#include <algorithm>
#include <cmath>

namespace sbv {

inline FragmentOut planar_fragment(const FragmentIn& f) {
  // fragment::full_chord written branch-free, so a run of it vectorises:
  // outside the disc the values are computed at d = r and dropped; where
  // the depth test fails the fragment exists with alpha 0.
  const float zq = -f.p.z;
  const float d2 = f.exact_d ? fragment::true_ray(f).d2 : fragment::quad_d2(f, zq);
  const float r2 = f.r * f.r;
  const bool discard = d2 >= r2;
  const float d2c = std::min(d2, r2);
  const bool visible = !(zq * f.sec > f.Ds);
  const float d = std::sqrt(d2c);
  const float chord = 2.0f * std::sqrt(r2 - d2c);
  const float depth = fragment::article_depth(f, d, chord);
  const float alpha = fragment::opacity(depth);
  return {discard, visible ? chord : 0.0f, visible ? alpha : 0.0f, visible ? depth : 0.0f};
}

}  // namespace sbv
