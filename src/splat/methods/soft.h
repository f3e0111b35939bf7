// soft: planar times the distance fade saturate((Ds - |Q|) / fade), on
// Euclidean distance along the ray (soft particles, Lorach 2007).
#pragma once

#include <sbv/splat/method.h>

#include <algorithm>

namespace sbv {

inline FragmentOut soft_fragment(const FragmentIn& f) {
  // Branch-free (full_chord, selects), so a run of it vectorises.
  const fragment::FullChord c = fragment::full_chord(f);
  const float alpha = fragment::opacity(fragment::article_depth(f, c.d, c.ds)) * std::clamp((f.Ds - c.ql) / f.fade, 0.0f, 1.0f);
  const float depth = fragment::depth_of(alpha);
  return {!c.inside, c.visible ? c.ds : 0.0f, c.visible ? alpha : 0.0f, c.visible ? depth : 0.0f};
}

// GLSL of soft_fragment (src/gl/ compiles it after kGlslFragmentPrelude).
inline constexpr const char* kSoftGlsl = R"glsl(
FragmentOut method_fragment(FragmentIn f) {
  FullChord c = full_chord(f);
  float alpha = opacity(article_depth(f, c.d, c.ds)) * clamp((f.Ds - c.ql) / f.fade, 0.0, 1.0);
  float depth = depth_of(alpha);
  return FragmentOut(!c.inside, c.visible ? c.ds : 0.0, c.visible ? alpha : 0.0, c.visible ? depth : 0.0);
}
)glsl";

}  // namespace sbv
