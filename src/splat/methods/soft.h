// soft: planar times the distance fade saturate((Ds - |Q|) / fade), on
// Euclidean distance along the ray (soft particles, Lorach 2007).
#pragma once

#include "splat/method.h"

#include <algorithm>

namespace sbv {

inline FragmentOut soft_fragment(const FragmentIn& f) {
  const fragment::FullChord c = fragment::full_chord(f);
  if (!c.inside) return {true};
  if (!c.visible) return {};
  const float alpha = fragment::opacity(fragment::article_depth(f, c.d, c.ds)) * std::clamp((f.Ds - c.ql) / f.fade, 0.0f, 1.0f);
  return {false, c.ds, alpha, fragment::depth_of(alpha)};
}

}  // namespace sbv
