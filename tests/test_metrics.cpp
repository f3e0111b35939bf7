// The metric functions on small hand-made images and logs with answers
// worked out by hand: statistics, channel errors, fragment matching, and
// the clipping and popping scores (including the negative cases that must
// score 0).
#include "metrics/metrics.h"
#include "test_util.h"

#include <cmath>

namespace sbv {
namespace {

// A one-channel image named `name` from rows of values.
ChannelImage image(const char* name, int w, int h, std::vector<float> v) {
  ChannelImage img;
  img.width = w;
  img.height = h;
  img.names = {name};
  img.data = std::move(v);
  return img;
}

TEST(Metrics, ErrorStatsCountsNonFiniteAndLocatesTheMax) {
  Plane<double> e(2, 2);
  e.data = {0.0, 1.0, std::nan(""), 3.0};
  const ErrorStats s = error_stats(e);
  EXPECT_EQ(s.count, 3u);
  EXPECT_EQ(s.nan, 1u);
  EXPECT_EQ(s.inf, 0u);
  EXPECT_DOUBLE_EQ(s.mean, 4.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(10.0 / 3.0));
  EXPECT_EQ(s.max, 3.0);
  EXPECT_EQ(s.max_x, 1);
  EXPECT_EQ(s.max_y, 1);
  EXPECT_EQ(s.p50, 1.0);  // nearest rank of [0, 1, 3]
  EXPECT_EQ(s.p99, 3.0);
  e.data = {inf, -inf, std::nan(""), inf};
  const ErrorStats none = error_stats(e);
  EXPECT_EQ(none.count, 0u);
  EXPECT_EQ(none.inf, 3u);
  EXPECT_EQ(none.max_x, -1) << "no finite value: no pixel";
  // Located values: the max's pixel is its own, not a row-major position.
  const ErrorStats loc = error_stats({0.5, 2.0, 1.0}, {{7, 1}, {3, 9}, {0, 0}});
  EXPECT_EQ(loc.max, 2.0);
  EXPECT_EQ(loc.max_x, 3);
  EXPECT_EQ(loc.max_y, 9);
}

TEST(Metrics, ChannelErrorTreatsMatchingInfinitiesAsAgreement) {
  const ChannelImage m = image("distance", 3, 1, {1.0f, float(inf), float(inf)});
  const ChannelImage r = image("distance", 3, 1, {1.5f, float(inf), 2.0f});
  const Plane<double> e = channel_error(m, "distance", r, "distance");
  EXPECT_EQ(e(0, 0), 0.5);
  EXPECT_EQ(e(1, 0), 0.0);
  EXPECT_TRUE(std::isinf(e(2, 0))) << "a surface the candidate lost is an infinite error";
  EXPECT_THROW(channel_error(m, "A", r, "distance"), Error);
}

TEST(Metrics, ClippingScoreIsTheExcessJumpInsideTheMask) {
  // A row: the method jumps 0 -> 1 where the reference rises only 0.25.
  const ChannelImage m = image("A", 3, 2, {0.0f, 1.0f, 1.0f, 0.0f, 1.0f, 1.0f});
  const ChannelImage r = image("A", 3, 2, {0.0f, 0.25f, 1.0f, 0.0f, 0.25f, 1.0f});
  Plane<char> all(3, 2, 1);
  const Worst w = clipping_score(m, r, all);
  EXPECT_EQ(w.score, 0.75);
  EXPECT_EQ(w.at.x, 0);
  EXPECT_EQ(w.at.y, 0);
  // The same jump with one end outside the mask is not clipping.
  Plane<char> right(3, 2, 1);
  right(0, 0) = right(0, 1) = 0;
  const Worst none = clipping_score(m, r, right);
  EXPECT_EQ(none.score, 0.0);
  EXPECT_EQ(none.at.x, -1);
  // Vertical neighbours count too.
  const ChannelImage mv = image("A", 1, 2, {0.5f, 0.0f});
  const ChannelImage rv = image("A", 1, 2, {0.5f, 0.5f});
  EXPECT_EQ(clipping_score(mv, rv, Plane<char>(1, 2, 1)).score, 0.5);
  // A method that follows the reference scores 0.
  EXPECT_EQ(clipping_score(r, r, all).score, 0.0);
}

TEST(Metrics, PoppingScoreIsTheExcessChangeBetweenFrames) {
  const ChannelImage m0 = image("A", 2, 1, {0.25f, 0.5f}), m1 = image("A", 2, 1, {1.0f, 0.5f});
  const ChannelImage r0 = image("A", 2, 1, {0.25f, 0.125f}), r1 = image("A", 2, 1, {0.5f, 0.125f});
  const Worst w = popping_score(m0, m1, r0, r1);
  EXPECT_EQ(w.score, 0.5);  // changed by 0.75 where the reference changed by 0.25
  EXPECT_EQ(w.at.x, 0);
  // Following the reference's own change is not popping.
  EXPECT_EQ(popping_score(r0, r1, r0, r1).score, 0.0);
}

TEST(Metrics, FragmentMetricsMatchFragmentsToExactPairs) {
  Scene scene;
  scene.particles.resize(2);
  scene.particles[0].positions.assign(2, vec3(0.0));  // flat ids 0, 1
  scene.particles[1].positions.assign(1, vec3(0.0));  // flat id 2
  View view;
  view.width = 4;
  view.height = 2;
  const std::vector<SplatFragment> log = {
      {0, 0, 0, 0, 1.0f, 0.5f},   // matches pair (0, 0, id 0): ds off by 0.25
      {1, 0, 1, 0, 2.0f, -0.25f}, // matches (1, 0, id 2); negative alpha
      {2, 0, 0, 1, 0.0f, 0.25f},  // no exact pair: an extra fragment
  };
  std::vector<ExactPair> exact = {
      {0, 0, 0, 1.25, 0.5, 0, 0, 0}, {1, 0, 2, 2.0, 0.0, 0, 0, 0},
      {3, 0, 0, 0.5, 0.1, 0, 0, 0}, {3, 0, 1, 0.5, 0.1, 0, 0, 0},  // both missed, one pixel
      {2, 1, 0, 0.0, 0.0, 0, 0, 0},                                // empty chord: not counted as missed
  };
  const FragmentMetrics fm = fragment_metrics(scene, view, log, exact);
  EXPECT_EQ(fm.fragments, 3u);
  EXPECT_EQ(fm.negative_alpha, 1u);
  EXPECT_EQ(fm.exact_pairs, 4u);
  EXPECT_EQ(fm.missed_pairs, 2u);
  EXPECT_EQ(fm.missed_pixels, 1u);
  EXPECT_EQ(fm.extra_fragments, 1u);
  EXPECT_EQ(fm.ds_abs.count, 2u);
  EXPECT_DOUBLE_EQ(fm.ds_abs.max, 0.25);
  EXPECT_EQ(fm.ds_abs.max_x, 0);
  EXPECT_DOUBLE_EQ(fm.ds_rel.max, 0.2);
  EXPECT_DOUBLE_EQ(fm.alpha.max, 0.25);
  EXPECT_EQ(fm.alpha.max_x, 1);
}

}  // namespace
}  // namespace sbv
