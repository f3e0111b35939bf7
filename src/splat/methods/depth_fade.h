// depth-fade: the view-z proximity fade of Godot (BaseMaterial3D's
// proximity_fade) and most engines' soft particles: planar's full chord and
// depth test, times smoothstep(0, 1, (scene z - fragment z) / fade) on view
// depth. Unlike `soft`, which fades on the Euclidean distance along the ray,
// the fade does not grow towards the image edges.
#pragma once

#include <sbv/splat/method.h>

#include <algorithm>

namespace sbv {

inline FragmentOut depth_fade_fragment(const FragmentIn& f) {
  // Branch-free (full_chord, selects), so a run of it vectorises.
  const fragment::FullChord c = fragment::full_chord(f);
  const float u = std::clamp((f.Ds / f.sec - c.zq) / f.fade, 0.0f, 1.0f);
  const float alpha = fragment::opacity(fragment::article_depth(f, c.d, c.ds)) * (u * u * (3.0f - 2.0f * u));
  const float depth = fragment::depth_of(alpha);
  return {!c.inside, c.visible ? c.ds : 0.0f, c.visible ? alpha : 0.0f, c.visible ? depth : 0.0f};
}

// GLSL of depth_fade_fragment (src/gl/ compiles it after kGlslFragmentPrelude).
inline constexpr const char* kDepthFadeGlsl = R"glsl(
FragmentOut method_fragment(FragmentIn f) {
  FullChord c = full_chord(f);
  float u = clamp((f.Ds / f.sec - c.zq) / f.fade, 0.0, 1.0);
  float alpha = opacity(article_depth(f, c.d, c.ds)) * (u * u * (3.0 - 2.0 * u));
  float depth = depth_of(alpha);
  return FragmentOut(!c.inside, c.visible ? c.ds : 0.0, c.visible ? alpha : 0.0, c.visible ? depth : 0.0);
}
)glsl";

}  // namespace sbv
