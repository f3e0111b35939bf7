// spherical-exact: the exact per-ray geometry in float: d and the interval
// from the true pixel ray's closest point, on a screen rectangle covering
// the sphere's silhouette. What is left against the reference is float
// rounding, the distance map and the target's storage and resolution.
#pragma once

#include <sbv/splat/method.h>

#include <algorithm>

namespace sbv {

inline FragmentOut spherical_exact_fragment(const FragmentIn& f) {
  const fragment::RayCentre c = fragment::true_ray(f);
  // Branch-free, as spherical: outside the disc computed at d = r, dropped.
  const bool discard = c.d2 >= f.r * f.r;
  const float d = std::sqrt(std::min(c.d2, f.r * f.r));
  const float w = std::sqrt((f.r - d) * (f.r + d));
  const float ds = std::max(0.0f, std::min(f.Ds, c.tc + w) - std::max(f.znear * f.sec, c.tc - w));
  const float depth = fragment::article_depth(f, d, ds);
  return {discard, ds, fragment::opacity(depth), depth};
}

// GLSL of spherical_exact_fragment (src/gl/ compiles it after kGlslFragmentPrelude).
inline constexpr const char* kSphericalExactGlsl = R"glsl(
FragmentOut method_fragment(FragmentIn f) {
  RayCentre c = true_ray(f);
  bool discard_it = c.d2 >= f.r * f.r;
  float d = sqrt(min(c.d2, f.r * f.r));
  float w = sqrt((f.r - d) * (f.r + d));
  float ds = max(0.0, min(f.Ds, c.tc + w) - max(f.znear * f.sec, c.tc - w));
  float depth = article_depth(f, d, ds);
  return FragmentOut(discard_it, ds, opacity(depth), depth);
}
)glsl";

}  // namespace sbv
