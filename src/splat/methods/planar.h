// planar: the classic billboard. A quad through the centre, depth-tested at
// its own point; opacity from the full chord 2 sqrt(r^2 - d^2), as if the
// sphere were never cut (article, Fig. 5.1.3).
#pragma once

#include "splat/method.h"

namespace sbv {

inline FragmentOut planar_fragment(const FragmentIn& f) {
  const fragment::FullChord c = fragment::full_chord(f);
  if (!c.inside) return {true};
  if (!c.visible) return {};  // the depth test fails: a fragment with alpha 0
  const float depth = fragment::article_depth(f, c.d, c.ds);
  return {false, c.ds, fragment::opacity(depth), depth};
}

}  // namespace sbv
