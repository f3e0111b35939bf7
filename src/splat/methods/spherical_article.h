// spherical-article: the article's shader as printed. The quad sits at the
// sphere's far view depth and Q is its point, d = |P.xy - Q.xy|; the
// interval [|Q| - w, |Q| + w] is clipped by Fmin = f |Q| / Q.z and the
// distance map, and Delta s is not clamped (it goes negative where the
// surface is in front of the entry point).
#pragma once

#include <sbv/splat/method.h>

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

// GLSL of the article's Cg function Opacity(), ported line by line (the
// GL backend, src/gl/). sbv's camera looks down -z, the article's down +z:
// the article's Q.z, the view depth, is -Q.z here. Outside the disc the
// article returns alpha = 0: the fragment exists and blends nothing.
inline constexpr const char* kSphericalArticleGlsl = R"glsl(
FragmentOut method_fragment(FragmentIn fin) {
  vec3 P = fin.p;
  float r = fin.r, f = fin.znear, tau = fin.tau;
  float zq = -P.z + r;  // the quad at the sphere's far view depth
  vec3 Q = vec3(zq * fin.sx, zq * fin.sy, -zq);
  float alpha = 0.0, ds = 0.0, depth = 0.0;
  float d = length(P.xy - Q.xy);
  if (d < r) {
    float Ql = length(Q);
    float fMin = f * Ql / -Q.z;
    float w = sqrt(r * r - d * d);
    float F = Ql - w;
    float B = Ql + w;
    float Ds = fin.Ds;
    ds = min(Ds, B) - max(fMin, F);
    depth = tau * (1.0 - d / r) * ds;
    alpha = 1.0 - exp(-depth);
  }
  return FragmentOut(!(d < r), ds, alpha, depth);
}
)glsl";

}  // namespace sbv
