// The splatting renderer: rasterizer rules, per-method formulas by hand,
// the distance map against the exact reference, the two artifacts, and
// determinism.
#include "gltf_builder.h"
#include <sbv/metrics/metrics.h>
#include <sbv/scene/animation.h>
#include <sbv/scene/gltf_load.h>
#include <sbv/shade/volume.h>
#include <sbv/splat/raster.h>
#include <sbv/splat/splat.h>
#include "test_util.h"
#include <sbv/trace/reference.h>
#include <sbv/util/radix_sort.h>

#include <tbb/global_control.h>

#include <cstring>
#include <map>
#include <random>

namespace sbv {
namespace {

using scenes::Builder;

Scene load_bundled(const std::string& name) { return load_gltf(test::source_path("scenes/" + name + "/" + name + ".gltf")); }

float ch(const ChannelImage& img, int x, int y, const char* name) {
  const int c = img.channel(name);
  EXPECT_GE(c, 0) << name;
  return img.at(x, y, c);
}

SplatOptions with(SplatMethod m) {
  SplatOptions o;
  o.method = m;
  return o;
}

TEST(Raster, JitteredGridCoversEveryPixelExactlyOnce) {
  const int W = 97, H = 61, N = 23;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  // Grid vertices beyond the image so the mesh covers it; interior vertices
  // jittered, some snapped onto pixel centres to exercise the tie rule.
  std::vector<vec2> v((N + 1) * (N + 1));
  for (int j = 0; j <= N; ++j)
    for (int i = 0; i <= N; ++i) {
      vec2 p(-2.0 + (W + 4.0) * i / N, -2.0 + (H + 4.0) * j / N);
      if (i > 0 && i < N && j > 0 && j < N) p += vec2(u(rng), u(rng)) * 3.0;
      if ((i + j) % 5 == 0) p = glm::floor(p) + 0.5;
      v[size_t(j * (N + 1) + i)] = p;
    }
  std::vector<int> count(size_t(W) * H, 0);
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) {
      const vec2 a = v[size_t(j * (N + 1) + i)], b = v[size_t(j * (N + 1) + i + 1)];
      const vec2 c = v[size_t((j + 1) * (N + 1) + i)], d = v[size_t((j + 1) * (N + 1) + i + 1)];
      auto plot = [&](const Fragment& f) { ++count[size_t(f.y) * W + size_t(f.x)]; };
      raster_triangle(a, b, d, W, 0, H, plot);
      raster_triangle(a, d, c, W, 0, H, plot);  // opposite winding on purpose
    }
  for (int k = 0; k < W * H; ++k) ASSERT_EQ(count[size_t(k)], 1) << "pixel " << k % W << "," << k / W;
}

// A camera-facing quad drawn as spans covers exactly the pixels of its two
// triangles: random rectangles, many with edges on pixel centres (x.5) or
// corners, some off the image, each compared pixel by pixel.
TEST(Raster, SnappedBoxIsTheQuadsTwoTriangles) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-6.0, 22.0);
  std::uniform_int_distribution<int> half(-12, 44);
  const int W = 16, H = 12;
  int nonempty = 0;
  for (int iter = 0; iter < 4000; ++iter) {
    auto coord = [&]() { return iter % 2 ? u(rng) : 0.5 * half(rng); };
    double xa = coord(), xb = coord(), ya = coord(), yb = coord();
    // Quad order of place_quad: (x0,y1) (x1,y1) (x1,y0) (x0,y0) in raster
    // coordinates, both windings.
    if (iter % 3 == 0) std::swap(xa, xb);
    const vec2 q[4] = {{xa, yb}, {xb, yb}, {xb, ya}, {xa, ya}};
    PixelBox box;
    ASSERT_TRUE(snapped_box(q, W, H, &box));
    std::vector<int> tri(W * H, 0);
    raster_triangle(q[0], q[1], q[2], W, 0, H, [&](const Fragment& f) { ++tri[size_t(f.y * W + f.x)]; });
    raster_triangle(q[0], q[2], q[3], W, 0, H, [&](const Fragment& f) { ++tri[size_t(f.y * W + f.x)]; });
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const int in_box = x >= box.x0 && x < box.x1 && y >= box.y0 && y < box.y1;
        ASSERT_EQ(tri[size_t(y * W + x)], in_box) << "rect " << xa << "," << ya << " - " << xb << "," << yb << " pixel " << x << "," << y;
        nonempty += in_box;
      }
  }
  EXPECT_GT(nonempty, 10000);  // the boxes were not all empty
  // Not a rectangle: refused.
  const vec2 skew[4] = {{1, 1}, {5, 1.2}, {5, 5}, {1, 5}};
  PixelBox box;
  EXPECT_FALSE(snapped_box(skew, W, H, &box));
}

TEST(Raster, BandsPartitionTheRows) {
  std::vector<int> whole(64 * 64, 0), banded(64 * 64, 0);
  const vec2 a(3.3, 1.7), b(60.2, 20.9), c(10.1, 63.4);
  raster_triangle(a, b, c, 64, 0, 64, [&](const Fragment& f) { ++whole[size_t(f.y * 64 + f.x)]; });
  for (int y0 = 0; y0 < 64; y0 += 16)
    raster_triangle(a, b, c, 64, y0, y0 + 16, [&](const Fragment& f) { ++banded[size_t(f.y * 64 + f.x)]; });
  EXPECT_EQ(whole, banded);
  EXPECT_GT(std::count(whole.begin(), whole.end(), 1), 1000);
}

TEST(Raster, NearClipCutIsDirectionIndependent) {
  ClipVertex a, b;
  a.p = vec3(0.3, -0.2, -0.05);
  b.p = vec3(-1.7, 0.9, -3.1);
  // As a degenerate polygon a -> b -> a: both edges are cut, by a -> b
  // and by b -> a, and the two cut points must agree bit for bit.
  ClipVertex ab[2] = {a, b}, out[3];
  ASSERT_EQ(clip_near(ab, 2, 0.1, out), 3);  // a is in front of the near plane
  EXPECT_EQ(out[1].p, b.p);
  EXPECT_EQ(out[0].p, out[2].p);
  EXPECT_EQ(out[0].p.z, -0.1);
}

TEST(Splat, HalfRounding) {
  EXPECT_EQ(round_to_half(1.0f), 1.0f);
  EXPECT_EQ(round_to_half(1.0f / 3.0f), 0.333251953125f);
  EXPECT_EQ(round_to_half(2049.0f), 2048.0f);  // tie: to even
  EXPECT_EQ(round_to_half(2051.0f), 2052.0f);
  EXPECT_EQ(round_to_half(65504.0f), 65504.0f);
  EXPECT_TRUE(std::isinf(round_to_half(70000.0f)));
  EXPECT_EQ(round_to_half(1e-8f), 0.0f);
}

TEST(Splat, ParticleTargetSizeRoundsUp) {
  EXPECT_EQ(particle_target_size(101, 51, 2).width, 51);
  EXPECT_EQ(particle_target_size(101, 51, 2).height, 26);
  EXPECT_EQ(particle_target_size(512, 512, 8).width, 64);
  EXPECT_EQ(particle_target_size(512, 512, 8).height, 64);
  EXPECT_EQ(particle_target_size(101, 51, 8).width, 13);
  EXPECT_EQ(particle_target_size(101, 51, 8).height, 7);
  SplatOptions o;
  o.particle_scale = 2;
  SplatStats st;
  const ChannelImage img = render_splat(load_bundled("single-sphere"), 0, 0.0, 101, 51, o, &st);
  EXPECT_EQ(st.target_width, 51);
  EXPECT_EQ(st.target_height, 26);
  EXPECT_EQ(img.width, 101);
  o.particle_scale = 3;
  EXPECT_THROW(render_splat(load_bundled("single-sphere"), 0, 0.0, 16, 16, o, nullptr), Error);
}

// The per-method optical depth at pixel (i, j) of the single-sphere scene
// (r = 1, tau = 1, centre at distance 5, yfov 0.5, near 0.1, no surface),
// evaluated by hand in double along the unit pixel ray v. One row per
// method of the table (a test checks that none is missing).
constexpr double kR = 1.0;
const vec3 kP(0, 0, -5);
double centre_plane_chord(const vec3& v, double scale) {  // Q where the ray meets the plane z = -5
  const vec3 Q = v * (5.0 / -v.z);
  const double d = glm::length(Q - kP);
  if (d >= kR) return 0;
  return scale * (1 - d / kR) * 2 * std::sqrt(kR * kR - d * d);
}
struct ByHand {
  const char* method;
  double (*tau)(const vec3& v);
};
const ByHand kByHand[] = {
    {"planar", [](const vec3& v) { return centre_plane_chord(v, 1.0); }},
    {"soft", [](const vec3& v) { return centre_plane_chord(v, 1.0); }},  // no surface: the fade is 1
    {"spherical", [](const vec3& v) { return centre_plane_chord(v, 1.0); }},
    {"spherical-article", [](const vec3& v) {  // Q on the far quad z = -6, d from xy
       const vec3 Q = v * (6.0 / -v.z);
       const double d = std::hypot(Q.x, Q.y);
       if (d >= kR) return 0.0;
       const double Ql = glm::length(Q), w = std::sqrt(kR * kR - d * d);
       return (1 - d / kR) * ((Ql + w) - std::max(0.1 * Ql / -Q.z, Ql - w));
     }},
    {"spherical-exact", [](const vec3& v) {
       const double tc = glm::dot(kP, v), d = glm::length(kP - tc * v);
       if (d >= kR) return 0.0;
       return (1 - d / kR) * 2 * std::sqrt(kR * kR - d * d);
     }},
    // No surface and w - r - near = 3.9 > r: no fade; 2^-x opacity is
    // e^-(x ln 2), so the depth it reports is ln 2 times the article's.
    {"unreal", [](const vec3& v) { return centre_plane_chord(v, std::log(2.0)); }},
    {"depth-fade", [](const vec3& v) { return centre_plane_chord(v, 1.0); }},  // no surface: the fade is 1
};
const ByHand* by_hand_of(SplatMethod m) {
  for (const ByHand& b : kByHand)
    if (m->name == std::string(b.method)) return &b;
  return nullptr;
}
double by_hand(SplatMethod m, int i, int j, int n) {
  const double th = std::tan(0.25);
  return by_hand_of(m)->tau(glm::normalize(vec3((2.0 * (i + 0.5) / n - 1.0) * th, (1.0 - 2.0 * (j + 0.5) / n) * th, -1.0)));
}

TEST(Splat, SingleSphereTauOfEachMethodByHand) {
  const Scene s = load_bundled("single-sphere");
  const int n = 64;
  for (SplatMethod m : test::all_methods()) {
    ASSERT_TRUE(by_hand_of(m)) << m->name << ": every method of the table needs its formula by hand here";
    const ChannelImage img = render_splat(s, 0, 0.0, n, n, with(m), nullptr);
    int nonzero = 0;
    for (auto [i, j] : {std::pair{32, 32}, {40, 30}, {20, 45}, {44, 44}, {44, 20}, {5, 5}, {33, 52}}) {
      const double expect = by_hand(m, i, j, n);
      EXPECT_NEAR(ch(img, i, j, "tau"), expect, 1e-5 * std::max(1.0, expect)) << to_string(m) << " at " << i << "," << j;
      EXPECT_NEAR(ch(img, i, j, "transmittance"), std::exp(-expect), 1e-5) << to_string(m);
      nonzero += expect > 0;
    }
    EXPECT_GE(nonzero, 5) << to_string(m);
  }
}

// Sphere (r 1, tau 1) on the axis at view depth w from a camera at z = 5,
// optionally with a wall at z = wall_z.
Scene sphere_at_depth(double w, double wall_z = std::nan("")) {
  Builder b(scenes::new_doc());
  Builder::Particles ps{{vec3(0.0, 0.0, 5.0 - w)}, {1.0}, {1.0}, {0.5}, {}, {}, {}};
  b.add_node({{"name", "sphere"}, {"mesh", b.add_particles("s", "smoke", 0.0, ps)}});
  if (!std::isnan(wall_z)) {
    const int mat = b.add_material("wall", vec3(0.5));
    b.add_node({{"name", "wall"}, {"mesh", b.add_quad("wall", vec3(0, 0, wall_z), vec3(10, 0, 0), vec3(0, 10, 0), mat)}});
  }
  b.add_node({{"name", "cam"}, {"translation", {0.0, 0.0, 5.0}}, {"camera", b.add_camera("cam", 0.5, 1.0, 0.1, 0.0)}});
  static int k = 0;
  return load_gltf(test::write_temp("depth" + std::to_string(k++) + ".gltf", b.finish()));
}

// The sphere at the origin (view depth 5) with a wall at z = wall_z.
Scene wall_scene(double wall_z) { return sphere_at_depth(5.0, wall_z); }

TEST(Splat, ArticleVariantGoesNegativeWhereTheSurfaceIsInFront) {
  // The wall at z = 0.5 cuts the sphere: on the centre pixel Ds = 4.5, the
  // far quad puts |Q| at 6, so F = 5 > Ds: Delta s = 4.5 - 5 = -0.5.
  const Scene s = wall_scene(0.5);
  const ChannelImage art = render_splat(s, 0, 0.0, 33, 33, with(splat_method("spherical-article")), nullptr);
  EXPECT_NEAR(ch(art, 16, 16, "tau"), -0.5, 1e-5);
  EXPECT_GT(ch(art, 16, 16, "transmittance"), 1.0f);  // alpha < 0: kept, not hidden
  const ChannelImage fixed = render_splat(s, 0, 0.0, 33, 33, with(splat_method("spherical")), nullptr);
  EXPECT_NEAR(ch(fixed, 16, 16, "tau"), 0.5, 1e-5);  // [4, 4.5]
}

TEST(Splat, UnrealFadesOverOneRadiusBeforeTheNearPlane) {
  // Centre pixel of an odd image: d = 0, h = r = 1, Delta s = 2,
  // alpha = 1 - 2^-2 = 0.75 times saturate((w - r - near) / r).
  for (double w : {5.0, 1.6, 1.35, 1.05}) {
    const ChannelImage img = render_splat(sphere_at_depth(w), 0, 0.0, 33, 33, with(splat_method("unreal")), nullptr);
    EXPECT_NEAR(ch(img, 16, 16, "A"), 0.75 * std::clamp(w - 1.0 - 0.1, 0.0, 1.0), 1e-6) << "w " << w;
  }
  // A wall at view depth 4.5 cuts the view-depth interval [4, 6] to 0.5.
  const ChannelImage cut = render_splat(sphere_at_depth(5.0, 0.5), 0, 0.0, 33, 33, with(splat_method("unreal")), nullptr);
  EXPECT_NEAR(ch(cut, 16, 16, "A"), 1.0 - std::exp2(-0.5), 1e-6);
}

TEST(Splat, DepthFadeFadesOnViewDepthSoftOnRayDistance) {
  // Wall 0.5 behind the centre (view depth 5.5), fade 2: depth-fade scales
  // planar's alpha by smoothstep(0.25) = 0.15625 on every pixel; soft by
  // (Ds - |Q|) / 2 = 0.25 sec, which grows off-axis.
  const Scene s = sphere_at_depth(5.0, -0.5);
  auto render = [&](const char* m) {
    SplatOptions o = with(splat_method(m));
    o.soft_fade = 2.0;
    return render_splat(s, 0, 0.0, 33, 33, o, nullptr);
  };
  const ChannelImage planar = render("planar"), fade = render("depth-fade"), soft = render("soft");
  const double th = std::tan(0.25);
  for (auto [i, j] : {std::pair{16, 16}, {20, 16}, {16, 11}, {12, 20}}) {
    const double sx = (2.0 * (i + 0.5) / 33 - 1.0) * th, sy = (1.0 - 2.0 * (j + 0.5) / 33) * th;
    const double sec = std::sqrt(1 + sx * sx + sy * sy);
    ASSERT_GT(ch(planar, i, j, "A"), 0.1f);
    EXPECT_NEAR(ch(fade, i, j, "A") / ch(planar, i, j, "A"), 0.15625, 1e-5) << i << "," << j;
    EXPECT_NEAR(ch(soft, i, j, "A") / ch(planar, i, j, "A"), 0.25 * sec, 1e-5) << i << "," << j;
  }
}

TEST(Splat, SkipsWhatTheSceneDoesNotNeed) {
  SplatStats st;
  render_splat(load_bundled("single-sphere"), 0, 0.0, 32, 32, SplatOptions{}, &st);
  EXPECT_FALSE(st.opaque_pass);
  EXPECT_EQ(st.particles_drawn, 1u);
  // Wall at z = 1.5 hides the whole sphere (its nearest point is at 4 > 3.5).
  render_splat(wall_scene(1.5), 0, 0.0, 32, 32, SplatOptions{}, &st);
  EXPECT_TRUE(st.opaque_pass);
  EXPECT_EQ(st.culled_behind, 1u);
  EXPECT_EQ(st.fragments, 0u);
}

// The distance map against the reference on every model: test_exact.cpp.

TEST(Splat, ClosedMeshIsWatertight) {
  // Every pixel whose reference ray and all its neighbours' hit the Duck
  // (a closed model) is covered by the rasterizer: no see-through cracks.
  const Scene s = load_gltf(test::source_path("scenes/real/Duck/glTF/Duck.gltf"));
  const int W = 300, H = 200;
  const ChannelImage ref = render_reference(s, 0, 0.0, W, H, ReferenceOptions{}, nullptr);
  const ChannelImage ras = render_splat(s, 0, 0.0, W, H, SplatOptions{}, nullptr);
  size_t inside = 0;
  for (int y = 1; y + 1 < H; ++y)
    for (int x = 1; x + 1 < W; ++x) {
      bool all = true;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) all &= std::isfinite(ch(ref, x + dx, y + dy, "distance"));
      if (!all) continue;
      ++inside;
      ASSERT_TRUE(std::isfinite(ch(ras, x, y, "distance"))) << "crack at " << x << "," << y;
    }
  EXPECT_GT(inside, 2000u);
}

// Pixels whose pixel-centre ray has a particle chord cut by the opaque
// surface: where the clipping artifact lives.
std::vector<char> surface_cuts_a_chord(const Scene& s, const ChannelImage& ref) {
  const View v = make_view(s, 0, 0.0, ref.width, ref.height);
  const auto ps = view_particles(s, scene_pose(s, 0.0), v, nullptr);
  std::vector<char> mask(size_t(ref.width) * size_t(ref.height), 0);
  for (int y = 0; y < ref.height; ++y)
    for (int x = 0; x < ref.width; ++x) {
      const double D = ch(ref, x, y, "distance");
      const vec3 d = camera_ray_direction(v, x + 0.5, y + 0.5);
      for (const auto& p : ps) {
        SphereChord c;
        if ((c = ray_sphere_chord(p.p, p.r, d)).hit && c.tc - c.w < D && D < c.tc + c.w) mask[size_t(y) * size_t(ref.width) + size_t(x)] = 1;
      }
    }
  return mask;
}

// The method's render with coverage made exact (quad-edge coverage error
// is scored on its own), as the validator scores artifacts on.
ChannelImage coverage_exact(const Scene& s, SplatMethod m, double t, int n) {
  SplatOptions o = with(m);
  o.exact_coverage = true;
  return render_splat(s, 0, t, n, n, o, nullptr);
}

TEST(Splat, GroundClipSeamInPlanarNotInSpherical) {
  const Scene s = load_bundled("ground-clip");
  const int n = 160;
  const ChannelImage ref = render_reference(s, 0, 0.0, n, n, ReferenceOptions{}, nullptr);
  const std::vector<char> mask = surface_cuts_a_chord(s, ref);
  ASSERT_GT(std::count(mask.begin(), mask.end(), 1), 500);
  // The library's mask from the exact pairs is this independent loop's.
  Plane<char> lib = surface_cut_mask(exact_pairs(s, make_view(s, 0, 0.0, n, n), 0.0, channel_plane(ref, "distance")), channel_plane(ref, "distance"));
  ASSERT_EQ(lib.data, mask);
  std::map<std::string, double> score;
  for (SplatMethod m : test::all_methods()) score[m->name] = clipping_score(coverage_exact(s, m, 0.0, n), ref, lib).score;
  for (SplatMethod m : test::all_methods()) RecordProperty(to_string(m), std::to_string(score[m->name]));
  const double planar = score["planar"], spherical = score["spherical"];
  // Measured (coverage-exact renders, 160x160): planar 0.79, soft 0.31,
  // spherical 0.018, the residual being the interval-centre approximation's
  // slope near a particle's rim (it halves with the resolution; a seam does not).
  EXPECT_GT(planar, 0.3) << "planar billboards must show the clipping seam";
  EXPECT_LT(spherical, 0.08) << "planar " << planar;
  EXPECT_LT(score["spherical-exact"], 0.03);
  EXPECT_GT(planar, 10 * spherical);
  // The engine methods: unreal's interval is clipped by scene depth, so no
  // seam; depth-fade only fades it (0.46 measured, its smoothstep is steeper
  // than soft's ramp).
  EXPECT_LT(score["unreal"], 0.08);
  EXPECT_GT(score["depth-fade"], 0.3);
}

// A copy of `s` whose particles are only particle `index` of system 0.
Scene only_particle(const Scene& s, int index) {
  Scene one = s;
  ParticleSystem& ps = one.particles[0];
  auto keep = [&](auto& v) {
    if (!v.empty()) v = {v[size_t(index)]};
  };
  keep(ps.positions);
  keep(ps.radius);
  keep(ps.density);
  keep(ps.albedo);
  keep(ps.temperature);
  return one;
}

TEST(Splat, FlythroughNearPlaneCrossingPopsWithPlanarNotSpherical) {
  const Scene s = load_bundled("flythrough");
  // Find a particle whose centre crosses the near plane between two frames
  // 0.02 s apart, close to the view axis.
  const double dt = 0.02;
  int particle = -1;
  double t0 = 0;
  for (int k = 0; k < 300 && particle < 0; ++k) {
    const double t = k * dt;
    const View a = make_view(s, 0, t, 8, 8), b = make_view(s, 0, t + dt, 8, 8);
    const auto pa = view_particles(s, scene_pose(s, t), a, nullptr);
    for (const auto& p : pa) {
      const vec3 q = transform_point(b.camera_from_world * world_from_nodes(s, t + dt)[s.particles[0].node], s.particles[0].positions[size_t(p.index)]);
      if (-p.p.z > a.znear && -q.z <= b.znear && std::hypot(p.p.x, p.p.y) < 0.5 * p.r) {
        particle = p.index;
        t0 = t;
        break;
      }
    }
  }
  ASSERT_GE(particle, 0) << "the camera path crosses no particle centre";
  const Scene one = only_particle(s, particle);
  const int n = 64;
  const ChannelImage r0 = render_reference(one, 0, t0, n, n, ReferenceOptions{}, nullptr);
  const ChannelImage r1 = render_reference(one, 0, t0 + dt, n, n, ReferenceOptions{}, nullptr);
  std::map<std::string, double> pop;
  for (SplatMethod m : test::all_methods())
    pop[m->name] = popping_score(coverage_exact(one, m, t0, n), coverage_exact(one, m, t0 + dt, n), r0, r1).score;
  for (SplatMethod m : test::all_methods()) RecordProperty(to_string(m), std::to_string(pop[m->name]));
  EXPECT_GT(pop["planar"], 0.2) << "particle " << particle << " at t " << t0;
  EXPECT_LT(pop["spherical"], 0.05) << "planar " << pop["planar"];
  EXPECT_LT(pop["spherical-exact"], 0.02);
  EXPECT_GT(pop["planar"], 5 * pop["spherical"]);
  // unreal fades to 0 over one radius before the near plane: nothing to pop;
  // depth-fade pops as planar does.
  EXPECT_LT(pop["unreal"], 0.05);
  EXPECT_GT(pop["depth-fade"], 0.2);
}

// --target-storage half stores what a GPU's RGBA16F target stores: every
// texel a float16 value (at a full-resolution target the output's
// transmittance, and its radiance where no surface lies behind, are the
// texels). Control: the
// float target holds values float16 cannot.
TEST(Splat, Float16TargetHoldsFloat16Values) {
  const Scene scene = load_bundled("flythrough");
  for (const char* storage : {"half", "float"}) {
    SplatSettings s;
    s.target_storage = storage;
    const ChannelImage img = render_splat(scene, 0, 1.5, 96, 96, splat_options(s), nullptr);
    const int T = img.channel("transmittance"), R = img.channel("R"), H = img.channel("hits"), D = img.channel("distance");
    size_t covered = 0, not_half = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) {
        if (img.at(x, y, H) == 0.0f) continue;
        ++covered;
        if (round_to_half(img.at(x, y, T)) != img.at(x, y, T)) ++not_half;
        if (std::isinf(img.at(x, y, D)) && round_to_half(img.at(x, y, R)) != img.at(x, y, R)) ++not_half;
      }
    EXPECT_GT(covered, 1000u) << storage;
    if (std::string(storage) == "half") EXPECT_EQ(not_half, 0u);
    else EXPECT_GT(not_half, covered / 2);
  }
}

// The back-to-front order by radix sort is the comparison sort's: distance
// decreasing, ties by index increasing. Random doubles with many ties, both
// zeros, negatives, subnormals and infinities, several sizes; and keys that
// differ only in their lowest or highest digit (the skipped passes).
TEST(Splat, RadixOrderIsTheComparisonSortsOrder) {
  std::mt19937_64 rng(5);
  const double specials[] = {0.0, -0.0, 1e-310, -1e-310, inf, -inf, 1.0, std::nextafter(1.0, 2.0), -2.5, 1e300};
  for (size_t n : {0, 1, 2, 3, 100, 2047, 2048, 2049, 10000}) {
    for (int kind = 0; kind < 3; ++kind) {
      std::vector<double> d(n);
      for (size_t i = 0; i < n; ++i) {
        const uint64_t r = rng();
        if (kind == 0) d[i] = specials[r % 10] * double(1 + (r >> 8) % 3);
        else if (kind == 1) d[i] = 1.0 + double(r % 4096) * 0x1p-52;  // only the low digits differ
        else d[i] = std::ldexp(1.0, int(r % 64) - 32);                 // only the exponent differs
      }
      std::vector<RadixItem> a(n), tmp;
      for (size_t i = 0; i < n; ++i) a[i] = RadixItem{~radix_key(d[i]), uint32_t(i)};
      radix_sort(a, tmp);
      std::vector<uint32_t> want(n);
      for (size_t i = 0; i < n; ++i) want[i] = uint32_t(i);
      std::sort(want.begin(), want.end(), [&](uint32_t x, uint32_t y) { return d[x] != d[y] ? d[x] > d[y] : x < y; });
      ASSERT_EQ(a.size(), n);
      for (size_t i = 0; i < n; ++i) ASSERT_EQ(a[i].index, want[i]) << "n " << n << " kind " << kind << " at " << i;
    }
  }
}

TEST(Splat, BitIdenticalWithOneAndTwoThreads) {
  const Scene s = load_bundled("duck-smoke");
  for (SplatMethod m : test::all_methods()) {
    SplatOptions o = with(m);
    o.particle_scale = 2;
    EXPECT_TRUE(test::same_bits_on_1_and_2_threads([&] { return render_splat(s, 0, 0.0, 150, 100, o, nullptr); })) << to_string(m);
  }
}

// The same on every model in scenes/ (meshes or none), for a method of
// each quad placement (far, centre, silhouette) and target rows (157, 79,
// 20) that are not a multiple of the renderer's bands (16) or tiles (8):
// each stage done in bands of rows in parallel (rays, phase planes, the
// target's clear, distance map and tile maxima, the particle pass,
// composition) gives the one-thread bits.
TEST(Splat, EveryModelBitIdenticalWithOneAndTwoThreads) {
  int models = 0;
  for (const std::string& path : test::every_model()) {
    const Scene scene = load_gltf(path);
    const int cam = test::perspective_camera(scene);
    if (cam < 0) continue;
    ++models;
    for (const char* name : {"spherical", "planar", "spherical-exact"})
      for (const int scale : {1, 2, 8}) {
        SplatOptions o = with(splat_method(name));
        o.particle_scale = scale;
        EXPECT_TRUE(test::same_bits_on_1_and_2_threads([&] { return render_splat(scene, cam, 0.0, 83, 157, o, nullptr); }))
            << path << " " << name << " scale " << scale;
      }
  }
  EXPECT_GT(models, 5);
}

// A renderer kept across frames (its targets reused, stale contents from
// the last frame, sizes and methods changing) gives the one-shot image,
// bit for bit, and the same fragment log.
TEST(Splat, RendererKeptAcrossFramesMatchesOneShot) {
  const Scene s = load_bundled("flythrough");
  SplatRenderer r;
  const struct {
    int w, h, scale;
    double t;
  } frames[] = {{64, 48, 1, 0.0}, {64, 48, 1, 1.5}, {40, 30, 2, 1.5}, {80, 60, 1, 3.0}, {64, 48, 4, 0.5}};
  for (SplatMethod m : test::all_methods())
    for (const auto& f : frames) {
      SplatOptions o = with(m);
      o.particle_scale = f.scale;
      std::vector<SplatFragment> log_kept, log_fresh;
      const ChannelImage& kept = r.render(s, 0, f.t, f.w, f.h, o, nullptr, &log_kept);
      const ChannelImage fresh = render_splat(s, 0, f.t, f.w, f.h, o, nullptr, &log_fresh);
      ASSERT_EQ(kept.names, fresh.names);
      ASSERT_EQ(kept.data.size(), fresh.data.size());
      EXPECT_EQ(std::memcmp(kept.data.data(), fresh.data.data(), kept.data.size() * sizeof(float)), 0) << to_string(m) << " t " << f.t;
      EXPECT_EQ(log_kept.size(), log_fresh.size());
    }
  // One renderer through every model in scenes/ (meshes or none, any
  // particle count, two sizes): each frame starts from the last model's
  // targets and must still give the one-shot image.
  int models = 0;
  for (const std::string& path : test::every_model()) {
    const Scene scene = load_gltf(path);
    const int cam = test::perspective_camera(scene);
    if (cam < 0) continue;
    ++models;
    for (const char* name : {"spherical", "planar"})
      for (const int w : {40, 56}) {
        SplatOptions o = with(splat_method(name));
        o.particle_scale = w == 40 ? 1 : 2;
        const ChannelImage& kept = r.render(scene, cam, 0.0, w, 32, o, nullptr);
        const ChannelImage fresh = render_splat(scene, cam, 0.0, w, 32, o, nullptr);
        ASSERT_EQ(kept.data.size(), fresh.data.size());
        EXPECT_EQ(std::memcmp(kept.data.data(), fresh.data.data(), kept.data.size() * sizeof(float)), 0) << path << " " << name << " " << w;
      }
  }
  EXPECT_GT(models, 5);
  // Without meshes the empty opaque planes are kept between frames, unless
  // an exact distance map overwrote them in between.
  Scene bare = s;
  bare.instances.clear();
  std::vector<float> wall(64 * 48, 6.0f);
  for (int k = 0; k < 6; ++k) {
    SplatOptions o;
    if (k % 3 == 1) o.distance_map = &wall;
    const ChannelImage& kept = r.render(bare, 0, 1.5, 64, 48, o, nullptr);
    const ChannelImage fresh = render_splat(bare, 0, 1.5, 64, 48, o, nullptr);
    ASSERT_EQ(kept.data.size(), fresh.data.size());
    EXPECT_EQ(std::memcmp(kept.data.data(), fresh.data.data(), kept.data.size() * sizeof(float)), 0) << "frame " << k;
  }
}

TEST(Splat, StorageOptionsChangeTheResultOnlyByTheirPrecision) {
  const Scene s = load_bundled("duck-smoke");
  const ChannelImage base = render_splat(s, 0, 0.0, 96, 64, SplatOptions{}, nullptr);
  SplatOptions half;
  half.distance_half = true;
  const ChannelImage h = render_splat(s, 0, 0.0, 96, 64, half, nullptr);
  SplatOptions eight;
  eight.target_8bit = true;
  const ChannelImage e = render_splat(s, 0, 0.0, 96, 64, eight, nullptr);
  double dmax = 0, tmax = 0;
  bool dchanged = false;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 96; ++x) {
      const float d = ch(base, x, y, "distance");
      if (std::isfinite(d)) {
        dmax = std::max(dmax, double(std::abs(ch(h, x, y, "distance") - d) / d));
        dchanged |= ch(h, x, y, "distance") != d;
      }
      tmax = std::max(tmax, double(std::abs(ch(e, x, y, "transmittance") - ch(base, x, y, "transmittance"))));
    }
  EXPECT_TRUE(dchanged);
  EXPECT_LE(dmax, 1.0 / 2048);  // half: 11 significant bits
  EXPECT_GT(tmax, 0.0);
  EXPECT_LE(tmax, 0.05);  // 8 bits per blend, a few blends deep
}

}  // namespace
}  // namespace sbv

namespace sbv {
namespace {

// Two smoke systems of different albedo: `apart` puts one wholly behind
// the other, else their particles alternate in depth.
Scene two_systems(bool apart) {
  Builder b(scenes::new_doc());
  for (int s = 0; s < 2; ++s) {
    Builder::Particles ps;
    for (int i = 0; i < 4; ++i) {
      const double z = apart ? (s == 0 ? -3.0 : 1.0) + 0.5 * i : -3.0 + 1.0 * i + 0.5 * s;
      ps.p.push_back(vec3(0.3 * (i - 1.5), 0.2 * s, z));
      ps.r.push_back(0.9);
      ps.tau.push_back(1.2);
      ps.albedo.push_back(s == 0 ? 0.95 : 0.05);
    }
    b.add_node({{"name", "s" + std::to_string(s)}, {"mesh", b.add_particles("s" + std::to_string(s), "smoke", 0.0, ps)}});
  }
  b.add_node({{"name", "camera"}, {"camera", b.add_camera("cam", 0.7, 1.0, 0.1, 0.0)}, {"translation", {0.0, 0.0, 9.0}}});
  b.add_sun(vec3(0.3, -1.0, -0.5), 2.0);
  return load_gltf(test::write_temp(apart ? "layers_apart.gltf" : "layers_mixed.gltf", b.finish()));
}

double max_channel_difference(const ChannelImage& a, const ChannelImage& b, const char* name) {
  const int ca = a.channel(name), cb = b.channel(name);
  double worst = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) worst = std::max(worst, std::abs(double(a.at(x, y, ca)) - double(b.at(x, y, cb))));
  return worst;
}

// Separate layers (the article's composition): one system is one layer,
// the same bits as the joint target; systems apart in depth composite as
// the joint sort does, to float rounding; interleaved ones do not (the
// radiance, that is: transmittance is a product, in any order).
TEST(Splat, SeparateLayersCompositeBackToFront) {
  SplatOptions joint, separate;
  separate.separate_layers = true;
  const Scene one = load_bundled("flythrough");
  EXPECT_EQ(render_splat(one, 0, 1.5, 48, 48, joint, nullptr).data, render_splat(one, 0, 1.5, 48, 48, separate, nullptr).data);
  const Scene apart = two_systems(true), mixed = two_systems(false);
  const ChannelImage aj = render_splat(apart, 0, 0.0, 64, 64, joint, nullptr), as = render_splat(apart, 0, 0.0, 64, 64, separate, nullptr);
  EXPECT_LT(max_channel_difference(aj, as, "R"), 1e-6);
  EXPECT_LT(max_channel_difference(aj, as, "A"), 1e-6);
  const ChannelImage mj = render_splat(mixed, 0, 0.0, 64, 64, joint, nullptr), ms = render_splat(mixed, 0, 0.0, 64, 64, separate, nullptr);
  EXPECT_LT(max_channel_difference(mj, ms, "A"), 1e-6);
  EXPECT_GT(max_channel_difference(mj, ms, "R"), 0.02) << "interleaved systems composited as layers must differ";
  // The fragment log holds every layer's fragments.
  std::vector<SplatFragment> lj, ls;
  render_splat(mixed, 0, 0.0, 64, 64, joint, nullptr, &lj);
  render_splat(mixed, 0, 0.0, 64, 64, separate, nullptr, &ls);
  EXPECT_EQ(lj.size(), ls.size());
  EXPECT_GT(ls.size(), 1000u);
}

// The log by spans (the bands' own logs, validate's) holds the fragments of
// the log in one vector, in its order, for every method, joint and
// separate layers, on every bundled particle scene and two interleaved
// systems; renders without a log in between (other sizes, as the budget's)
// leave it as it was.
TEST(Splat, LogBySpansIsTheLog) {
  const Scene scenes[] = {two_systems(false),          load_bundled("flythrough"), load_bundled("explosion"),
                          load_bundled("duck-smoke"), load_bundled("ground-clip"), load_bundled("single-sphere")};
  auto same = [](const SplatFragment& a, const SplatFragment& b) {
    return a.x == b.x && a.y == b.y && a.system == b.system && a.index == b.index && std::memcmp(&a.ds, &b.ds, sizeof a.ds) == 0 &&
           std::memcmp(&a.alpha, &b.alpha, sizeof a.alpha) == 0;
  };
  SplatRenderer r;
  for (const Scene& scene : scenes)
    for (SplatMethod m : test::all_methods())
      for (const bool layers : {false, true}) {
        SplatOptions o = with(m);
        o.separate_layers = layers;
        std::vector<SplatFragment> flat;
        std::vector<FragmentSpan> spans;
        render_splat(scene, 0, 1.5, 64, 64, o, nullptr, &flat);
        r.render(scene, 0, 1.5, 64, 64, o, nullptr, spans);
        r.render(scene, 0, 1.5, 24, 16, o, nullptr);
        size_t k = 0, mismatched = 0;
        for (const FragmentSpan& sp : spans)
          for (size_t i = 0; i < sp.size; ++i, ++k) mismatched += k >= flat.size() || !same(sp.data[i], flat[k]);
        EXPECT_EQ(k, flat.size()) << to_string(m) << (layers ? " separate" : " joint");
        EXPECT_EQ(mismatched, 0u) << to_string(m) << (layers ? " separate" : " joint");
        EXPECT_GT(flat.size(), 100u);
        EXPECT_EQ(spans.size() > 1, !layers) << "bands' own logs joint, one copied log for layers";
      }
}

}  // namespace
}  // namespace sbv
