// planar: the classic billboard. A quad through the centre, depth-tested at
// its own point; opacity from the full chord 2 sqrt(r^2 - d^2), as if the
// sphere were never cut (article, Fig. 5.1.3).
#pragma once

#include <sbv/splat/method.h>

#include <algorithm>
#include <cmath>

namespace sbv {

inline FragmentOut planar_fragment(const FragmentIn& f) {
  // Branch-free, so a run of it vectorises: outside the disc the values
  // are computed at d = r and dropped; where the depth test fails the
  // fragment exists with alpha 0.
  const fragment::FullChord c = fragment::full_chord(f);
  const float depth = fragment::article_depth(f, c.d, c.ds);
  const float alpha = fragment::opacity(depth);
  return {!c.inside, c.visible ? c.ds : 0.0f, c.visible ? alpha : 0.0f, c.visible ? depth : 0.0f};
}

// GLSL of planar_fragment (src/gl/ compiles it after kGlslFragmentPrelude).
inline constexpr const char* kPlanarGlsl = R"glsl(
FragmentOut method_fragment(FragmentIn f) {
  FullChord c = full_chord(f);
  float depth = article_depth(f, c.d, c.ds);
  float alpha = opacity(depth);
  return FragmentOut(!c.inside, c.visible ? c.ds : 0.0, c.visible ? alpha : 0.0, c.visible ? depth : 0.0);
}
)glsl";

}  // namespace sbv
