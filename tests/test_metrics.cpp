// The metric functions on small hand-made images and logs with answers
// worked out by hand: statistics, channel errors, fragment matching, and
// the clipping and popping scores (including the negative cases that must
// score 0).
#include <sbv/metrics/metrics.h>
#include <sbv/scene/animation.h>
#include <sbv/scene/gltf_load.h>
#include <sbv/shade/detail.h>
#include <sbv/shade/volume.h>
#include "test_util.h"

#include <cmath>
#include <random>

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
      {0, 0, 0, 1.25, 0.5, 0, 0}, {1, 0, 2, 2.0, 0.0, 0, 0},
      {3, 0, 0, 0.5, 0.1, 0, 0}, {3, 0, 1, 0.5, 0.1, 0, 0},  // both missed, one pixel
      {2, 1, 0, 0.0, 0.0, 0, 0},                             // empty chord: not counted as missed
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

// sphere_raster_bounds is conservative and tight: every pixel whose centre
// ray meets the sphere (the exact chord, in double) lies inside the
// bounds, and the bounds reach at most 3 pixels past those pixels' box (one
// pixel of margin each side, one for the centre sampling, one for
// rounding) where the projection is 3 pixels or more inside the image. Random spheres of
// every size and place in front of the eye: on the axis, far off it (so
// the projection is clamped), grazing the eye plane (depth just above r)
// and tiny; four fields of view and aspects.
TEST(Metrics, SphereRasterBoundsHoldEveryHitPixelAndLittleMore) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double fovs[4] = {0.3, 0.9, 1.6, 2.6};
  const int sizes[4][2] = {{48, 32}, {31, 57}, {64, 64}, {17, 9}};
  int tight_checked = 0, hits_checked = 0;
  for (int k = 0; k < 2000; ++k) {
    View v;
    v.width = sizes[k % 4][0];
    v.height = sizes[k % 4][1];
    v.yfov = fovs[(k / 4) % 4];
    v.tan_half_y = std::tan(0.5 * v.yfov);
    v.tan_half_x = v.tan_half_y * v.width / v.height;
    v.znear = 0.01;
    const double depth = 0.5 + 20.0 * u(rng);
    double r = k % 7 == 0 ? 1e-4 * depth : (0.02 + 0.5 * u(rng)) * depth;
    if (k % 11 == 0) r = depth * (1.0 - 1e-6 * u(rng));  // grazing the eye plane
    const double spread = k % 5 == 0 ? 3.0 : 1.0;    // some far off the axis
    const vec3 p((2 * u(rng) - 1) * spread * v.tan_half_x * depth, (2 * u(rng) - 1) * spread * v.tan_half_y * depth, -depth);
    const PixelRect b = sphere_raster_bounds(v, p, r);
    ASSERT_TRUE(b.bounded) << k;
    int x0 = v.width, x1 = 0, y0 = v.height, y1 = 0;
    for (int y = 0; y < v.height; ++y)
      for (int x = 0; x < v.width; ++x) {
        if (!ray_sphere_chord(p, r, camera_ray_direction(v, x + 0.5, y + 0.5)).hit) continue;
        ASSERT_TRUE(x >= b.x0 && x < b.x1 && y >= b.y0 && y < b.y1) << "sphere " << k << " pixel " << x << "," << y;
        x0 = std::min(x0, x); x1 = std::max(x1, x + 1); y0 = std::min(y0, y); y1 = std::max(y1, y + 1);
        ++hits_checked;
      }
    // Tightness where the whole projection is 3 pixels or more inside the image.
    if (x1 > x0 && x0 >= 3 && y0 >= 3 && x1 <= v.width - 3 && y1 <= v.height - 3 && r > 0.01 * depth) {
      EXPECT_GE(b.x0, x0 - 3) << k;
      EXPECT_LE(b.x1, x1 + 3) << k;
      EXPECT_GE(b.y0, y0 - 3) << k;
      EXPECT_LE(b.y1, y1 + 3) << k;
      ++tight_checked;
    }
  }
  EXPECT_GT(hits_checked, 100000);
  EXPECT_GT(tight_checked, 200);
  // A sphere crossing the eye plane is not bounded.
  View v;
  v.width = v.height = 8;
  v.tan_half_x = v.tan_half_y = 1.0;
  EXPECT_FALSE(sphere_raster_bounds(v, vec3(0.0, 0.0, -1.0), 1.0).bounded);
}

// exact_pairs against the plain loop it replaces: every pixel, every view
// particle in id order, in (y, x, particle) order, the same bits. On every
// model under scenes/ (particles at band edges, cut by the near plane,
// behind surfaces) and a size whose rows are not a multiple of the bands'.
TEST(Metrics, ExactPairsAreThePlainLoopsOnEveryModel) {
  size_t models_with_pairs = 0;
  for (const std::string& path : test::every_model()) {
    const Scene scene = load_gltf(path);
    if (scene.cameras.empty()) continue;
    const int W = 37, H = 29;
    const View view = make_view(scene, 0, 0.0, W, H);
    Plane<float> distance(W, H, std::numeric_limits<float>::infinity());
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        if ((x * 7 + y * 3) % 5 == 0) distance(x, y) = 0.5f + 0.1f * float(x);  // some chords cut
    const auto ps = view_particles(scene, scene_pose(scene, 0.0), view, nullptr);
    std::vector<ExactPair> plain;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        for (const ViewParticle& p : ps) {
          const PixelRect b = sphere_raster_bounds(view, p.p, p.r);
          if (x < b.x0 || x >= b.x1 || y < b.y0 || y >= b.y1) continue;
          const vec3 v = camera_ray_direction(view, x + 0.5, y + 0.5);
          const SphereChord ch = ray_sphere_chord(p.p, p.r, v);
          if (!ch.hit) continue;
          const double t_near = view.znear / -v.z;
          if (!(ch.tc + ch.w > t_near)) continue;
          const double D = distance(x, y);
          const double ds = clip_chord(ch, t_near, std::isfinite(D) ? D : inf).length;
          // A detail texture scales the density on this ray (the explosion).
          const double tau = p.detail ? p.tau * detail_density_factor(*p.detail, detail_on_view_ray(scene, p, v, 0.0)) : p.tau;
          plain.push_back(ExactPair{x, y, flat_particle_id(scene, p.system, p.index), ds,
                                    -std::expm1(-tau * (p.r - ch.d) / p.r * ds), ch.tc - ch.w, ch.tc + ch.w});
        }
    const std::vector<ExactPair> got = exact_pairs(scene, view, 0.0, distance);
    ASSERT_EQ(got.size(), plain.size()) << path;
    for (size_t i = 0; i < got.size(); ++i) {
      const ExactPair &a = got[i], &b = plain[i];
      ASSERT_TRUE(a.x == b.x && a.y == b.y && a.particle == b.particle && a.ds == b.ds && a.alpha == b.alpha && a.t0 == b.t0 &&
                  a.t1 == b.t1)
          << path << " pair " << i;
    }
    models_with_pairs += !plain.empty();
  }
  EXPECT_GE(models_with_pairs, 4u);  // the bundled particle scenes at least
}

// fragment_metrics against plain matching (each pair takes the first logged
// fragment of its pixel and particle, by scanning the whole log), on random
// logs with repeated and stray fragments and random pairs.
TEST(Metrics, FragmentMetricsAreThePlainMatchOnRandomLogs) {
  std::mt19937 rng(7);
  for (int round = 0; round < 20; ++round) {
    Scene scene;
    scene.particles.resize(3);
    for (auto& ps : scene.particles) ps.positions.assign(size_t(1 + rng() % 5), vec3(0.0));
    const int ids = int(flat_particle_id(scene, 2, 0) + int(scene.particles[2].positions.size()));
    View view;
    view.width = 1 + int(rng() % 9);
    view.height = 1 + int(rng() % 7);
    auto uni = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
    std::vector<SplatFragment> log;
    for (int i = int(rng() % 120); i > 0; --i) {
      const int s = int(rng() % 3), k = int(rng() % scene.particles[size_t(s)].positions.size());
      log.push_back({int(rng() % unsigned(view.width)), int(rng() % unsigned(view.height)), s, k, float(uni(0, 2)),
                     float(uni(-0.2, 1)) * float(rng() % 4 != 0)});
    }
    std::vector<ExactPair> exact;
    for (int y = 0; y < view.height; ++y)
      for (int x = 0; x < view.width; ++x)
        for (int id = 0; id < ids; ++id)
          if (rng() % 3 == 0) exact.push_back({x, y, id, rng() % 5 ? uni(0, 2) : 0.0, uni(0, 1), 0, 0});
    // The plain match.
    FragmentMetrics want;
    std::vector<char> matched(log.size(), 0);
    std::vector<double> ds_abs, ds_rel, al;
    std::set<std::pair<int, int>> missed_at;
    for (const ExactPair& e : exact) {
      want.exact_pairs += e.ds > 0;
      size_t hit = log.size();
      for (size_t i = 0; i < log.size() && hit == log.size(); ++i)
        if (log[i].x == e.x && log[i].y == e.y && flat_particle_id(scene, log[i].system, log[i].index) == e.particle) hit = i;
      if (hit == log.size()) {
        if (e.ds > 0) {
          ++want.missed_pairs;
          missed_at.insert({e.y, e.x});
        }
        continue;
      }
      matched[hit] = 1;
      ds_abs.push_back(std::abs(double(log[hit].ds) - e.ds));
      if (e.ds > 0) ds_rel.push_back(std::abs(double(log[hit].ds) - e.ds) / e.ds);
      al.push_back(std::abs(double(log[hit].alpha) - e.alpha));
    }
    for (size_t i = 0; i < log.size(); ++i) {
      want.negative_alpha += log[i].alpha < 0;
      want.extra_fragments += !matched[i] && log[i].alpha != 0.0f;
    }
    const FragmentMetrics got = fragment_metrics(scene, view, log, exact);
    EXPECT_EQ(got.fragments, log.size());
    EXPECT_EQ(got.exact_pairs, want.exact_pairs);
    EXPECT_EQ(got.missed_pairs, want.missed_pairs);
    EXPECT_EQ(got.missed_pixels, missed_at.size());  // the pairs come in pixel order
    EXPECT_EQ(got.negative_alpha, want.negative_alpha);
    EXPECT_EQ(got.extra_fragments, want.extra_fragments);
    EXPECT_EQ(got.ds_abs.count, ds_abs.size());
    EXPECT_EQ(got.ds_rel.count, ds_rel.size());
    EXPECT_EQ(got.alpha.count, al.size());
    auto max_of = [](const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); };
    EXPECT_EQ(got.ds_abs.max, max_of(ds_abs));
    EXPECT_EQ(got.alpha.max, max_of(al));
  }
}

// The match finds a pixel's pairs by their order: pairs out of exact_pairs'
// (y, x, particle) order, repeated, or outside the view are refused, not
// matched wrongly.
TEST(Metrics, FragmentMetricsRefusePairsOutOfOrder) {
  Scene scene;
  scene.particles.resize(1);
  scene.particles[0].positions.assign(3, vec3(0.0));
  View view;
  view.width = 4;
  view.height = 3;
  const std::vector<SplatFragment> log = {{1, 1, 0, 0, 1.0f, 0.5f}, {2, 1, 0, 1, 1.0f, 0.5f}};
  auto pair = [](int x, int y, int id) { return ExactPair{x, y, id, 1.0, 0.5, 0, 0}; };
  const std::vector<ExactPair> ordered = {pair(1, 1, 0), pair(2, 1, 0), pair(2, 1, 1), pair(0, 2, 2)};
  const FragmentMetrics fm = fragment_metrics(scene, view, log, ordered);
  EXPECT_EQ(fm.exact_pairs, 4u);
  EXPECT_EQ(fm.missed_pairs, 2u);  // (2, 1, 0) and (0, 2, 2)
  EXPECT_EQ(fm.ds_abs.count, 2u);
  const std::vector<std::vector<ExactPair>> bad = {
      {pair(2, 1, 0), pair(1, 1, 0)},  // x out of order
      {pair(0, 2, 0), pair(1, 1, 0)},  // y out of order
      {pair(2, 1, 1), pair(2, 1, 0)},  // particle out of order within a pixel
      {pair(1, 1, 0), pair(1, 1, 0)},  // the same pair twice
      {pair(4, 0, 0)},                 // outside the view
      {pair(0, -1, 0)}};
  for (const auto& exact : bad) EXPECT_THROW(fragment_metrics(scene, view, log, exact), Error);
  // A fragment of no particle (system or index out of range, or outside
  // the view) is refused, not taken for another system's particle.
  const std::vector<std::vector<SplatFragment>> stray = {
      {{1, 1, 0, 3, 1.0f, 0.5f}}, {{1, 1, 0, -1, 1.0f, 0.5f}}, {{1, 1, 1, 0, 1.0f, 0.5f}}, {{4, 1, 0, 0, 1.0f, 0.5f}}};
  for (const auto& l : stray) EXPECT_THROW(fragment_metrics(scene, view, l, ordered), Error);
}

// Percentiles are order statistics of the finite values: checked against a
// full sort on random data with repeats, NaN and Inf.
TEST(Metrics, PercentilesAreTheSortedValues) {
  std::mt19937 rng(11);
  for (int round = 0; round < 50; ++round) {
    std::vector<double> v(size_t(1 + rng() % 300));
    for (double& x : v) x = double(rng() % 40) / 8.0;
    if (round % 3 == 0) v[0] = std::nan("");
    if (round % 4 == 0) v.back() = inf;
    const ErrorStats s = error_stats(v, std::vector<PixelXY>(v.size()));
    std::vector<double> f;
    for (double x : v)
      if (std::isfinite(x)) f.push_back(x);
    std::sort(f.begin(), f.end());
    auto at = [&](double p) { return f[std::min(f.size() - 1, size_t(std::floor(p * double(f.size() - 1) + 0.5)))]; };
    ASSERT_EQ(s.p50, at(0.50)) << round;
    ASSERT_EQ(s.p95, at(0.95)) << round;
    ASSERT_EQ(s.p99, at(0.99)) << round;
  }
}

// The selection behind the percentiles on what a histogram could get
// wrong: values over hundreds of binades, negative and zero (both signs),
// all equal, heavy ties, sizes up to 2e5, several k in one bucket. Each k
// must give the value a full sort puts there.
TEST(Metrics, KthSmallestIsTheSortedValue) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-300.0, 300.0);
  for (int round = 0; round < 40; ++round) {
    std::vector<double> v(size_t(1 + rng() % (round < 20 ? 500 : 200000)));
    for (double& x : v) {
      switch (round % 5) {
        case 0: x = std::pow(10.0, u(rng)) * ((rng() & 1) ? 1.0 : -1.0); break;  // many binades, both signs
        case 1: x = rng() % 3 ? double(rng() % 2) : ((rng() & 1) ? 0.0 : -0.0); break;  // zeros of both signs and ones
        case 2: x = 0.25; break;  // all equal
        case 3: x = 1.0 + double(rng() % 1000) * 1e-15; break;  // one narrow range
        default: x = double(rng() % 50) / 7.0 - 3.0; break;  // ties
      }
    }
    std::vector<double> sorted = v;
    std::sort(sorted.begin(), sorted.end());
    size_t k[5];
    for (size_t& ki : k) ki = size_t(rng() % v.size());
    std::sort(std::begin(k), std::end(k));
    k[1] = k[0];  // two equal ks
    double got[5];
    kth_smallest(v, k, 5, got);
    for (int i = 0; i < 5; ++i) {
      ASSERT_EQ(got[i], sorted[k[i]]) << "round " << round << " k " << k[i] << " of " << v.size();
    }
  }
}

}  // namespace
}  // namespace sbv
