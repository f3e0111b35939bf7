// Error metrics of a renderer against the exact reference (docs/design.md,
// "Metrics"):
// statistics of per-pixel and per-fragment errors, coverage, and the
// clipping and popping scores. Sums in double; NaN and Inf are counted,
// never skipped silently.
#pragma once

#include <sbv/util/api.h>

#include <sbv/scene/camera.h>
#include <sbv/splat/splat.h>
#include <sbv/util/image.h>
#include <sbv/util/plane.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <vector>

namespace sbv {
SBV_API_BEGIN

// Statistics of absolute errors, one per pixel (or fragment).
struct ErrorStats {
  uint64_t count = 0;     // finite values
  uint64_t nan = 0, inf = 0;
  double mean = 0, rmse = 0, max = 0;
  int max_x = -1, max_y = -1;  // where the max is (-1: not a pixel)
  int nonfinite_x = -1, nonfinite_y = -1;  // the first NaN or Inf (-1: none)
  double p50 = 0, p95 = 0, p99 = 0;
};

// A pixel position.
struct PixelXY {
  int x = -1, y = -1;
};

// The k[i]-th smallest (0-based) of values, for each of n indices below
// values.size(): the value a full sort would put there, found by a
// histogram of order-preserving keys and a selection within one bucket.
void kth_smallest(const std::vector<double>& values, const size_t* k, int n, double* out);

// Stats of per-pixel errors; max_x/max_y is the first pixel (row-major)
// with the largest finite value.
ErrorStats error_stats(const Plane<double>& errors);
// error_stats(errors).rmse alone (the same bits), without the percentiles' sort.
double finite_rmse(const Plane<double>& errors);
// Stats of values located at `where` (one pixel per value: fragments).
ErrorStats error_stats(const std::vector<double>& values, const std::vector<PixelXY>& where);
nlohmann::json to_json(const ErrorStats& s);

// |m[name] - ref[ref_name]| per pixel (0 where both are the same infinity:
// no surface in either). Both images must have the same size.
Plane<double> channel_error(const ChannelImage& m, const char* name, const ChannelImage& ref, const char* ref_name);
// sqrt(mean over R, G, B of the squared difference) per pixel.
Plane<double> radiance_error(const ChannelImage& m, const ChannelImage& ref, const char* ref_prefix = "");
// One channel of an image as a plane; its R G B as one.
Plane<float> channel_plane(const ChannelImage& img, const char* name);
Plane<vec3f> rgb_plane(const ChannelImage& img);
// PSNR in dB for a peak value (infinite for rmse 0).
double psnr(double rmse, double peak = 1.0);

// Every (pixel, particle) pair whose exact pixel ray has a non-empty chord
// beyond the near plane, with the article-model opacity of the chord
// clipped to [near, distance]: the exact counterpart of a fragment.
struct ExactPair {
  int x = 0, y = 0;
  int particle = -1;  // flat id: offset of its system + element index
  double ds = 0.0;    // clipped chord length
  double alpha = 0.0;
  double t0 = 0.0, t1 = 0.0;  // the unclipped chord [tc - w, tc + w]
};
// `distance`: the exact distance map of this view.
std::vector<ExactPair> exact_pairs(const Scene& scene, const View& view, double t, const Plane<float>& distance);
// The same into `out`, its storage reused (a frame's pairs, frame after frame).
void exact_pairs(const Scene& scene, const View& view, double t, const Plane<float>& distance, std::vector<ExactPair>& out);
// Flat id of particle `index` of system `system`.
int flat_particle_id(const Scene& scene, int system, int index);
// Its inverse: the (system, index) of flat id `id`.
std::pair<int, int> particle_of_flat_id(const Scene& scene, int id);

// The exact pairs of a view by pixel, what fragment_metrics searches: made
// once (index_pairs) for every log of that view.
struct PairIndex {
  int width = 0, height = 0;
  std::vector<uint32_t> start;  // pixel y * width + x holds pairs [start[p], start[p + 1])
  std::vector<int> particle;    // each pair's particle
};
// `exact` in exact_pairs' strictly increasing (y, x, particle) order, inside
// the view (an Error otherwise).
PairIndex index_pairs(const View& view, const std::vector<ExactPair>& exact);

// What a fragment log measures against exact pairs (fragment_metrics).
struct FragmentMetrics {
  ErrorStats ds_abs, ds_rel, alpha;
  uint64_t fragments = 0;
  uint64_t negative_alpha = 0;      // fragments with alpha < 0
  uint64_t missed_pairs = 0;        // exact pairs with ds > 0 and no fragment
  uint64_t missed_pixels = 0;       // pixels with at least one missed pair
  uint64_t exact_pairs = 0;         // exact pairs with ds > 0
  uint64_t extra_fragments = 0;     // fragments with alpha != 0 where the exact ray misses the sphere
};

// Per-fragment and coverage figures of a fragment log against exact pairs
// of the same view, in exact_pairs' order, with their index (an Error
// where it is not theirs). A pair matches the first fragment of its
// particle at its pixel in log order.
FragmentMetrics fragment_metrics(const Scene& scene, const View& view, const std::vector<FragmentSpan>& log,
                                 const std::vector<ExactPair>& exact, const PairIndex& index);
// The same of a log in one vector, the index made here.
FragmentMetrics fragment_metrics(const Scene& scene, const View& view, const std::vector<SplatFragment>& log,
                                 const std::vector<ExactPair>& exact);
nlohmann::json to_json(const FragmentMetrics& f);

// Pixels whose pixel ray has a particle chord cut by the opaque surface.
// `distance` is the exact distance map the pairs were made with.
Plane<char> surface_cut_mask(const std::vector<ExactPair>& exact, const Plane<float>& distance);

// An artifact score and the pixel where it is reached ((-1, -1): score 0,
// nowhere).
struct Worst {
  double score = 0;
  PixelXY at;
};

// Clipping score (docs/design.md, "Metrics"): the largest jump of A between 4-neighbours,
// both in `mask`, beyond the reference's jump there.
Worst clipping_score(const ChannelImage& m, const ChannelImage& ref, const Plane<char>& mask);

// Popping score of one frame pair: the largest per-pixel change of A
// beyond the reference's change.
Worst popping_score(const ChannelImage& m0, const ChannelImage& m1, const ChannelImage& r0, const ChannelImage& r1);

SBV_API_END
}  // namespace sbv
