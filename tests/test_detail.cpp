// Detail textures (shade/detail.h): the one definition in float and in
// double, its wrapping and looping, and the two renderers agreeing on a
// detailed particle where they should, and disagreeing where they should.
#include "gltf_builder.h"
#include "png.h"
#include <sbv/scene/gltf_load.h>
#include <sbv/shade/detail.h>
#include <sbv/shade/shade.h>
#include <sbv/splat/splat.h>
#include "test_util.h"
#include <sbv/trace/reference.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace sbv {
namespace {

using nlohmann::json;
using scenes::Builder;

// A texture of `frames` frames of n x n random texels.
DetailTexture random_texture(int n, int frames, double fps, uint32_t seed) {
  DetailTexture t;
  t.width = t.height = n;
  t.frames = frames;
  t.fps = fps;
  std::mt19937 rng(seed);
  t.texels.resize(size_t(n) * size_t(n) * size_t(frames));
  for (float& v : t.texels) v = float(rng() % 256) / 255.0f;
  return t;
}

TEST(Detail, FloatIsDoubleToFloatPrecision) {
  const DetailTexture t = random_texture(16, 5, 3.0, 1);
  ParticleDetail pd;
  pd.scale = 0.3;
  std::mt19937 rng(2);
  auto uni = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    const double u = uni(-3, 3), v = uni(-3, 3), st = uni(0, 2), time = uni(0, 10), bx = uni(-1, 1), by = uni(-1, 1);
    const double d = detail_value<double>(t, pd, u, v, st, {bx, by}, time);
    const float f = detail_value<float>(t, pd, float(u), float(v), float(st), {float(bx), float(by)}, float(time));
    ASSERT_GE(d, 0.0);
    ASSERT_LE(d, 1.0);
    worst = std::max(worst, std::abs(double(f) - d));
  }
  // Coordinates up to 3 tiles of 16 texels and 35 frames: float's
  // rounding of them (about 6e-6 texel) times the largest texel step.
  EXPECT_LT(worst, 1e-4);
  EXPECT_GT(worst, 0.0);
}

TEST(Detail, TilesInSpaceLoopsInTimeAndHitsTexelCentres) {
  const DetailTexture t = random_texture(8, 4, 2.0, 3);
  ParticleDetail pd;
  pd.scale = 1.0;
  const BillboardPoint<double> b{0.2, -0.3};
  const double v0 = detail_value<double>(t, pd, 0.1, 0.2, 0.3, b, 0.4);
  EXPECT_NEAR(detail_value<double>(t, pd, 1.1, 0.2, 0.3, b, 0.4), v0, 1e-12);   // one tile right
  EXPECT_NEAR(detail_value<double>(t, pd, 0.1, -1.8, 0.3, b, 0.4), v0, 1e-12);  // two tiles up
  EXPECT_NEAR(detail_value<double>(t, pd, 0.1, 0.2, 0.3, b, 0.4 + 4.0 / 2.0), v0, 1e-12);  // frames / fps later
  // At a texel centre of a whole frame the value is that texel: u = offset
  // + (0.5 + 0.5 b.x), so b = 0 and offset (x + 0.5) / 8 - 0.5.
  for (int x = 0; x < 8; ++x)
    for (int y = 0; y < 8; ++y) {
      const double u = (x + 0.5) / 8 - 0.5, v = (y + 0.5) / 8 - 0.5;
      ASSERT_NEAR(detail_value<double>(t, pd, u, v, 0.0, {0.0, 0.0}, 1.5), double(t.at(3, x, y)), 1e-12) << x << "," << y;
    }
}

// Hostile coordinates: infinite or NaN time, huge offsets. The value stays
// in [0, 1] (1/2 where the coordinates are not finite), never NaN.
TEST(Detail, HostileCoordinatesGiveAFiniteValue) {
  const DetailTexture t = random_texture(8, 3, 1e4, 4);
  ParticleDetail pd;
  const float big = std::numeric_limits<float>::max(), nan = std::nanf("");
  for (float time : {0.0f, 1e30f, big, std::numeric_limits<float>::infinity(), nan})
    for (float off : {0.0f, 1e6f, -1e6f})
      for (float bx : {0.0f, 1e20f, nan}) {
        const float f = detail_value<float>(t, pd, off, off, 0.0f, {bx, 0.0f}, time);
        const double d = detail_value<double>(t, pd, off, off, 0.0, {double(bx), 0.0}, double(time));
        ASSERT_TRUE(f >= 0.0f && f <= 1.0f) << time << " " << off << " " << bx << ": " << f;
        ASSERT_TRUE(d >= 0.0 && d <= 1.0) << time << " " << off << " " << bx << ": " << d;
      }
}

// One particle of `kind` with a detail texture (random 32 x 32, 4 frames,
// data URI) before a camera on +Z.
std::string detailed_scene(const std::string& kind, double offset_u, double t1) {
  Builder b(scenes::new_doc());
  std::mt19937 rng(5);
  std::vector<uint8_t> grey(32 * 4 * 32);
  for (uint8_t& v : grey) v = uint8_t(rng() % 256);
  b.doc["images"] = {{{"uri", "data:image/png;base64," + scenes::base64(scenes::png_grey8(128, 32, grey))}}};
  Builder::Particles ps{{vec3(0.0)}, {1.0}, {1.5}, {kind == "fire" ? 0.0 : 0.5}, {}, {vec3(offset_u, 0.4, 0.25)}, {}};
  if (kind == "fire") ps.temperature = {1300.0};
  json d = {{"image", 0}, {"frames", 4}, {"fps", 2.0}, {"scale", 0.5}, {"amplitude", 0.8}};
  if (t1 != 0) d["T1"] = t1;
  b.add_node({{"name", "p"}, {"mesh", b.add_particles("p", kind, 0.0, ps, d)}});
  b.add_node({{"name", "camera"}, {"camera", b.add_camera("cam", 0.6, 1.0, 0.1, 0.0)}, {"translation", {0.0, 0.0, 5.0}}});
  return b.finish();
}

// The largest |difference| of channel `c` between the method (spherical-
// exact, exact coverage: the exact interval on every pixel ray) and the
// reference over pixels whose ray passes within 0.8 r of the centre.
double interior_difference(const Scene& a, const Scene& b, const char* c, bool tables, double t) {  // tables: the black-body table
  const int n = 48;
  SplatOptions so;
  so.method = splat_method("spherical-exact");
  so.exact_coverage = true;
  so.blackbody_table = tables;
  const ChannelImage img = render_splat(a, 0, t, n, n, so, nullptr);
  const ChannelImage ref = render_reference(b, 0, t, n, n, ReferenceOptions{}, nullptr);
  const View view = make_view(a, 0, t, n, n);
  const int ci = img.channel(c), cr = ref.channel(c);
  double worst = 0;
  size_t interior = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const vec3 v = camera_ray_direction(view, x + 0.5, y + 0.5);
      const vec3 p(0.0, 0.0, -5.0);
      if (glm::length(p - glm::dot(p, v) * v) > 0.8) continue;
      ++interior;
      worst = std::max(worst, std::abs(double(img.at(x, y, ci)) - double(ref.at(x, y, cr))));
    }
  EXPECT_GT(interior, 200u);
  return worst;
}

// The perturbation agrees between the renderer (float) and the reference
// (double) to float precision at interior pixels; a particle whose texture
// is read elsewhere (another offset) is the negative control.
TEST(Detail, RendererAndReferenceAgreeOnTheSamePerturbation) {
  const Scene smoke = load_gltf(test::write_temp("detail_smoke.gltf", detailed_scene("smoke", 0.1, 0)));
  const Scene moved = load_gltf(test::write_temp("detail_moved.gltf", detailed_scene("smoke", 0.35, 0)));
  ASSERT_EQ(smoke.details.size(), 1u);
  ASSERT_EQ(smoke.details[0].frames, 4);
  ASSERT_EQ(smoke.details[0].width, 32);
  for (double t : {0.0, 0.7}) {
    EXPECT_LT(interior_difference(smoke, smoke, "A", true, t), 2e-5) << t;
    EXPECT_LT(interior_difference(smoke, smoke, "tau", true, t), 1e-4) << t;
    EXPECT_GT(interior_difference(smoke, moved, "A", true, t), 0.05) << "another part of the texture must show";
  }
}

// Fire: T = T0 + T1 detail. Its colour exact (no black-body table) agrees
// with the reference to float precision; from the table it does not quite
// (the black-body table stage has something to measure); T1 = 0 is the
// negative control.
TEST(Detail, FireTemperatureFollowsTheDetail) {
  const Scene fire = load_gltf(test::write_temp("detail_fire.gltf", detailed_scene("fire", 0.1, 600.0)));
  const Scene flat = load_gltf(test::write_temp("detail_flat.gltf", detailed_scene("fire", 0.1, 0.0)));
  const double exact = interior_difference(fire, fire, "R", false, 0.3);
  const double table = interior_difference(fire, fire, "R", true, 0.3);
  EXPECT_LT(exact, 1e-4);
  EXPECT_GT(table, exact);
  EXPECT_LT(table, 1e-2);
  EXPECT_GT(interior_difference(fire, flat, "R", false, 0.3), 0.02);
}

// The black-body table against blackbody_rgb between its entries: linear
// interpolation of a colour that grows like exp(-c2 / (lambda T)) errs by
// about (c2 dT / (lambda T^2))^2 / 8 of it, 0.4 % at 1100 K in 10 K steps,
// more when colder; the budget's tables stage measures what that does.
TEST(Detail, BlackBodyTableIsCloseToPlanck) {
  const BlackBodyTable& t = blackbody_table();
  auto worst_over = [&](double lo, double hi) {
    double worst = 0;
    for (double k = lo; k <= hi; k += 3.7) {
      const vec3 e = blackbody_rgb(k);
      const vec3f l = t.lookup(float(k));
      // Relative to the brightest component: the dim ones of a red flame
      // (blue near 0, clamped below about 2000 K) have no scale of their own.
      const double top = std::max({e.x, e.y, e.z});
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(double(l[c]) - e[c]) / top);
    }
    return worst;
  };
  EXPECT_LT(worst_over(1100, 2000), 4e-3);  // the explosion's range
  EXPECT_GT(worst_over(800, 1100), 4e-3);   // colder: the table's error grows
  EXPECT_EQ(t.lookup(0.0f), vec3f(0.0f));
}

}  // namespace
}  // namespace sbv
