// The exact reference on Embree: known answers, a brute-force cross-check,
// EXR round trip and determinism.
#include "gltf_builder.h"
#include <sbv/io/image_io.h>
#include <sbv/scene/animation.h>
#include <sbv/scene/gltf_load.h>
#include "test_util.h"
#include <sbv/trace/embree_scene.h>
#include <sbv/trace/reference.h>
#include <sbv/trace/sphere_bins.h>

#include <tbb/global_control.h>

#include <cstring>
#include <random>
#include <set>

namespace sbv {
namespace {

using scenes::Builder;
constexpr double kFloat = 2e-6;  // float32 channel, relative

Scene load_bundled(const std::string& name) { return load_gltf(test::source_path("scenes/" + name + "/" + name + ".gltf")); }

float channel(const ChannelImage& img, int x, int y, const char* name) {
  const int c = img.channel(name);
  EXPECT_GE(c, 0) << name;
  return img.at(x, y, c);
}

// A sphere (r, tau = 1) at the origin, the camera at z = cam_z (znear),
// optionally a wall quad at z = wall_z facing the camera.
Scene sphere_scene(double r, double cam_z, double znear, double wall_z = std::nan("")) {
  Builder b(scenes::new_doc());
  Builder::Particles ps{{vec3(0.0)}, {r}, {1.0}, {0.5}, {}, {}, {}};
  b.add_node({{"name", "sphere"}, {"mesh", b.add_particles("s", "smoke", 0.0, ps)}});
  if (!std::isnan(wall_z)) {
    const int mat = b.add_material("wall", vec3(0.5));
    b.add_node({{"name", "wall"}, {"mesh", b.add_quad("wall", vec3(0, 0, wall_z), vec3(10, 0, 0), vec3(0, 10, 0), mat)}});
  }
  b.add_node({{"name", "cam"}, {"translation", {0.0, 0.0, cam_z}}, {"camera", b.add_camera("cam", 0.5, 1.0, znear, 0.0)}});
  static int n = 0;
  return load_gltf(test::write_temp("sphere" + std::to_string(n++) + ".gltf", b.finish()));
}

ReferenceOptions constant_density() {
  ReferenceOptions o;
  o.density = density_model("constant");
  return o;
}

TEST(Reference, SingleSphereTauEqualsTheClosedFormChord) {
  const Scene s = load_bundled("single-sphere");
  const int n = 48;
  ReferenceStats st;
  const ChannelImage img = render_reference(s, 0, 0.0, n, n, constant_density(), &st);
  const double L = 5.0, th = std::tan(0.25);
  int inside = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double x = (2.0 * (i + 0.5) / n - 1.0) * th, y = (1.0 - 2.0 * (j + 0.5) / n) * th;
      const double sin2 = (x * x + y * y) / (x * x + y * y + 1.0);
      const double d2 = L * L * sin2;
      const double ds = d2 < 1.0 ? 2.0 * std::sqrt(1.0 - d2) : 0.0;
      EXPECT_NEAR(channel(img, i, j, "tau"), ds, kFloat * 2.0) << i << "," << j;
      EXPECT_EQ(channel(img, i, j, "hits"), ds > 0 ? 1.0f : 0.0f) << i << "," << j;
      EXPECT_NEAR(channel(img, i, j, "transmittance"), std::exp(-ds), kFloat);
      EXPECT_TRUE(std::isinf(channel(img, i, j, "distance")));
      inside += ds > 0;
    }
  EXPECT_GT(inside, 300);
  EXPECT_FALSE(st.triangle_bvh);  // no meshes: no triangle BVH
  EXPECT_GT(st.skipped_rays, 0u);  // pixels outside the sphere's projection do no query
  EXPECT_EQ(st.skipped_rays + st.particle_rays, st.rays);
}

TEST(Reference, ArticleDensityChannel) {
  const Scene s = load_bundled("single-sphere");
  ReferenceOptions o;  // article
  const ChannelImage img = render_reference(s, 0, 0.0, 33, 33, o, nullptr);
  // Centre pixel: the ray through the centre, d = 0: tau (1 - 0) 2r = 2.
  EXPECT_NEAR(channel(img, 16, 16, "tau"), 2.0, kFloat * 2);
}

TEST(Reference, PlaneCuttingTheSphere) {
  const Scene s = sphere_scene(1.0, 5.0, 0.1, 0.3);
  const ChannelImage img = render_reference(s, 0, 0.0, 33, 33, constant_density(), nullptr);
  EXPECT_NEAR(channel(img, 16, 16, "distance"), 4.7, 4.7 * kFloat);
  EXPECT_NEAR(channel(img, 16, 16, "tau"), 0.7, kFloat * 5);  // [4, 4.7]
  // Off-centre rays: D = 4.7 / cos(theta) exactly.
  const View v = make_view(s, 0, 0.0, 33, 33);
  const vec3 d = camera_ray_direction(v, 3.5, 20.5);
  EXPECT_NEAR(channel(img, 3, 20, "distance"), 4.7 / -d.z, 4.7 * kFloat);
}

TEST(Reference, NearPlaneCuttingTheSphere) {
  const Scene s = sphere_scene(1.0, 1.5, 1.0);
  const ChannelImage img = render_reference(s, 0, 0.0, 33, 33, constant_density(), nullptr);
  EXPECT_NEAR(channel(img, 16, 16, "tau"), 1.5, kFloat * 2);  // chord [0.5, 2.5] from t_near = 1
}

TEST(Reference, CameraInsideTheSphere) {
  const Scene s = sphere_scene(2.0, 0.5, 0.1);
  ReferenceStats st;
  const ChannelImage img = render_reference(s, 0, 0.0, 33, 33, constant_density(), &st);
  EXPECT_NEAR(channel(img, 16, 16, "tau"), 2.4, kFloat * 3);  // [0.1, 2.5]
  EXPECT_EQ(st.skipped_rays, 0u);                             // it covers every pixel
  EXPECT_EQ(channel(img, 0, 0, "hits"), 1.0f);
}

TEST(Reference, TinySphereFarFromTheOriginOnTheDoublePath) {
  // Camera and sphere both about 1e5 from the world origin.
  Builder b(scenes::new_doc());
  const vec3 centre(1e5 + 0.123456789, 1e5 + 0.2, 1e5 - 1.3);
  Builder::Particles ps{{centre}, {0.01}, {1.0}, {0.5}, {}, {}, {}};
  b.add_node({{"name", "s"}, {"mesh", b.add_particles("s", "smoke", 0.0, ps)}});
  b.add_node({{"name", "cam"}, {"translation", {1e5, 1e5, 1e5}}, {"camera", b.add_camera("cam", 0.5, 1.0, 0.01, 0.0)}});
  const Scene s = load_gltf(test::write_temp("far.gltf", b.finish()));
  const View view = make_view(s, 0, 0.0, 64, 64);
  ParticleCull cull;
  const auto ps_view = view_particles(s, scene_pose(s, 0.0), view, &cull);
  ASSERT_EQ(ps_view.size(), 1u);
  // Positions are stored as float32 in the file: use the stored values.
  const vec3 stored = s.particles[0].positions[0];
  const long double px = (long double)stored.x - 1e5L, py = (long double)stored.y - 1e5L, pz = (long double)stored.z - 1e5L;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int tested = 0;
  for (int k = 0; k < 2000; ++k) {
    const vec3 target = vec3(double(px), double(py), double(pz)) + 0.01 * vec3(u(rng), u(rng), 0.0);
    const vec3 v = glm::normalize(target);
    SphereChord ch;
    const long double tc = px * v.x + py * v.y + pz * v.z;
    const long double lx = px - tc * v.x, ly = py - tc * v.y, lz = pz - tc * v.z;
    const long double d2 = lx * lx + ly * ly + lz * lz, r = ps_view[0].r;  // the stored float radius
    if (!(d2 < r * r * 0.99)) continue;
    ASSERT_TRUE((ch = ray_sphere_chord(ps_view[0].p, ps_view[0].r, v)).hit);
    const double exact = double(2 * std::sqrt(r * r - d2));
    EXPECT_NEAR(2 * ch.w, exact, 1e-9 * exact) << k;
    ++tested;
  }
  EXPECT_GT(tested, 500);
}

TEST(Reference, EmbreeReportsExactlyTheBruteForceSet) {
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<ViewParticle> ps(10000);
  for (auto& p : ps) {
    p.p = vec3(-10 + 20 * u(rng), -10 + 20 * u(rng), -5 - 40 * u(rng));
    p.r = 0.05 + 0.6 * u(rng) * u(rng);
    p.tau = 1.0;
  }
  EmbreeDevice dev;
  SphereBvh bvh(dev, ps);
  SphereBvh::Query q = bvh.query();
  size_t total = 0, false_candidates = 0;
  const int rays = 100000;
  for (int k = 0; k < rays; ++k) {
    const vec3 v = glm::normalize(vec3(-0.5 + u(rng), -0.5 + u(rng), -1.0));
    bvh.candidates(v, inf, &q);
    std::vector<unsigned> ids = q.ids;
    std::sort(ids.begin(), ids.end());
    ASSERT_EQ(std::adjacent_find(ids.begin(), ids.end()), ids.end()) << "duplicate candidate";
    std::vector<unsigned> embree_set, brute;
    for (unsigned id : ids) {
      SphereChord ch;
      if ((ch = ray_sphere_chord(ps[id].p, ps[id].r, v)).hit) embree_set.push_back(id);
      else ++false_candidates;
    }
    for (unsigned i = 0; i < ps.size(); ++i) {
      SphereChord ch;
      if ((ch = ray_sphere_chord(ps[i].p, ps[i].r, v)).hit) brute.push_back(i);
    }
    ASSERT_EQ(embree_set, brute) << "ray " << k;
    total += brute.size();
  }
  EXPECT_GT(total, size_t(rays));  // the test meets many spheres per ray
  EXPECT_LT(false_candidates, total / 100 + 10);  // inflation is slight
}

// Random spheres around a camera at the origin looking down -z: in front,
// beside and behind it, crossing the eye plane, holding the eye, tiny and
// large.
std::vector<ViewParticle> hostile_spheres(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<ViewParticle> ps(static_cast<size_t>(n));
  for (size_t i = 0; i < ps.size(); ++i) {
    ViewParticle& p = ps[i];
    const double kind = u(rng);
    if (kind < 0.05) {
      p.p = vec3(0.2 * u(rng) - 0.1, 0.2 * u(rng) - 0.1, 0.2 * u(rng) - 0.1);  // holds the eye
      p.r = 0.3 + u(rng);
    } else if (kind < 0.15) {
      p.p = vec3(8 * u(rng) - 4, 8 * u(rng) - 4, 2 * u(rng) - 1);  // crosses the eye plane or beside it
      p.r = 0.5 + 2 * u(rng);
    } else {
      p.p = vec3(16 * u(rng) - 8, 16 * u(rng) - 8, -0.5 - 20 * u(rng));
      p.r = (kind < 0.3 ? 1e-3 : 0.05) + 1.5 * u(rng) * u(rng);
    }
    p.distance = glm::length(p.p);
    p.tau = 1.0;
    p.index = int(i);
  }
  return ps;
}

View square_view(int width, int height) {
  View v;
  v.width = width;
  v.height = height;
  v.tan_half_y = std::tan(0.5);
  v.tan_half_x = v.tan_half_y * width / height;
  v.znear = 0.01;
  return v;
}

// Spheres that graze sample rays of a width x height view at spp samples:
// the ray's distance to the centre is r (1 + delta), delta from -1e-12 to
// 1e-12 and 0, so the exact test decides by its last bits.
std::vector<ViewParticle> grazing_spheres(std::mt19937_64& rng, const View& v, int spp, int n) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double deltas[] = {-1e-12, -1e-15, 0.0, 1e-15, 1e-12};
  std::vector<ViewParticle> ps;
  for (int i = 0; i < n; ++i) {
    const int x = int(u(rng) * v.width), y = int(u(rng) * v.height);
    const int sx = int(u(rng) * spp), sy = int(u(rng) * spp);
    const vec3 d = camera_ray_direction(v, x + (sx + 0.5) / spp, y + (sy + 0.5) / spp);
    const vec3 e = glm::normalize(glm::cross(d, glm::normalize(vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5))));
    ViewParticle p;
    p.r = 0.01 + 2 * u(rng) * u(rng);
    p.p = (1.0 + 30 * u(rng)) * d + p.r * (1.0 + deltas[i % 5]) * e;
    p.distance = glm::length(p.p);
    p.tau = 1.0;
    p.index = int(ps.size());
    if (-p.p.z - p.r > 0.0) ps.push_back(p);
  }
  return ps;
}

// Every particle that one of a pixel's rays (at `ray_spp` samples) meets
// is in the pixel's bins (made for `bins_spp`); the lists hold each
// particle once, nearest centre first. Returns the number of (pixel,
// particle) hits checked; *missed says whether one was not listed.
size_t check_bins(const View& v, const std::vector<ViewParticle>& ps, int bins_spp, int ray_spp, bool* missed) {
  SphereBins bins(v, ps, bins_spp);
  SphereBins::Cells cells;
  size_t hits = 0;
  *missed = false;
  for (int k = 0; k < bins.bands(); ++k) {
    bins.fill(k, &cells);
    for (int y = cells.y0; y < cells.y0 + cells.rows; ++y)
      for (int x = 0; x < v.width; ++x) {
        const SphereBins::Span c = cells.at(x, y);
        std::set<unsigned> listed(c.ids, c.ids + c.n);
        EXPECT_EQ(listed.size(), c.n) << "duplicate at " << x << "," << y;
        for (size_t j = 1; j < c.n; ++j) EXPECT_LE(ps[c.ids[j - 1]].distance, ps[c.ids[j]].distance);
        for (unsigned i = 0; i < ps.size(); ++i) {
          bool hit = false;
          for (int sy = 0; sy < ray_spp && !hit; ++sy)
            for (int sx = 0; sx < ray_spp && !hit; ++sx)
              hit = ray_sphere_chord(ps[i].p, ps[i].r, camera_ray_direction(v, x + (sx + 0.5) / ray_spp, y + (sy + 0.5) / ray_spp)).hit;
          if (!hit) continue;
          ++hits;
          if (!listed.count(i)) *missed = true;
        }
      }
  }
  return hits;
}

TEST(SphereBins, HoldEveryParticleTheirPixelsRaysMeet) {
  std::mt19937_64 rng(11);
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{37, 29}, {16, 8}, {5, 41}})
    for (int spp : {1, 2, 3}) {
      const View v = square_view(w, h);
      std::vector<ViewParticle> ps = hostile_spheres(rng, 100);
      for (const ViewParticle& g : grazing_spheres(rng, v, spp, 100)) {
        ps.push_back(g);
        ps.back().index = int(ps.size() - 1);
      }
      bool missed = false;
      EXPECT_GT(check_bins(v, ps, spp, spp, &missed), size_t(w * h)) << w << "x" << h << " spp " << spp;
      EXPECT_FALSE(missed) << w << "x" << h << " spp " << spp;
      // Negative control: bins made for fewer rays than are traced miss
      // particles (they are tighter than the raster bounds).
      if (spp > 1) {
        check_bins(v, ps, 1, spp, &missed);
        EXPECT_TRUE(missed) << w << "x" << h << " spp " << spp;
      }
    }
}

// Each search finds its own candidates (the bins more, the exact test
// removes them), yet the segments and every channel are the same bits: on
// every bundled scene, with 2 x 2 samples, and on random spheres around the
// eye.
TEST(Reference, EverySphereSearchGivesTheSameBits) {
  auto same = [](const Scene& s, int w, int h, int spp, const std::string& what) {
    std::vector<ChannelImage> img;
    std::vector<ReferenceStats> st;
    for (SphereSearch search : {SphereSearch::bins, SphereSearch::bvh, SphereSearch::all}) {
      ReferenceOptions o;
      o.spheres = search;
      o.spp = spp;
      st.emplace_back();
      img.push_back(render_reference(s, 0, 1.5, w, h, o, &st.back()));
    }
    EXPECT_GT(st[0].segments, 0u) << what;
    for (size_t k = 1; k < img.size(); ++k) {
      EXPECT_EQ(st[k].segments, st[0].segments) << what;
      ASSERT_EQ(img[k].data.size(), img[0].data.size());
      EXPECT_EQ(std::memcmp(img[k].data.data(), img[0].data.data(), img[0].data.size() * sizeof(float)), 0) << what << " search " << k;
    }
    EXPECT_GE(st[0].candidates, st[1].candidates) << what;  // bounds hold more than the spheres
    EXPECT_FALSE(st[0].sphere_bvh);
    EXPECT_TRUE(st[1].sphere_bvh);
  };
  for (const char* name : {"duck-smoke", "explosion", "flythrough", "ground-clip", "single-sphere"}) {
    same(load_bundled(name), 83, 61, 1, name);
    same(load_bundled(name), 40, 27, 2, std::string(name) + " spp 2");
  }
  // A scene of the hostile spheres, the camera at the origin.
  std::mt19937_64 rng(12);
  const std::vector<ViewParticle> vp = hostile_spheres(rng, 300);
  Builder b(scenes::new_doc());
  Builder::Particles ps;
  for (const ViewParticle& p : vp) {
    ps.p.push_back(p.p);
    ps.r.push_back(p.r);
    ps.tau.push_back(0.8);
    ps.albedo.push_back(0.5);
  }
  b.add_node({{"name", "cloud"}, {"mesh", b.add_particles("c", "smoke", 0.3, ps)}});
  b.add_node({{"name", "cam"}, {"camera", b.add_camera("cam", 1.0, 1.2, 0.01, 0.0)}});
  same(load_gltf(test::write_temp("hostile-cloud.gltf", b.finish())), 71, 59, 1, "hostile cloud");
}

TEST(Reference, BitIdenticalWithOneAndTwoThreads) {
  const Scene s = load_bundled("duck-smoke");
  ReferenceOptions o;
  o.spp = 2;
  EXPECT_TRUE(test::same_bits_on_1_and_2_threads([&] { return render_reference(s, 0, 0.0, 120, 80, o, nullptr); }));
}

TEST(Reference, ExrRoundTripChannelByChannel) {
  const Scene s = load_bundled("single-sphere");
  const ChannelImage img = render_reference(s, 0, 0.0, 40, 30, ReferenceOptions{}, nullptr);
  const std::string path = test::temp_dir("exr") + "/reference.exr";
  write_exr(path, img);
  const ChannelImage back = read_image(path);
  ASSERT_EQ(back.width, 40);
  ASSERT_EQ(back.height, 30);
  ASSERT_EQ(back.names.size(), img.names.size());
  for (size_t c = 0; c < img.names.size(); ++c) {
    const int bc = back.channel(img.names[c]);
    ASSERT_GE(bc, 0) << img.names[c];
    for (int y = 0; y < 30; ++y)
      for (int x = 0; x < 40; ++x) {
        const float a = img.at(x, y, int(c)), b = back.at(x, y, bc);
        if (std::isinf(a)) EXPECT_TRUE(std::isinf(b)) << img.names[c];
        else EXPECT_EQ(a, b) << img.names[c] << " at " << x << "," << y;
      }
  }
}

TEST(Reference, DistanceToTheGroundMatchesTheAnalyticPlane) {
  const Scene s = load_bundled("ground-clip");
  const View v = make_view(s, 0, 0.0, 64, 64);
  const ChannelImage img = render_reference(s, 0, 0.0, 64, 64, ReferenceOptions{}, nullptr);
  const vec3 eye(v.world_from_camera[3]);
  int ground = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const vec3 d = mat3(v.world_from_camera) * camera_ray_direction(v, x + 0.5, y + 0.5);
      if (!(d.y < 0)) continue;
      const double t = -eye.y / d.y;
      const vec3 p = eye + t * d;
      if (std::abs(p.x) > 7.9 || std::abs(p.z) > 7.9 || p.z < -3.9) continue;  // on the ground, in front of the wall
      EXPECT_NEAR(channel(img, x, y, "distance"), t, t * kFloat) << x << "," << y;
      ++ground;
    }
  EXPECT_GT(ground, 500);
}

TEST(Reference, NoParticlesNoSphereQueries) {
  const Scene s = load_gltf(test::source_path("scenes/real/Box/glTF/Box.gltf"));
  ReferenceStats st;
  render_reference(s, 0, 0.0, 32, 32, ReferenceOptions{}, &st);
  EXPECT_FALSE(st.sphere_bvh);
  EXPECT_EQ(st.particle_rays, 0u);
  EXPECT_TRUE(st.triangle_bvh);
  EXPECT_EQ(st.triangles, 12u);
}

TEST(Reference, StratifiedSamplesAverage) {
  const Scene s = load_bundled("single-sphere");
  ReferenceOptions o = constant_density();
  o.spp = 3;
  const ChannelImage img = render_reference(s, 0, 0.0, 16, 16, o, nullptr);
  // Pixel (5, 7): mean of the 3 x 3 stratum-centre chords.
  const View v = make_view(s, 0, 0.0, 16, 16);
  double sum = 0;
  for (int sy = 0; sy < 3; ++sy)
    for (int sx = 0; sx < 3; ++sx) {
      SphereChord ch;
      if ((ch = ray_sphere_chord(vec3(0, 0, -5), 1.0, camera_ray_direction(v, 5 + (sx + 0.5) / 3, 7 + (sy + 0.5) / 3))).hit) sum += 2 * ch.w;
    }
  EXPECT_NEAR(channel(img, 5, 7, "tau"), sum / 9, kFloat * 2);
}

}  // namespace
}  // namespace sbv
