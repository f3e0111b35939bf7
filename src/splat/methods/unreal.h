// unreal: Unreal Engine's spherical-particle opacity (the material function
// SphericalParticleOpacity, which cites this article). The chord is taken
// along view depth, not along the ray: with w the view depth of the quad
// point (a quad through the centre) and h = sqrt(R^2 - d^2), the interval
// is [w - h, min(scene depth, w + h)] in view depth, and
// alpha = saturate(1 - 2^(-(density / R)(1 - d/R) Delta s)). The engine's
// Density is unitless; sbv passes density = tau R, so density / R is the
// particle's tau and the only change of units is the base 2. There is no
// near-plane clamp: alpha is multiplied by saturate((w - R - near) / R), a
// fade over one radius as the particle reaches the camera.
#pragma once

#include <sbv/splat/method.h>

#include <algorithm>

namespace sbv {

inline FragmentOut unreal_fragment(const FragmentIn& f) {
  const float w = -f.p.z;  // view depth of the quad point
  const float d2 = f.exact_d ? fragment::true_ray(f).d2 : fragment::quad_d2(f, w);
  // Branch-free, so a run of it vectorises: outside the disc the values
  // are computed at d = r and dropped.
  const float r2 = f.r * f.r;
  const bool discard = d2 >= r2;
  const float d2c = std::min(d2, r2);
  const float d = std::sqrt(d2c), h = std::sqrt(r2 - d2c);
  const float scene_depth = f.Ds / f.sec;  // view depth of the opaque surface (+inf: none)
  const float ds = std::max(0.0f, std::min(scene_depth, w + h) - (w - h));
  const float density_over_r = f.tau;  // Density / R with Density = tau R
  // The near fade is the same for every fragment of a splat. GCC 12 does
  // not vectorise a loop around a loop-invariant select, so it is written
  // per fragment: + 0 ds (ds is finite) leaves its value as it is.
  const float near_fade = std::clamp((w - f.r - f.znear) * f.inv_r + 0.0f * ds, 0.0f, 1.0f);
  const float alpha = std::clamp(1.0f - shader_exp2(-density_over_r * (1.0f - d * f.inv_r) * ds), 0.0f, 1.0f) * near_fade;
  return {discard, ds, alpha, fragment::depth_of(alpha)};
}

// GLSL of unreal_fragment (src/gl/ compiles it after kGlslFragmentPrelude).
inline constexpr const char* kUnrealGlsl = R"glsl(
FragmentOut method_fragment(FragmentIn f) {
  float w = -f.p.z;
  float d2 = quad_d2(f, w);
  float r2 = f.r * f.r;
  bool discard_it = d2 >= r2;
  float d2c = min(d2, r2);
  float d = sqrt(d2c), h = sqrt(r2 - d2c);
  float scene_depth = f.Ds / f.sec;
  float ds = max(0.0, min(scene_depth, w + h) - (w - h));
  float near_fade = clamp((w - f.r - f.znear) * f.inv_r, 0.0, 1.0);
  float alpha = clamp(1.0 - exp2(-f.tau * (1.0 - d * f.inv_r) * ds), 0.0, 1.0) * near_fade;
  return FragmentOut(discard_it, ds, alpha, depth_of(alpha));
}
)glsl";

}  // namespace sbv
