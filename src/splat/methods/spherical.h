// spherical: the article's method with its slips fixed (docs/design.md, "The article's model, corrected"). The
// far quad is rasterised so near clipping keeps it, Q is the ray's point
// at the centre's view depth, the near plane is f sec along the ray, and
// Delta s is clamped at 0.
#pragma once

#include <sbv/splat/method.h>

#include <algorithm>

namespace sbv {

inline FragmentOut spherical_fragment(const FragmentIn& f) {
  const float zq = -f.p.z;
  const float d2 = f.exact_d ? fragment::true_ray(f).d2 : fragment::quad_d2(f, zq);
  const float r2 = f.r * f.r;
  // Branch-free (a run of fragments vectorises): outside the disc the
  // values are computed at d = r and dropped.
  const bool discard = d2 >= r2;
  const float d2c = std::min(d2, r2);
  const float d = std::sqrt(d2c);
  const float Ql = f.exact_centre ? fragment::true_ray(f).tc : zq * f.sec;
  const float w = std::sqrt(r2 - d2c);
  const float ds = std::max(0.0f, std::min(f.Ds, Ql + w) - std::max(f.znear * f.sec, Ql - w));
  const float depth = fragment::article_depth(f, d, ds);
  return {discard, ds, fragment::opacity(depth), depth};
}

// GLSL of spherical_fragment (src/gl/ compiles it after kGlslFragmentPrelude).
inline constexpr const char* kSphericalGlsl = R"glsl(
FragmentOut method_fragment(FragmentIn f) {
  float zq = -f.p.z;
  float d2 = quad_d2(f, zq);
  float r2 = f.r * f.r;
  bool discard_it = d2 >= r2;
  float d2c = min(d2, r2);
  float d = sqrt(d2c);
  float Ql = zq * f.sec;
  float w = sqrt(r2 - d2c);
  float ds = max(0.0, min(f.Ds, Ql + w) - max(f.znear * f.sec, Ql - w));
  float depth = article_depth(f, d, ds);
  return FragmentOut(discard_it, ds, opacity(depth), depth);
}
)glsl";

}  // namespace sbv
