// depth-fade: the view-z proximity fade of Godot (BaseMaterial3D's
// proximity_fade) and most engines' soft particles: planar's full chord and
// depth test, times smoothstep(0, 1, (scene z - fragment z) / fade) on view
// depth. Unlike `soft`, which fades on the Euclidean distance along the ray,
// the fade does not grow towards the image edges.
#pragma once

#include "splat/method.h"

#include <algorithm>

namespace sbv {

inline FragmentOut depth_fade_fragment(const FragmentIn& f) {
  const fragment::FullChord c = fragment::full_chord(f);
  if (!c.inside) return {true};
  if (!c.visible) return {};
  const float u = std::clamp((f.Ds / f.sec - c.zq) / f.fade, 0.0f, 1.0f);
  const float alpha = fragment::opacity(fragment::article_depth(f, c.d, c.ds)) * (u * u * (3.0f - 2.0f * u));
  return {false, c.ds, alpha, fragment::depth_of(alpha)};
}

}  // namespace sbv
