// Exact reprojection between two frames of one camera (docs/design.md,
// "Popping, measured exactly"): where what each pixel shows now was at another
// time, from the scene itself instead of optical flow. A pixel's motion is
// the blend-weighted mean of its contributors' motions: each particle it
// crosses (the midpoint of its clipped chord, carried by the particle's
// node and morph), the opaque surface behind (its triangle point, carried
// by its instance's node) and the background (a direction). A pixel is
// masked where a contributor that counts was hidden then: behind a
// surface, in front of the near plane or outside the view.
#pragma once

#include <sbv/util/api.h>

#include <sbv/math/math.h>
#include <sbv/metrics/flip.h>
#include <sbv/metrics/metrics.h>
#include <sbv/scene/scene.h>
#include <sbv/util/plane.h>

#include <cstdint>
#include <vector>

namespace sbv {
SBV_API_BEGIN

struct Reprojection {
  int width = 0, height = 0;
  std::vector<vec2f> from;     // raster point (pixel centres at +0.5) at the other time; valid pixels only
  std::vector<uint8_t> valid;  // 1: every contributor of weight >= kReprojectWeight was visible then
  size_t valid_pixels = 0;
};

// A contributor whose blend weight is below this may be hidden then
// without masking the pixel (its motion is left out of the mean).
constexpr double kReprojectWeight = 0.01;

// Each pixel of camera `camera` at time `now` (width x height, its exact
// pairs `pairs_now` from exact_pairs) reprojected to time `then`.
Reprojection reproject(const Scene& scene, int camera, double now, double then, int width, int height,
                       const std::vector<ExactPair>& pairs_now);

// `then_img` sampled (bilinear, edge-clamped) where each valid pixel was
// then; a masked pixel keeps `now_img`'s value, so that it differs nowhere.
Plane<vec3f> warp(const Plane<vec3f>& then_img, const Reprojection& r, const Plane<vec3f>& now_img);

// LDR-FLIP per pixel between `then_img` warped by `r` and `now_img`
// (`now_side`: its LDR side at `ppd`); masked pixels are 0.
Plane<float> warped_ldr_flip(const Plane<vec3f>& then_img, const Reprojection& r, const Plane<vec3f>& now_img, const FlipSide& now_side,
                             double ppd);

// StopThePop's border: the pixels nearer an edge than this are left out
// of a warped score (20 px, or a sixteenth of the shorter side below 320).
int warp_border(int width, int height);
// The mean of `v` over the valid pixels at least warp_border() from every edge.
double masked_mean(const Plane<float>& v, const Reprojection& r);

SBV_API_END
}  // namespace sbv
