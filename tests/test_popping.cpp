// Popping measured exactly (docs/design.md, "Popping, measured exactly"):
// the exact reprojection against closed forms, and the warped temporal
// FLIP's floor and power with popping events located and explained. Each
// test has a negative control that must fail.
#include "gltf_builder.h"
#include "test_util.h"

#include <sbv/app/validation.h>
#include <sbv/metrics/flip.h>
#include <sbv/metrics/pop_events.h>
#include <sbv/metrics/reproject.h>
#include <sbv/scene/camera.h>
#include <sbv/scene/gltf_load.h>
#include <sbv/splat/splat.h>
#include <sbv/trace/reference.h>

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

namespace sbv {
namespace {

using scenes::Builder;

// A camera at (cx(t), 0, 6) looking down -Z (yfov 0.5, near 0.1), keyed
// linearly from x0 at t = 0 to x1 at t = 1.
void add_camera(Builder& b, double x0, double x1) {
  const int cam = b.add_node({{"name", "cam"}, {"translation", {x0, 0.0, 6.0}}, {"camera", b.add_camera("cam", 0.5, 1.0, 0.1, 0.0)}});
  if (x1 != x0) b.add_channel("move", cam, "translation", {0.0f, 1.0f}, {float(x0), 0, 6, float(x1), 0, 6});
}

// One particle (r 1) in a node of its own at (x, 0, z0), keyed to z1 at t = 1.
int add_particle(Builder& b, const std::string& name, double x, double z0, double z1, double albedo, double tau) {
  Builder::Particles ps{{vec3(0.0)}, {1.0}, {tau}, {albedo}, {}, {}, {}};
  const int node = b.add_node({{"name", name}, {"translation", {x, 0.0, z0}}, {"mesh", b.add_particles(name, "smoke", 0.0, ps)}});
  if (z1 != z0) b.add_channel("move", node, "translation", {0.0f, 1.0f}, {float(x), 0, float(z0), float(x), 0, float(z1)});
  return node;
}

Scene load(Builder& b, const std::string& name) {
  b.add_sun(vec3(0.3, -1.0, -0.5), 3.0);
  return load_gltf(test::write_temp(name + ".gltf", b.finish()));
}

// Dark particle A at x = -0.3 moving in depth from a0 to a1, bright B at
// x = +0.3, z = b0; the camera from cx0 to cx1.
Scene two_particles(const std::string& name, double a0, double a1, double b0, double cx0 = 0, double cx1 = 0) {
  Builder b(scenes::new_doc());
  add_particle(b, "A", -0.3, a0, a1, 0.05, 3.0);
  add_particle(b, "B", 0.3, b0, b0, 0.95, 3.0);
  add_camera(b, cx0, cx1);
  return load(b, name);
}

std::vector<ExactPair> pairs_of(const Scene& s, double t, int n, Plane<float>* distance = nullptr) {
  ReferenceOptions ro;
  ro.blend = false;
  const ChannelImage ref = render_reference(s, 0, t, n, n, ro, nullptr);
  const Plane<float> d = channel_plane(ref, "distance");
  if (distance) *distance = d;
  return exact_pairs(s, make_view(s, 0, t, n, n), t, d);
}

// Pixels per scene unit at view depth `depth` (n x n, yfov 0.5).
double pixels_per_unit(int n, double depth) { return 0.5 * n / (std::tan(0.25) * depth); }

TEST(Reproject, SurfacePointsMoveAsTheCameraDoesAndHiddenOnesAreMasked) {
  // A wall at z = 0 behind an occluder at z = 3 (x in [-0.2, 0.2]); the
  // camera moves 0.5 in x. A wall point at raster x was at x + 0.5 ppu(6)
  // then; the occluder's points at x + 0.5 ppu(3).
  Builder b(scenes::new_doc());
  const int wall = b.add_material("wall", vec3(0.5));
  b.add_node({{"name", "wall"}, {"mesh", b.add_quad("wall", vec3(0, 0, 0), vec3(20, 0, 0), vec3(0, 20, 0), wall)}});
  b.add_node({{"name", "post"}, {"mesh", b.add_quad("post", vec3(0, 0, 3), vec3(0.2, 0, 0), vec3(0, 20, 0), wall)}});
  add_camera(b, 0.5, 0.0);  // then (t = 1) at x = 0, now (t = 0) at x = 0.5
  const Scene s = load(b, "reproject_wall");
  const int n = 64;
  const Reprojection r = reproject(s, 0, 0.0, 1.0, n, n, {});
  const View v_now = make_view(s, 0, 0.0, n, n);
  size_t wall_checked = 0, post_checked = 0, masked = 0, masked_expected = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const size_t i = size_t(y) * n + size_t(x);
      // Where the pixel's ray meets the post's plane (z = 3) and the wall.
      const vec3 d = mat3(v_now.world_from_camera) * camera_ray_direction(v_now, x + 0.5, y + 0.5);
      const double post_x = 0.5 + d.x * (3.0 / -d.z), wall_x = 0.5 + d.x * (6.0 / -d.z);
      const bool on_post = std::abs(post_x) < 0.2;
      // A wall point is hidden then where the eye at x = 0 sees the post in front of it.
      const bool hidden_then = !on_post && std::abs(wall_x * 0.5) < 0.2;
      const bool leaves = !on_post && x + 0.5 + 0.5 * pixels_per_unit(n, 6.0) > n;
      masked_expected += hidden_then || leaves;
      if (!r.valid[i]) {
        ++masked;
        continue;
      }
      const double shift = on_post ? 0.5 * pixels_per_unit(n, 3.0) : 0.5 * pixels_per_unit(n, 6.0);
      EXPECT_NEAR(r.from[i].x, x + 0.5 + shift, 2e-3) << x << "," << y << (on_post ? " post" : " wall");
      EXPECT_NEAR(r.from[i].y, y + 0.5, 2e-3);
      (on_post ? post_checked : wall_checked) += 1;
      // Negative control: the other depth's shift is off by pixels.
      const double other = on_post ? 0.5 * pixels_per_unit(n, 6.0) : 0.5 * pixels_per_unit(n, 3.0);
      EXPECT_GT(std::abs(r.from[i].x - (x + 0.5 + other)), 1.0);
    }
  EXPECT_GT(post_checked, 200u);
  EXPECT_GT(wall_checked, 1000u);
  // Hidden-then pixels are masked, up to the ones whose ray grazes the
  // post's edge; pixels leaving the view are masked too.
  EXPECT_GE(masked, masked_expected);
  EXPECT_LE(masked, masked_expected + 3 * n);
  EXPECT_GT(masked_expected, size_t(2 * n));
}

TEST(Reproject, ParticlePointsMoveWithTheirParticle) {
  // A particle moved 0.4 in x by its node between t = 0 and t = 1, static
  // camera: the pixels crossing it move by 0.4 ppu(6) back, the background
  // not at all.
  Builder b(scenes::new_doc());
  Builder::Particles ps{{vec3(0.0)}, {1.0}, {3.0}, {0.5}, {}, {}, {}};
  const int node = b.add_node({{"name", "p"}, {"translation", {0.4, 0.0, 0.0}}, {"mesh", b.add_particles("p", "smoke", 0.0, ps)}});
  b.add_channel("move", node, "translation", {0.0f, 1.0f}, {0.4f, 0, 0, 0, 0, 0});
  add_camera(b, 0, 0);
  const Scene s = load(b, "reproject_particle");
  const int n = 64;
  const std::vector<ExactPair> pairs = pairs_of(s, 0.0, n);
  const Reprojection r = reproject(s, 0, 0.0, 1.0, n, n, pairs);
  // The centre pixel's ray crosses the particle: all its weight moves.
  const int cx = int(0.5 * n + 0.4 * pixels_per_unit(n, 6.0)), cy = n / 2;
  const size_t c = size_t(cy) * n + size_t(cx);
  ASSERT_TRUE(r.valid[c]);
  // The chord's midpoint is at depth ~6, not exactly: within 2 % of the shift.
  const double shift = 0.4 * pixels_per_unit(n, 6.0);
  EXPECT_NEAR(r.from[c].x, cx + 0.5 - shift, 0.02 * shift);
  // The corner shows the background: it stays.
  EXPECT_NEAR(r.from[0].x, 0.5, 1e-4);
  EXPECT_NEAR(r.from[0].y, 0.5, 1e-4);
  // Negative control: the centre pixel did move (a reprojection treating
  // particles as static would fail the line above).
  EXPECT_GT(std::abs(r.from[c].x - (cx + 0.5)), 0.9 * shift);
}

// The warped temporal FLIP of spherical-exact (float, exact per
// particle) on `s` at `times`, with its events.
nlohmann::json measure(const Scene& s, const std::vector<double>& times, int n = 64) {
  ValidateOptions vo;
  vo.width = vo.height = n;
  vo.times = times;
  vo.methods = {splat_method("spherical-exact")};
  vo.metrics = {"flip", "popping"};
  return run_validation(s, vo).results["results"]["spherical-exact"];
}
const std::vector<double> kSixFrames = {0.0, 0.2, 0.4, 0.6, 0.8, 1.0};

double warped(const nlohmann::json& m, const char* gap = "n1") { return m["flip"]["temporal_warped"][gap].get<double>(); }

TEST(Popping, StaticSceneAndSmoothCameraStayAtTheFloorASortSwapRisesAndIsLocated) {
  // Static: the same frames; the camera moving 1 unit across particles
  // whose order holds (A in front); A moving through B (the swap, between
  // t = 0.4 and 0.6); A moving the same distance without passing B.
  const nlohmann::json still = measure(two_particles("pop_still", 0.2, 0.2, 0.0), {0.0, 0.5, 1.0});
  const nlohmann::json camera = measure(two_particles("pop_camera", 0.6, 0.6, -0.6, -0.5, 0.5), kSixFrames);
  const nlohmann::json swap = measure(two_particles("pop_swap", 0.2, -0.2, 0.0), kSixFrames);
  const nlohmann::json no_swap = measure(two_particles("pop_no_swap", 0.8, 0.4, 0.0), kSixFrames);
  // Still frames are 0 to rounding; moving ones keep what bilinear
  // resampling of the warp leaves (measured 1.3e-4 to 3.7e-4 here).
  EXPECT_LE(warped(still), 1e-4);
  const double floor = 1e-3;
  EXPECT_LE(warped(camera), floor);
  EXPECT_LE(warped(no_swap), floor);
  EXPECT_FALSE(camera["popping"].contains("events") && !camera["popping"]["events"].empty()) << camera["popping"].dump();
  EXPECT_TRUE(no_swap["popping"]["events"].empty()) << no_swap["popping"].dump();
  // The swap's pair alone is at least 10x the floor (measured 0.15; the
  // mean over five pairs, four of them at the floor, at least 2x).
  double swap_pair = 0;
  for (const auto& f : swap["frames"])
    if (f["time"].get<double>() == 0.6) swap_pair = f["flip"]["temporal_warped"]["n1"].get<double>();
  EXPECT_GE(swap_pair, 10 * floor);
  EXPECT_GE(warped(swap), 2 * floor);
  // Located: one event, frames 0.4 -> 0.6, inside the lens where the two
  // discs overlap, the pair A (0) and B (1), a sort swap.
  ASSERT_EQ(swap["popping"]["events"].size(), 1u) << swap["popping"].dump(1);
  const nlohmann::json& e = swap["popping"]["events"][0];
  EXPECT_EQ(e["previous_time"].get<double>(), 0.4);
  EXPECT_EQ(e["time"].get<double>(), 0.6);
  EXPECT_EQ(e["cause"], "sort swap");
  EXPECT_EQ(e["pair"], nlohmann::json::array({0, 1}));
  EXPECT_GE(e["pixels"].get<int>(), 64);
  // The lens spans x in [-0.7, 0.7] at depth ~6: raster 32 +- 0.7 ppu.
  const double half = 0.7 * pixels_per_unit(64, 6.0) + 2;
  EXPECT_GE(e["box"][0].get<int>(), int(32 - half));
  EXPECT_LE(e["box"][2].get<int>(), int(32 + half) + 1);
}

TEST(Popping, WithoutTheExactWarpTheSmoothCameraLeavesTheFloor) {
  // Negative control of the floor above: the same camera move measured
  // with every pixel held still (no warp) reads the motion as change.
  const Scene s = two_particles("pop_camera_unwarped", 0.6, 0.6, -0.6, -0.5, 0.5);
  const int n = 64;
  ReferenceOptions ro;
  const double ppd = pixels_per_degree(FlipViewing{});
  auto radiance = [&](double t, bool reference) {
    SplatOptions o;
    o.method = splat_method("spherical-exact");
    return rgb_plane(reference ? render_reference(s, 0, t, n, n, ro, nullptr) : render_splat(s, 0, t, n, n, o, nullptr));
  };
  const Reprojection exact = reproject(s, 0, 0.6, 0.4, n, n, pairs_of(s, 0.6, n));
  Reprojection still = exact;
  for (size_t i = 0; i < still.from.size(); ++i) still.from[i] = vec2f(float(i % n) + 0.5f, float(i / n) + 0.5f);
  auto excess = [&](const Reprojection& r) {
    const Plane<vec3f> m_now = radiance(0.6, false), r_now = radiance(0.6, true);
    Plane<float> fm = ldr_flip(flip_side(warp(radiance(0.4, false), r, m_now), ppd), flip_side(m_now, ppd));
    const Plane<float> fr = ldr_flip(flip_side(warp(radiance(0.4, true), r, r_now), ppd), flip_side(r_now, ppd));
    for (size_t i = 0; i < fm.data.size(); ++i) fm.data[i] = std::max(0.0f, fm.data[i] - fr.data[i]);
    return masked_mean(fm, r);
  };
  // Measured: 1.6e-4 warped, 2.4e-3 held still.
  const double warped = excess(exact), unwarped = excess(still);
  EXPECT_LE(warped, 1e-3);
  EXPECT_GE(unwarped, 10 * warped);
}

TEST(Popping, EventCausesFollowTheScene) {
  // A particle whose front crosses the near plane between two frames: the
  // camera flies into it. Its event is a near-plane crossing, not a swap.
  Builder b(scenes::new_doc());
  add_particle(b, "A", 0.0, 0.0, 0.0, 0.9, 3.0);
  const int cam = b.add_node({{"name", "cam"}, {"translation", {0.0, 0.0, 1.3}}, {"camera", b.add_camera("cam", 0.5, 1.0, 0.1, 0.0)}});
  b.add_channel("move", cam, "translation", {0.0f, 1.0f}, {0, 0, 1.3f, 0, 0, 0.9f});
  const Scene s = load(b, "pop_near");
  const int n = 48;
  Plane<float> distance;
  const std::vector<ExactPair> pairs = pairs_of(s, 1.0, n, &distance);
  Plane<float> excess(n, n, 0.0f);
  for (int y = 10; y < 30; ++y)
    for (int x = 10; x < 30; ++x) excess(x, y) = 0.5f;
  const std::vector<PopEvent> ev = popping_events(s, 0, 0.0, 1.0, excess, pairs, distance, {});
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].cause, "near-plane crossing");
  EXPECT_EQ(ev[0].x0, 10);
  EXPECT_EQ(ev[0].x1, 30);
  EXPECT_EQ(ev[0].pixels, 400u);
  // Negative control: the same region with the camera holding still
  // outside the particle, and a method at a quarter of the resolution:
  // target upsampling.
  PopEventOptions o;
  o.particle_scale = 4;
  Plane<float> distance0;
  const std::vector<ExactPair> pairs0 = pairs_of(s, 0.0, n, &distance0);
  const std::vector<PopEvent> still = popping_events(s, 0, 0.0, 0.0, excess, pairs0, distance0, o);
  ASSERT_EQ(still.size(), 1u);
  EXPECT_EQ(still[0].cause, "target upsampling");
  // The same where the method's quads cover otherwise than the silhouettes
  // at one pixel of the region: quad coverage, which comes first.
  Plane<char> differs(n, n, 0);
  differs(20, 20) = 1;
  o.coverage_differs = &differs;
  const std::vector<PopEvent> edge = popping_events(s, 0, 0.0, 0.0, excess, pairs0, distance0, o);
  ASSERT_EQ(edge.size(), 1u);
  EXPECT_EQ(edge[0].cause, "quad coverage");
  // And a region smaller than the least an event has is none.
  Plane<float> small(n, n, 0.0f);
  small(5, 5) = small(6, 5) = 1.0f;
  EXPECT_TRUE(popping_events(s, 0, 0.0, 1.0, small, pairs, distance, {}).empty());
}

}  // namespace
}  // namespace sbv

namespace sbv {
namespace {

// StopThePop's setup in sbv's terms (docs/popping.md): a camera path
// through a cloud of overlapping particles of mixed albedo, every method
// blending them in one global order by centre distance (3DGS's), the
// reference integrating each ray through them at once (a per-ray order,
// what StopThePop's sorted renderer approaches). `spread` scales the
// positions: 3 leaves no two particles overlapping (the control).
Scene stopthepop_scene(double spread) {
  Builder b(scenes::new_doc());
  scenes::Rng rng{0x5709ull};
  Builder::Particles ps;
  for (int i = 0; i < 48; ++i) {
    ps.p.push_back(spread * vec3(rng.range(-1.6, 1.6), rng.range(-0.8, 0.8), rng.range(-1.6, 1.6)));
    ps.r.push_back(rng.range(0.45, 0.7));
    ps.tau.push_back(2.0);
    ps.albedo.push_back(rng.range(0.05, 0.95));
  }
  b.add_node({{"name", "cloud"}, {"mesh", b.add_particles("cloud", "smoke", 0.0, ps)}});
  const int cam = b.add_node({{"name", "cam"}, {"translation", {-1.5, 0.2, 5.5 * spread}}, {"camera", b.add_camera("cam", 0.8, 1.0, 0.05, 0.0)}});
  b.add_channel("fly", cam, "translation", {0.0f, 1.0f}, {-1.5f, 0.2f, float(5.5 * spread), 1.5f, 0.2f, float(2.5 * spread)});
  return load(b, spread == 1 ? "stopthepop" : "stopthepop_apart");
}

nlohmann::json measure_stopthepop(double spread) {
  ValidateOptions vo;
  vo.width = vo.height = 96;
  for (int k = 0; k <= 24; ++k) vo.times.push_back(k / 24.0);
  vo.methods = {splat_method("planar"), splat_method("spherical"), splat_method("spherical-exact")};
  vo.metrics = {"flip", "popping"};
  return run_validation(stopthepop_scene(spread), vo).results["results"];
}

// docs/popping.md's table: (method, scene) -> its cells after the two names.
std::map<std::pair<std::string, std::string>, std::vector<double>> docs_table() {
  std::ifstream in(test::source_path("docs/popping.md"));
  std::map<std::pair<std::string, std::string>, std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("| ", 0) != 0 || line.find("|---") != std::string::npos || line.find("| method") == 0) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(1));
    std::string c;
    while (std::getline(ss, c, '|')) cells.push_back(c.substr(c.find_first_not_of(' '), c.find_last_not_of(' ') - c.find_first_not_of(' ') + 1));
    std::vector<double> v;
    for (size_t k = 2; k < cells.size(); ++k) v.push_back(std::stod(cells[k]));
    rows[{cells[0], cells[1]}] = v;
  }
  return rows;
}

TEST(Popping, StopThePopSetupIsMeasuredBothWays) {
  const nlohmann::json cloud = measure_stopthepop(1.0), apart = measure_stopthepop(3.0);
  auto row = [](const nlohmann::json& m) {
    double swaps = 0;
    for (const auto& e : m["popping"]["events"]) swaps += e["cause"] == "sort swap";
    return std::vector<double>{m["flip"]["temporal_warped"]["n1"], m["flip"]["temporal_warped"]["n7"], m["flip"]["temporal_warped_min"]["n7"],
                               m["flip"]["temporal"]["n7"], m["popping"]["events_total"], swaps};
  };
  // spherical's far-quad discs miss the silhouettes near the eye: most of
  // its events are that edge sliding (measured 58 of 72); spherical-exact,
  // whose quads are the silhouettes, has none (the control).
  auto count = [](const nlohmann::json& m, const char* cause) {
    int k = 0;
    for (const auto& e : m["popping"]["events"]) k += e["cause"] == cause;
    return k;
  };
  EXPECT_GE(2 * count(cloud["spherical"], "quad coverage"), int(cloud["spherical"]["popping"]["events"].size()));
  EXPECT_EQ(count(cloud["spherical-exact"], "quad coverage"), 0);
  // The docs' table is this run's, within 5 %.
  const auto table = docs_table();
  ASSERT_EQ(table.size(), 4u);
  for (const auto& [key, cells] : table) {
    const nlohmann::json& m = (key.second == "cloud" ? cloud : apart)[key.first];
    const std::vector<double> got = row(m);
    ASSERT_EQ(cells.size(), got.size()) << key.first;
    for (size_t k = 0; k < got.size(); ++k)
      EXPECT_NEAR(cells[k], got[k], 0.05 * std::abs(got[k])) << "docs/popping.md: " << key.first << " " << key.second << " column " << k + 3;
  }
  // Overlap is what pops: spherical-exact (exact per particle, only its
  // blend order differs from the reference) scores 10x more on the cloud
  // than apart, every one of its events a sort swap naming its pair; every
  // method has sort swaps there.
  EXPECT_GE(row(cloud["spherical-exact"])[1], 10 * row(apart["spherical-exact"])[1]);
  ASSERT_FALSE(cloud["spherical-exact"]["popping"]["events"].empty());
  for (const auto& e : cloud["spherical-exact"]["popping"]["events"]) {
    EXPECT_EQ(e["cause"], "sort swap");
    EXPECT_EQ(e["pair"].size(), 2u);
  }
  for (const char* m : {"planar", "spherical", "spherical-exact"}) EXPECT_GE(row(cloud[m])[5], 1) << m;
  // StopThePop's minimum has no floor of its own: spherical-exact apart
  // scores 10x more by it than beyond the reference.
  EXPECT_GE(row(apart["spherical-exact"])[2], 10 * row(apart["spherical-exact"])[1]);
}

}  // namespace
}  // namespace sbv
