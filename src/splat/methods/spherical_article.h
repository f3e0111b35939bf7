// spherical-article: the article's shader as printed. The quad sits at the
// sphere's far view depth and Q is its point, d = |P.xy - Q.xy|; the
// interval [|Q| - w, |Q| + w] is clipped by Fmin = f |Q| / Q.z and the
// distance map, and Delta s is not clamped (it goes negative where the
// surface is in front of the entry point).
#pragma once

#include "splat/method.h"

#include <algorithm>

namespace sbv {

inline FragmentOut spherical_article_fragment(const FragmentIn& f) {
  const float zq = -f.p.z + f.r;
  const float d2 = f.exact_d ? fragment::true_ray(f).d2 : fragment::quad_d2(f, zq);
  // Branch-free, as spherical: outside the disc computed at d = r, dropped.
  const float r2 = f.r * f.r;
  const bool discard = d2 >= r2;
  const float d2c = std::min(d2, r2);
  const float d = std::sqrt(d2c);
  const float Ql = f.exact_centre ? fragment::true_ray(f).tc : zq * f.sec;
  const float fmin = f.znear * (zq * f.sec) / zq;
  const float w = std::sqrt(r2 - d2c);
  const float ds = std::min(f.Ds, Ql + w) - std::max(fmin, Ql - w);  // not clamped: may be negative
  const float depth = fragment::article_depth(f, d, ds);
  return {discard, ds, fragment::opacity(depth), depth};
}

}  // namespace sbv
