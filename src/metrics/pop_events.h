// Popping events (docs/design.md, "Popping, measured exactly"): the regions
// where a method's warped frame-to-frame LDR-FLIP exceeds the reference's,
// located (frame pair, pixel box, the particles there) and explained from
// the scene: which of the changes a splatting renderer makes in a step did
// the region's particles undergo between the two frames.
#pragma once

#include <sbv/util/api.h>

#include <sbv/metrics/metrics.h>
#include <sbv/scene/scene.h>
#include <sbv/util/plane.h>

#include <string>
#include <vector>

namespace sbv {
SBV_API_BEGIN

// The causes, in the order they are tried: the first whose condition a
// region's particles meet is its cause.
//   near-plane crossing: one's centre or front crossed the near plane
//     (a quad at the centre's depth, a chord starting there), or the
//     near plane cuts it in either frame (the eye inside);
//   sort swap: two that overlap in the region swapped their sort order
//     (the distance of their centres, the order they are blended in);
//   quad coverage: the method's quads miss or overshoot the spheres'
//     silhouettes there (its render differs from its coverage-exact one),
//     an edge that slides over the particle as the view changes;
//   depth-map intersection: one's chord meets the opaque surface there;
//   target upsampling: the method renders particles at 1/s of the output;
//   unexplained: none of these.
struct PopCause {
  const char* name;
  const char* help;
};
const std::vector<PopCause>& pop_causes();

struct PopEvent {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // pixel box [x0, x1) x [y0, y1)
  size_t pixels = 0;
  double mean = 0, peak = 0;     // the excess FLIP over the region's pixels
  std::vector<int> particles;    // flat ids whose exact chords cross the region, most pixels first (at most 4)
  std::vector<int> pair;         // sort swap: the two particles; else empty
  std::string cause;
};

struct PopEventOptions {
  double threshold = 0.1;  // a pixel is in a region where the excess is above this
  int min_pixels = 16;     // smaller regions are not events
  int particle_scale = 1;  // the method's
  // Pixels where the method's quads cover otherwise than the exact
  // silhouettes (nonzero); nullptr: never.
  const Plane<char>* coverage_differs = nullptr;
};

// The events between frame `then` and frame `now` of `camera` (width x
// height): the 8-connected regions of `excess` (per pixel, now's view)
// above the threshold, largest first, each explained. `pairs_now` and
// `distance_now`: now's exact pairs and distance map.
std::vector<PopEvent> popping_events(const Scene& scene, int camera, double then, double now, const Plane<float>& excess,
                                     const std::vector<ExactPair>& pairs_now, const Plane<float>& distance_now,
                                     const PopEventOptions& opt);

SBV_API_END
}  // namespace sbv
