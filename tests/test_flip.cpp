// ꟻLIP against published numbers and the papers' stated properties: the
// colour pipeline on the sRGB primaries' CIE L*a*b* values, filters that
// integrate to 1, detectors that respond where they should, zero error for
// identical images, and an edge shifted by one pixel.
#include <sbv/metrics/flip.h>
#include <sbv/app/validation.h>
#include <sbv/scene/gltf_load.h>
#include <sbv/splat/splat.h>
#include "test_util.h"
#include <sbv/trace/reference.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

namespace sbv {
namespace {

Plane<vec3f> constant(int w, int h, float v) { return Plane<vec3f>(w, h, vec3f(v)); }

// A vertical step edge between grey levels lo and hi at column x0.
Plane<vec3f> step(int w, int h, int x0, float lo, float hi) {
  Plane<vec3f> p(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) p(x, y) = vec3f(x < x0 ? lo : hi);
  return p;
}

TEST(Flip, DefaultViewingIs67PixelsPerDegree) {
  EXPECT_NEAR(pixels_per_degree(FlipViewing{}), 67.0206, 1e-4);  // the papers' 0.7 m, 0.7 m wide, 3840 px
  FlipViewing v;
  v.ppd_override = 30;
  EXPECT_EQ(pixels_per_degree(v), 30);
}

// The inline cube root of L*a*b* gives libm's bits: on the range the
// colour pipeline takes it over (t > (6/29)^3, up to a little above 1),
// at powers of two and their neighbours, and over every binade of both
// signs; zero, subnormals, infinities and NaN go to std::cbrt.
TEST(Flip, LabCubeRootIsLibmsBitForBit) {
  auto same = [](double x) {
    const double a = lab_cbrt(x), b = std::cbrt(x);
    return std::memcmp(&a, &b, sizeof a) == 0;
  };
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> lab(0.008, 1.2), expo(-1000.0, 1000.0);
  int differ = 0;
  for (int i = 0; i < 2000000; ++i) differ += !same(lab(rng));
  for (int i = 0; i < 2000000; ++i) {
    const double x = std::exp2(expo(rng));
    differ += !same(x) + !same(-x);
  }
  for (int e = -1074; e <= 1023; ++e) {
    const double p = std::ldexp(1.0, e);
    differ += !same(p) + !same(std::nextafter(p, 0.0)) + !same(std::nextafter(p, inf)) + !same(-p);
  }
  for (double x : {0.0, -0.0, 1e-310, -4e-320, inf, -inf, std::nan(""), 27.0, 0.125, 1.0, 0.0088564516790356308})
    differ += !same(x) && !(std::isnan(x) && std::isnan(lab_cbrt(x)));
  EXPECT_EQ(differ, 0);
}

// lab_f on many values at once (AVX2 where the CPU has it) gives lab_f's
// bits one at a time: on the pipeline's range, both sides of (6/29)^3,
// every binade of both signs, every power of two and its neighbours, zero,
// subnormals, infinities and NaN, in groups that leave a tail.
TEST(Flip, LabFInPlaceIsLabFBitForBit) {
  std::vector<double> v;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> lab(0.0, 1.2), expo(-1000.0, 1000.0);
  for (int i = 0; i < 1000000; ++i) v.push_back(lab(rng));
  for (int i = 0; i < 1000000; ++i) {
    const double x = std::exp2(expo(rng));
    v.push_back(x);
    v.push_back(-x);
  }
  for (int e = -1074; e <= 1023; ++e) {
    const double p = std::ldexp(1.0, e);
    for (double x : {p, std::nextafter(p, 0.0), std::nextafter(p, inf), -p}) v.push_back(x);
  }
  const double d3 = (6.0 / 29.0) * (6.0 / 29.0) * (6.0 / 29.0);
  for (double x : {0.0, -0.0, 1e-310, -4e-320, inf, -inf, std::nan(""), 27.0, 0.125, 1.0, d3, std::nextafter(d3, 0.0), std::nextafter(d3, 1.0)})
    v.push_back(x);
  v.push_back(0.5);  // a tail of lanes after the last group of four
  std::vector<double> got = v;
  lab_f_in_place(got.data(), got.size());
  size_t differ = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    const double want = lab_f(v[i]);
    differ += std::memcmp(&want, &got[i], sizeof want) != 0 && !(std::isnan(want) && std::isnan(got[i]));
  }
  EXPECT_EQ(differ, 0u) << "of " << v.size();
  EXPECT_EQ(lab_f(1.0), 1.0);
  EXPECT_EQ(lab_f(0.0), 4.0 / 29.0);
}

TEST(Flip, ColourPipelineMatchesPublishedLabOfTheSrgbPrimaries) {
  // CIE L*a*b* (D65) of the sRGB primaries and white, as tabulated (e.g.
  // Lindbloom's calculator): the pipeline's linear RGB -> XYZ -> L*a*b*.
  struct Case {
    vec3 rgb, lab;
  };
  const Case cases[] = {{vec3(1, 0, 0), vec3(53.2408, 80.0925, 67.2032)},
                        {vec3(0, 1, 0), vec3(87.7347, -86.1827, 83.1793)},
                        {vec3(0, 0, 1), vec3(32.2970, 79.1875, -107.8602)},
                        {vec3(1, 1, 1), vec3(100, 0, 0)}};
  for (const Case& c : cases) {
    const vec3 lab = linrgb_to_lab(c.rgb);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(lab[k], c.lab[k], 0.01) << c.rgb.x << c.rgb.y << c.rgb.z << " component " << k;
  }
  // YCxCz is L*a*b* without the cube root: white is (100, 0, 0), and the
  // transform inverts.
  const vec3 w = linrgb_to_ycxcz(vec3(1));
  EXPECT_NEAR(w.x, 100, 1e-6);
  EXPECT_NEAR(w.y, 0, 1e-6);
  EXPECT_NEAR(w.z, 0, 1e-6);
  for (const vec3& c : {vec3(0.2, 0.5, 0.9), vec3(1, 0, 0), vec3(0.01, 0.02, 0.0)})
    EXPECT_LT(glm::length(ycxcz_to_linrgb(linrgb_to_ycxcz(c)) - c), 2e-7);  // the inverse matrix has 10 digits, as in the papers' code
  // Hunt's adjustment scales a and b by L / 100; HyAB is |dL| + |d(a, b)|.
  const vec3 h = hunt_adjust(vec3(50, 20, -10));
  EXPECT_DOUBLE_EQ(h.y, 10);
  EXPECT_DOUBLE_EQ(h.z, -5);
  EXPECT_DOUBLE_EQ(hyab(vec3(50, 10, -5), vec3(40, 13, -1)), 15.0);
}

TEST(Flip, FiltersIntegrateToOneAndDetectorsToPlusMinusOne) {
  const double ppd = pixels_per_degree(FlipViewing{});
  for (int c = 0; c < 3; ++c) {
    const SeparableKernel k = csf_kernel(ppd, c);
    EXPECT_EQ(k.radius, 10);  // ceil(3 sqrt(0.04 / (2 pi^2)) 67.02)
    double s = 0;
    for (int j = -k.radius; j <= k.radius; ++j)
      for (int i = -k.radius; i <= k.radius; ++i) s += k.at(i, j);
    EXPECT_NEAR(s, 1.0, 1e-12) << "channel " << c;
    EXPECT_GT(k.at(0, 0), k.at(3, 0));  // peaked at the centre
  }
  for (bool point : {false, true}) {
    const SeparableKernel k = feature_kernel(ppd, point);
    double pos = 0, neg = 0;
    for (int j = -k.radius; j <= k.radius; ++j)
      for (int i = -k.radius; i <= k.radius; ++i) (k.at(i, j) > 0 ? pos : neg) += k.at(i, j);
    EXPECT_NEAR(pos, 1.0, 1e-12);
    EXPECT_NEAR(neg, -1.0, 1e-12);
  }
}

TEST(Flip, IdenticalImagesGiveZeroEverywhere) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 4.0f);
  Plane<vec3f> img(40, 30);
  for (vec3f& c : img.data) c = vec3f(u(rng), u(rng), u(rng));
  const double ppd = 67.02;
  for (const Plane<float>& f : {ldr_flip(img, img, ppd), hdr_flip(img, img, ppd)})
    for (float v : f.data) ASSERT_EQ(v, 0.0f);
}

TEST(Flip, EdgeShiftedByOnePixel) {
  // A black-to-white edge shifted by one pixel: error along the edge, none
  // far from it; a low-contrast edge shifted the same way errs less.
  const int W = 64, H = 16;
  const double ppd = 67.02;
  const Plane<float> hi = ldr_flip(step(W, H, 32, 0.0f, 1.0f), step(W, H, 33, 0.0f, 1.0f), ppd);
  const Plane<float> lo = ldr_flip(step(W, H, 32, 0.4f, 0.5f), step(W, H, 33, 0.4f, 0.5f), ppd);
  EXPECT_GT(hi(32, 8), 0.5f) << "the pixel that changed from black to white";
  EXPECT_LT(hi(2, 8), 1e-3f);
  EXPECT_LT(hi(62, 8), 1e-3f);
  EXPECT_GT(hi(32, 8), 2.0f * lo(32, 8));
  EXPECT_GT(lo(32, 8), 0.0f);
}

TEST(Flip, DetectorsRespondToEdgesAndPoints) {
  // Applied by hand (replicate padding) to a unit step and to a dot.
  const double ppd = 67.02;
  auto respond = [](const SeparableKernel& k, auto&& img, int x, int y) {
    double s = 0;
    for (int j = -k.radius; j <= k.radius; ++j)
      for (int i = -k.radius; i <= k.radius; ++i) s += k.at(i, j) * img(x + i, y + j);
    return s;
  };
  auto unit_step = [](int x, int) { return x >= 0 ? 1.0 : 0.0; };
  auto dot = [](int x, int y) { return x == 0 && y == 0 ? 1.0 : 0.0; };
  const SeparableKernel edge = feature_kernel(ppd, false), point = feature_kernel(ppd, true);
  EXPECT_EQ(edge.radius, 9);  // 3 sd, sd = 0.5 x 0.082 x ppd = 2.75
  const double at_edge = std::abs(respond(edge, unit_step, 0, 0)), flat = std::abs(respond(edge, unit_step, 30, 0));
  EXPECT_GT(at_edge, 0.4);
  EXPECT_LT(flat, 1e-12);
  for (int x : {-6, -3, 3, 6}) EXPECT_GT(at_edge, std::abs(respond(edge, unit_step, x, 0)));
  const double on_dot = std::abs(respond(point, dot, 0, 0));
  for (auto [x, y] : {std::pair{2, 0}, {0, 2}, {5, 5}, {12, 0}}) EXPECT_GT(on_dot, std::abs(respond(point, dot, x, y))) << x << "," << y;
}

TEST(Flip, PoolingLikeNvidiasTool) {
  Plane<float> f(4, 1);
  f.data = {0.0f, 0.2f, 0.2f, 0.6f};
  const FlipPool p = pool_flip(f);
  EXPECT_NEAR(p.mean, 0.25, 1e-7);
  EXPECT_EQ(p.min, 0.0);
  EXPECT_NEAR(p.max, 0.6, 1e-7);
  // Weighted by the error itself: cumulative 0, 0.2, 0.4, 1.0 of 1.0.
  EXPECT_NEAR(p.weighted_q1, 0.2, 1e-7);
  EXPECT_NEAR(p.weighted_median, 0.6, 1e-7);
  EXPECT_NEAR(p.weighted_q3, 0.6, 1e-7);
  EXPECT_EQ(p.histogram[0], 1u);
  EXPECT_EQ(p.histogram[4], 2u);
  EXPECT_EQ(p.histogram[12], 1u);
}

TEST(Flip, HdrExposuresComeFromTheReference) {
  // Luminance max 8, median 0.5: start log2(x / 8), stop log2(x / 0.5),
  // x where ACES reaches 0.85; at least two exposures.
  Plane<vec3f> img = constant(4, 1, 0.5f);
  img(3, 0) = vec3f(8.0f);
  const ExposureRange e = flip_exposures(img);
  EXPECT_NEAR(e.stop - e.start, 4.0, 1e-6);
  EXPECT_EQ(e.count, 4);
  EXPECT_EQ(flip_exposures(constant(4, 4, 0.0f)).count, 2) << "black: no infinite stop";
}

TEST(Flip, ValidateRunsTheFlipGroupOnEveryBundledScene) {
  for (const char* name : {"single-sphere", "ground-clip", "duck-smoke", "flythrough"}) {
    ValidateOptions vo;
    vo.width = 48;
    vo.height = 32;
    vo.times = {1.5, 1.52};
    vo.metrics = {"flip"};
    vo.methods = {splat_method("planar"), splat_method("spherical-exact")};
    const nlohmann::json r = run_validation(load_gltf(test::source_path(std::string("scenes/") + name + "/" + name + ".gltf")), vo).results;
    for (const char* m : {"planar", "spherical-exact"}) {
      const auto& f = r["results"][m]["frames"][1]["flip"];
      for (const char* k : {"hdr", "ldr"}) {
        EXPECT_GE(f[k]["mean"].get<double>(), 0.0) << name << " " << m;
        EXPECT_LE(f[k]["max"].get<double>(), 1.0) << name << " " << m;
      }
      EXPECT_TRUE(r["results"][m]["flip"]["temporal"].contains("n1")) << name;
    }
    // The exact geometry's FLIP is float rounding; planar's is not smaller.
    EXPECT_LT(r["results"]["spherical-exact"]["frames"][0]["flip"]["hdr"]["mean"].get<double>(), 1e-3) << name;
    EXPECT_GE(r["results"]["planar"]["frames"][0]["flip"]["hdr"]["mean"].get<double>(),
              r["results"]["spherical-exact"]["frames"][0]["flip"]["hdr"]["mean"].get<double>()) << name;
  }
}

// Temporal FLIP reuses the method's LDR side of the frame before: it must
// equal the frame pair's LDR-FLIP made from the two renders, minus the
// reference's own (checked on four flythrough frames, where every frame
// differs from the one before; control: the pair two frames apart differs).
TEST(Flip, TemporalFlipIsTheFramePairsOwn) {
  const Scene scene = load_gltf(test::source_path("scenes/flythrough/flythrough.gltf"));
  ValidateOptions vo;
  vo.width = 48;
  vo.height = 40;
  vo.times = {1.5, 1.52, 1.54, 1.56};
  vo.metrics = {"flip"};
  vo.methods = {splat_method("spherical")};
  const nlohmann::json r = run_validation(scene, vo).results;
  const double ppd = pixels_per_degree(vo.flip_viewing);
  auto mean = [](const Plane<float>& p) {
    double s = 0;
    for (float v : p.data) s += v;
    return s / double(p.size());
  };
  std::vector<Plane<vec3f>> img, ref;
  for (double t : vo.times) {
    SplatOptions o;
    o.method = splat_method("spherical");
    img.push_back(rgb_plane(render_splat(scene, 0, t, vo.width, vo.height, o, nullptr)));
    ReferenceOptions ro;
    ref.push_back(rgb_plane(render_reference(scene, 0, t, vo.width, vo.height, ro, nullptr)));
  }
  for (size_t i = 1; i < vo.times.size(); ++i) {
    const double want = mean(ldr_flip(img[i - 1], img[i], ppd)) - mean(ldr_flip(ref[i - 1], ref[i], ppd));
    EXPECT_EQ(r["results"]["spherical"]["frames"][i]["flip"]["temporal"]["n1"].get<double>(), want) << i;
    if (i >= 2) {
      const double two_apart = mean(ldr_flip(img[i - 2], img[i], ppd)) - mean(ldr_flip(ref[i - 2], ref[i], ppd));
      EXPECT_NE(r["results"]["spherical"]["frames"][i]["flip"]["temporal"]["n1"].get<double>(), two_apart) << i;
    }
  }
}

// The filters run in float, like NVIDIA's implementations: on a constant
// image they must give back the colour (the CSF filters integrate to 1)
// to float rounding of L*a*b* values near 100, and no features (the
// detectors integrate to 0); control: a wrong colour is far outside that.
TEST(Flip, FloatFiltersGiveBackAConstantImage) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int round = 0; round < 8; ++round) {
    const vec3f c(u(rng), u(rng), u(rng));
    const FlipSide side = flip_side(Plane<vec3f>(40, 24, c), 67.02);
    const vec3 want = hunt_adjust(linrgb_to_lab(vec3(c)));
    for (size_t i = 0; i < side.lab.size(); ++i) {
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(side.lab.data[i][k], want[k], 2e-3) << round << " component " << k;
      ASSERT_LT(side.edge.data[i], 1e-5f);
      ASSERT_LT(side.point.data[i], 1e-5f);
    }
    const vec3 other = hunt_adjust(linrgb_to_lab(vec3(c) * 0.99 + 0.005));
    EXPECT_GT(std::abs(other.x - want.x) + std::abs(other.y - want.y) + std::abs(other.z - want.z), 0.02) << round;
  }
}

// pool_flip orders the values by a radix sort: its figures must be those
// of a plain sort, bit for bit, on maps with ties, zeros of both signs,
// values near 1 and a wide range (1e-9 to 1).
TEST(Flip, PoolingEqualsThePlainSort) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> u(-9.0f, 0.0f);
  for (int round = 0; round < 12; ++round) {
    Plane<float> map(1 + int(rng() % 97), 1 + int(rng() % 61));
    for (float& v : map.data) {
      const unsigned r = rng() % 10;
      v = r == 0 ? 0.0f : r == 1 ? -0.0f : r == 2 ? 1.0f : r == 3 ? 0.5f : std::pow(10.0f, u(rng));
    }
    std::vector<double> sorted(map.data.begin(), map.data.end());
    std::sort(sorted.begin(), sorted.end());
    double sum = 0;
    for (double x : sorted) sum += x;
    auto weighted = [&](double q) {
      double acc = 0;
      for (double x : sorted) {
        acc += x;
        if (acc >= q * sum) return x;
      }
      return sorted.back();
    };
    const FlipPool p = pool_flip(map);
    EXPECT_EQ(p.mean, sum / double(sorted.size())) << round;
    EXPECT_EQ(p.min, sorted.front()) << round;
    EXPECT_EQ(p.max, sorted.back()) << round;
    EXPECT_EQ(p.weighted_q1, weighted(0.25)) << round;
    EXPECT_EQ(p.weighted_median, weighted(0.5)) << round;
    EXPECT_EQ(p.weighted_q3, weighted(0.75)) << round;
  }
}

}  // namespace
}  // namespace sbv
