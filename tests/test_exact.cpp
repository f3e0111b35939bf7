// Exact means exact: the reference against an independent brute force in
// double on every model in scenes/real and every bundled scene, on random
// scene graphs, and on the cases that once broke it (node order, the eye
// inside a particle, far from the origin, extreme optical depths, the near
// plane, singular transforms).
#include "brute_force.h"
#include "gltf_builder.h"
#include <sbv/scene/animation.h>
#include <sbv/scene/gltf_load.h>
#include <sbv/scene/scene_info.h>
#include <sbv/splat/splat.h>
#include "test_util.h"
#include <sbv/trace/reference.h>

#include <algorithm>
#include <filesystem>
#include <set>

namespace sbv {
namespace {

using scenes::Builder;
using nlohmann::json;

float chan(const ChannelImage& img, int x, int y, const char* name) { return img.at(x, y, img.channel(name)); }

using test::every_model;
using test::perspective_camera;

struct Agreement {
  size_t compared = 0, interior_hits = 0, bad_hit = 0, bad_distance = 0, bad_tau = 0;
  double worst_distance = 0, worst_tau = 0;
};

// Compares the reference image with the brute force on every pixel the
// brute force calls interior: the centre ray and four rays a quarter pixel
// away agree on what they hit, the hit is away from its triangle's edges,
// and no particle is nearly tangent. Then hit/miss must be identical, the
// distance equal to float rounding and tau to 1e-5.
Agreement compare_with_brute_force(const Scene& scene, const ChannelImage& ref, const test::BruteScene& bs, const View& view,
                                   int stride = 1) {
  Agreement a;
  const vec3 eye(view.world_from_camera[3]);
  const mat3 rot(view.world_from_camera);
  for (int y = 0; y < view.height; ++y)
    for (int x = 0; x < view.width; ++x) {
      if ((y * view.width + x) % stride) continue;
      auto trace = [&](double px, double py) {
        const vec3 v = camera_ray_direction(view, px, py);
        return test::brute_trace(bs, eye, rot * v, view.znear / -v.z, rot);
      };
      const test::BruteHit c = trace(x + 0.5, y + 0.5);
      bool interior = c.tangency > 1e-3 && (std::isinf(c.t) || c.margin > 1e-4);
      for (const vec2 o : {vec2(0.25, 0), vec2(-0.25, 0), vec2(0, 0.25), vec2(0, -0.25)}) {
        const test::BruteHit j = trace(x + 0.5 + o.x, y + 0.5 + o.y);
        interior &= std::isinf(j.t) == std::isinf(c.t) && (std::isinf(c.t) || std::abs(j.t - c.t) <= 0.1 * c.t);
      }
      if (!interior) continue;
      ++a.compared;
      const double d = chan(ref, x, y, "distance");
      if (std::isinf(d) != std::isinf(c.t)) {
        if (++a.bad_hit <= 3) ADD_FAILURE() << scene.path << " pixel " << x << "," << y << ": reference " << d << ", brute force " << c.t;
        continue;
      }
      if (std::isfinite(c.t)) {
        ++a.interior_hits;
        const double e = std::abs(d - c.t) / c.t;
        a.worst_distance = std::max(a.worst_distance, e);
        if (!(e <= 1e-6) && ++a.bad_distance <= 3)
          ADD_FAILURE() << scene.path << " pixel " << x << "," << y << ": distance " << d << ", brute force " << c.t;
      }
      const double tau = chan(ref, x, y, "tau");
      const double e = std::abs(tau - c.tau) / std::max(1e-3, c.tau);
      a.worst_tau = std::max(a.worst_tau, e);
      if (!(e <= 1e-5) && ++a.bad_tau <= 3)
        ADD_FAILURE() << scene.path << " pixel " << x << "," << y << ": tau " << tau << ", brute force " << c.tau;
    }
  return a;
}

// ---- every model ---------------------------------------------------------

// The rasterizer's distance map and the reference agree on the interior
// pixels of every model and bundled scene (relative 2e-6: float32 storage
// of the same double distance, well inside the 1e-5 asked for), and the
// reference agrees with brute force on a subsample of pixels.
TEST(Exact, EveryModelAgreesWithTheDistanceMapAndBruteForce) {
  size_t models = 0, total_interior = 0, total_hits = 0;
  for (const std::string& path : every_model()) {
    SCOPED_TRACE(path);
    const Scene s = load_gltf(path);
    const int cam = perspective_camera(s);
    ASSERT_GE(cam, 0);
    const int W = 128, H = 96;
    ReferenceOptions ro;
    ro.blend = false;
    const ChannelImage ref = render_reference(s, cam, 0.0, W, H, ro, nullptr);
    const ChannelImage ras = render_splat(s, cam, 0.0, W, H, SplatOptions{}, nullptr);
    size_t interior = 0, bad = 0;
    for (int y = 1; y + 1 < H; ++y)
      for (int x = 1; x + 1 < W; ++x) {
        const float d = chan(ref, x, y, "distance");
        bool edge = false;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const float e = chan(ref, x + dx, y + dy, "distance");
            edge |= std::isinf(d) != std::isinf(e) || (std::isfinite(d) && std::abs(e - d) > 0.02f * d);
          }
        if (std::isinf(d) || edge) continue;
        ++interior;
        const float r = chan(ras, x, y, "distance");
        if (!(std::abs(r - d) <= 2e-6f * d) && ++bad <= 3)
          ADD_FAILURE() << "pixel " << x << "," << y << ": raster " << r << " reference " << d;
      }
    EXPECT_EQ(bad, 0u);
    total_interior += interior;
    // Brute force on a subsample of pixels, sparser for big meshes.
    const View view = make_view(s, cam, 0.0, W, H);
    const test::BruteScene bs = test::brute_scene(s, world_from_nodes(s, 0.0));
    const int stride = int(std::max<size_t>(7, bs.tri.size() / 3 / 400));
    const Agreement a = compare_with_brute_force(s, ref, bs, view, stride);
    EXPECT_EQ(a.bad_hit + a.bad_distance + a.bad_tau, 0u);
    EXPECT_GT(a.compared, size_t(W * H / stride / 4));
    total_hits += a.interior_hits;
    ++models;
  }
  EXPECT_GE(models, 18u);  // 14 real models + 4 bundled scenes
  EXPECT_GT(total_interior, 15000u);
  EXPECT_GT(total_hits, 1000u);
}

// The two reliability cases: one scene, two node orders, one answer.
TEST(Exact, NodeOrderDoesNotChangeTheReference) {
  const Scene wrong = load_gltf(test::source_path("tests/data/hostile/wrong_instance_matrix.gltf"));
  const Scene right = load_gltf(test::source_path("tests/data/hostile/right_instance_matrix.gltf"));
  const ChannelImage a = render_reference(wrong, 0, 0.0, 32, 32, ReferenceOptions{}, nullptr);
  const ChannelImage b = render_reference(right, 0, 0.0, 32, 32, ReferenceOptions{}, nullptr);
  size_t hits = 0;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      EXPECT_EQ(chan(a, x, y, "distance"), chan(b, x, y, "distance")) << x << "," << y;
      hits += std::isfinite(chan(a, x, y, "distance"));
    }
  EXPECT_GT(hits, 500u);
}

// ---- random scene graphs ---------------------------------------------------

// A random affine local transform: rotation, non-uniform and possibly
// negative scale, translation; half of them written as a matrix.
void random_local(scenes::Rng& rng, json& node) {
  vec3 axis(rng.range(-1, 1), rng.range(-1, 1), rng.range(-1, 1));
  if (glm::length(axis) < 1e-3) axis = vec3(0, 1, 0);
  const quat q = glm::angleAxis(rng.range(-pi, pi), glm::normalize(axis));
  vec3 s(rng.range(0.5, 1.5), rng.range(0.5, 1.5), rng.range(0.5, 1.5));
  for (int c = 0; c < 3; ++c)
    if (rng.uniform() < 0.2) s[c] = -s[c];
  const vec3 t(rng.range(-2, 2), rng.range(-2, 2), rng.range(-2, 2));
  if (rng.uniform() < 0.5) {
    node["translation"] = {t.x, t.y, t.z};
    node["rotation"] = {q.x, q.y, q.z, q.w};
    node["scale"] = {s.x, s.y, s.z};
  } else {
    const mat4 m = glm::translate(mat4(1.0), t) * glm::mat4_cast(q) * glm::scale(mat4(1.0), s);
    json a = json::array();
    for (int k = 0; k < 16; ++k) a.push_back(m[k / 4][k % 4]);
    node["matrix"] = a;
  }
}

// A box of half-size h as 12 triangles, counter-clockwise outwards.
int add_box(Builder& b, double h, int material) {
  std::vector<float> pos;
  for (int i = 0; i < 8; ++i) pos.insert(pos.end(), {float(i & 1 ? h : -h), float(i & 2 ? h : -h), float(i & 4 ? h : -h)});
  const std::vector<uint32_t> idx = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                                     2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  const int ip = b.add_floats(pos, 3), ii = b.add_indices(idx);
  b.doc["meshes"].push_back({{"name", "box"}, {"primitives", {{{"attributes", {{"POSITION", ip}}}, {"indices", ii}, {"material", material}}}}});
  return int(b.doc["meshes"].size()) - 1;
}

// A random scene graph: 10-15 nodes in a shuffled order, nested, with
// rotations, non-uniform and negative scales, matrices and TRS, a box and a
// quad instanced several times, particles under scaled nodes, and the
// camera under a rotated, scaled parent looking at the content.
json random_scene(uint64_t seed) {
  scenes::Rng rng{seed * 0x9E3779B97F4A7C15ull + 1};
  Builder b(scenes::new_doc());
  const int mat = b.add_material("grey", vec3(0.6));
  const int box = add_box(b, 0.5, mat);
  const int quad = b.add_quad("quad", vec3(0.0), vec3(1.5, 0, 0), vec3(0, 0, 1.5), mat);
  Builder::Particles ps;
  for (int i = 0; i < 6; ++i) {
    ps.p.push_back(vec3(double(float(rng.range(-1, 1))), double(float(rng.range(-1, 1))), double(float(rng.range(-1, 1)))));
    ps.r.push_back(double(float(rng.range(0.2, 0.7))));
    ps.tau.push_back(double(float(rng.range(0.5, 2.0))));
    ps.albedo.push_back(0.5);
  }
  // Two morph targets (positions, radii, densities), weighted per node
  // below: a radius or density morphed below 0 is held at 0.
  std::vector<Builder::ParticleTarget> targets(2);
  for (auto& t : targets)
    for (int i = 0; i < 6; ++i) {
      t.p.push_back(vec3(double(float(rng.range(-0.4, 0.4))), double(float(rng.range(-0.4, 0.4))), double(float(rng.range(-0.4, 0.4)))));
      t.r.push_back(double(float(rng.range(-0.5, 0.5))));
      t.tau.push_back(double(float(rng.range(-1.5, 1.5))));
    }
  const int particles = b.add_particles("cloud", "smoke", 0.3, ps, nullptr, targets);
  b.doc["meshes"][size_t(particles)]["weights"] = {0.5, 0.25};
  const int n = 10 + int(rng.uniform() * 6);
  // Logical tree: node k's parent is an earlier node or none; then the
  // indices are shuffled so parents may follow their children.
  std::vector<int> perm(size_t(n) + 1);  // the extra one is the camera
  for (int i = 0; i <= n; ++i) perm[size_t(i)] = i;
  for (int i = n; i > 0; --i) std::swap(perm[size_t(i)], perm[size_t(rng.uniform() * (i + 1))]);
  std::vector<json> nodes(size_t(n) + 1);
  std::vector<int> parent(size_t(n) + 1, -1);
  for (int k = 0; k < n; ++k) {
    json nd = {{"name", "n" + std::to_string(k)}};
    random_local(rng, nd);
    if (k > 0 && rng.uniform() < 0.75) parent[size_t(k)] = int(rng.uniform() * k);
    const double u = rng.uniform();
    if (u < 0.35) nd["mesh"] = box;
    else if (u < 0.55) nd["mesh"] = quad;
    else if (u < 0.75 || k == n - 1) {
      nd["mesh"] = particles;
      // Most particle nodes weigh the targets their own way (glTF's
      // node.weights); the others take the mesh's.
      if (rng.uniform() < 0.7) nd["weights"] = {double(float(rng.range(-0.5, 1.2))), double(float(rng.range(-0.5, 1.2)))};
    }
    nodes[size_t(perm[size_t(k)])] = nd;
  }
  for (int k = 0; k < n; ++k)
    if (parent[size_t(k)] >= 0) nodes[size_t(perm[size_t(parent[size_t(k)])])]["children"].push_back(perm[size_t(k)]);
  // World matrices so far (the test's own composition), to aim the camera.
  json tmp = b.doc;
  tmp["nodes"] = nodes;
  tmp["nodes"][size_t(perm[size_t(n)])] = json::object();
  const std::vector<mat4> world = test::json_world(tmp);
  vec3 centre(0.0);
  for (int k = 0; k < n; ++k) centre += vec3(world[size_t(perm[size_t(k)])][3]);
  centre /= double(n);
  vec3 dir(rng.range(-1, 1), rng.range(0.2, 1), rng.range(-1, 1));
  const vec3 eye = centre + 9.0 * glm::normalize(dir);
  const mat4 desired = glm::inverse(glm::lookAt(eye, centre, vec3(0, 1, 0)));
  // The camera's parent: a node with rotation (and whatever scale it has).
  const int cam_parent = int(rng.uniform() * n);
  const mat4 local = glm::inverse(world[size_t(perm[size_t(cam_parent)])]) * desired;
  json cam = {{"name", "camera"}, {"camera", b.add_camera("cam", 0.9, 1.0, 0.05, 0.0)}};
  json a = json::array();
  for (int k = 0; k < 16; ++k) a.push_back(local[k / 4][k % 4]);
  cam["matrix"] = a;
  nodes[size_t(perm[size_t(n)])] = cam;
  nodes[size_t(perm[size_t(cam_parent)])]["children"].push_back(perm[size_t(n)]);
  for (auto& nd : nodes) b.doc["nodes"].push_back(nd);
  for (int k = 0; k < n; ++k)
    if (parent[size_t(k)] < 0) b.doc["scenes"][0]["nodes"].push_back(perm[size_t(k)]);
  return json::parse(b.finish());
}

// Embree plus the double recompute equals brute force in double, with
// world transforms composed by the test itself, on every interior pixel of
// 24 random scene graphs.
TEST(Exact, RandomSceneGraphsMatchBruteForce) {
  size_t compared = 0, hits = 0, with_tau = 0;
  for (uint64_t seed = 1; seed <= 24; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const json doc = random_scene(seed);
    const std::string path = test::write_temp("random_graph_" + std::to_string(seed) + ".gltf", doc.dump());
    const Scene s = load_gltf(path);
    const std::vector<mat4> world = test::json_world(doc);
    // The scene model must place every node where the test's own walk does.
    const std::vector<mat4> sbv_world = world_from_nodes(s, 0.0);
    ASSERT_EQ(sbv_world.size(), world.size());
    for (size_t i = 0; i < world.size(); ++i)
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 3; ++r) ASSERT_NEAR(sbv_world[i][c][r], world[i][c][r], 1e-12 * (1 + std::abs(world[i][c][r])));
    // Brute force from the document: each node's own mesh, the test's matrices.
    test::BruteScene bs;
    Scene by_node = s;
    by_node.instances.clear();
    by_node.particles.clear();
    for (size_t i = 0; i < doc["nodes"].size(); ++i) {
      if (!doc["nodes"][i].contains("mesh")) continue;
      const int m = doc["nodes"][i]["mesh"];
      for (size_t k = 0; k < s.meshes.size(); ++k)
        if (s.meshes[k].gltf_mesh == m) by_node.instances.push_back({int(k), int(i)});
      std::set<int> primitives;  // each primitive once (s.particles has one system per node using it)
      for (const ParticleSystem& ps : s.particles)
        if (ps.gltf_mesh == m && primitives.insert(ps.gltf_primitive).second) {
          by_node.particles.push_back(ps);
          by_node.particles.back().node = int(i);
        }
    }
    bs = test::brute_scene(by_node, world, test::json_weights(doc));
    const int W = 48, H = 48;
    const View view = make_view(s, 0, 0.0, W, H);
    ReferenceOptions ro;
    ro.blend = false;
    const ChannelImage ref = render_reference(s, 0, 0.0, W, H, ro, nullptr);
    const Agreement a = compare_with_brute_force(s, ref, bs, view);
    EXPECT_EQ(a.bad_hit + a.bad_distance + a.bad_tau, 0u) << "worst distance " << a.worst_distance << ", tau " << a.worst_tau;
    compared += a.compared;
    hits += a.interior_hits;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) with_tau += chan(ref, x, y, "tau") > 0;
  }
  // The property says something only if the scenes show surfaces and particles.
  EXPECT_GT(compared, 24u * 48 * 48 / 2);
  EXPECT_GT(hits, 24u * 48 * 48 / 8);
  EXPECT_GT(with_tau, 24u * 48 * 48 / 20);
}

// ---- the cases that broke it -------------------------------------------------

// A camera at `cam`, looking down -Z after a tilt of `pitch` radians about X.
json camera_node(Builder& b, vec3 cam, double pitch, double znear) {
  const quat q = glm::angleAxis(pitch, vec3(1, 0, 0));
  return {{"name", "camera"}, {"camera", b.add_camera("cam", 0.8, 1.0, znear, 0.0)},
          {"translation", {cam.x, cam.y, cam.z}}, {"rotation", {q.x, q.y, q.z, q.w}}};
}

// One particle (r = 1, density tau) at the origin under a node with the
// properties `node`, seen along its axis from z = 5 (near plane 0.1).
Scene axis_particle_scene(const std::string& file, double tau, json node = json::object()) {
  Builder b(scenes::new_doc());
  Builder::Particles ps{{vec3(0.0)}, {1.0}, {tau}, {0.5}, {}, {}, {}};
  node["name"] = "p";
  node["mesh"] = b.add_particles("p", "smoke", 0.0, ps);
  b.add_node(node);
  b.add_node(camera_node(b, vec3(0, 0, 5), 0.0, 0.1));
  return load_gltf(test::write_temp(file, b.finish()));
}

// Eye inside a particle (r = 3) with the ground inside it: every ground
// ray still crosses the particle from the near plane to the ground.
TEST(Exact, EyeInsideAParticleWithASurfaceInsideIt) {
  Builder b(scenes::new_doc());
  const int mat = b.add_material("ground", vec3(0.5));
  b.add_node({{"name", "ground"}, {"mesh", b.add_quad("ground", vec3(0, 0, 0), vec3(20, 0, 0), vec3(0, 0, -20), mat)}});
  Builder::Particles ps{{vec3(0.0, 1.0, 0.0)}, {3.0}, {0.8}, {0.5}, {}, {}, {}};
  b.add_node({{"name", "cloud"}, {"mesh", b.add_particles("c", "smoke", 0.0, ps)}});
  b.add_node(camera_node(b, vec3(0, 1, 0.5), -0.6, 0.01));
  const json doc = json::parse(b.finish());
  const Scene s = load_gltf(test::write_temp("eye_inside.gltf", doc.dump()));
  const View view = make_view(s, 0, 0.0, 32, 16);
  const ChannelImage ref = render_reference(s, 0, 0.0, 32, 16, ReferenceOptions{}, nullptr);
  const Agreement a = compare_with_brute_force(s, ref, test::brute_scene(s, test::json_world(doc)), view);
  EXPECT_EQ(a.bad_hit + a.bad_distance + a.bad_tau, 0u);
  EXPECT_GT(a.interior_hits, 100u) << "compared " << a.compared;
  // And spherical-exact, the renderer's exact-ray method, agrees.
  SplatOptions so;
  so.method = splat_method("spherical-exact");
  const ChannelImage sp = render_splat(s, 0, 0.0, 32, 16, so, nullptr);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 32; ++x) {
      const float t = chan(ref, x, y, "tau");
      EXPECT_NEAR(chan(sp, x, y, "tau"), t, 1e-3 * (1 + t)) << x << "," << y;
    }
}

// Triangles far from the origin: the scene translated by 1e7, the camera
// 0.3 above the ground. Each ground ray hits at h / cos.
TEST(Exact, TrianglesFarFromTheOriginKeepDoublePrecision) {
  for (double offset : {1e5, 1e7, 1e9}) {
    SCOPED_TRACE(offset);
    Builder b(scenes::new_doc());
    const int mat = b.add_material("ground", vec3(0.5));
    json root = {{"name", "far"}, {"translation", {offset, offset, -offset}}, {"children", json::array()}};
    const int ground = b.add_node({{"name", "ground"}, {"mesh", b.add_quad("ground", vec3(0), vec3(50, 0, 0), vec3(0, 0, -50), mat)}}, false);
    const int cam = b.add_node(camera_node(b, vec3(0, 0.3, 0), -0.3, 0.01), false);
    root["children"] = {ground, cam};
    b.add_node(root);
    const Scene s = load_gltf(test::write_temp("far_ground.gltf", b.finish()));
    const View view = make_view(s, 0, 0.0, 32, 32);
    const ChannelImage ref = render_reference(s, 0, 0.0, 32, 32, ReferenceOptions{}, nullptr);
    size_t ground_px = 0;
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x) {
        const vec3 v = camera_ray_direction(view, x + 0.5, y + 0.5);
        const double dy = (mat3(view.world_from_camera) * v).y;
        if (dy > -1e-3) continue;  // above the horizon
        const double expect = 0.3 / -dy;
        if (expect > 40) continue;  // past the quad's edge
        ++ground_px;
        EXPECT_NEAR(chan(ref, x, y, "distance"), expect, 1e-6 * expect) << x << "," << y;
      }
    EXPECT_GT(ground_px, 300u);
  }
}

// A single particle, eye outside; alpha and transmittance keep their digits
// at both ends of the optical depth (tau l from 1e-16 to 80).
TEST(Exact, AlphaAndTransmittanceKeepTheirDigits) {
  for (double tau : {1e-16, 1e-12, 1e-8, 1.0, 20.0, 40.0}) {
    SCOPED_TRACE(tau);
    const Scene s = axis_particle_scene("tau_range.gltf", tau);
    ReferenceOptions ro;
    ro.density = density_model("constant");
    const ChannelImage ref = render_reference(s, 0, 0.0, 9, 9, ro, nullptr);
    // The centre pixel's ray goes through the centre: depth = tau * 2.
    const long double depth = (long double)(float(tau)) * 2.0L;
    EXPECT_NEAR(chan(ref, 4, 4, "A"), double(-std::expm1(-depth)), 1e-6 * double(-std::expm1(-depth)));
    EXPECT_NEAR(chan(ref, 4, 4, "transmittance"), double(std::exp(-depth)), 1e-6 * double(std::exp(-depth)));
    EXPECT_NEAR(chan(ref, 4, 4, "tau"), double(depth), 1e-6 * double(depth));
  }
}

// A surface in front of the near plane is clipped, as in the rasterizer:
// it neither shows nor occludes, on both sides.
TEST(Exact, SurfacesInFrontOfTheNearPlaneAreClippedOnBothSides) {
  Builder b(scenes::new_doc());
  const int mat = b.add_material("m", vec3(0.5));
  b.add_node({{"name", "veil"}, {"mesh", b.add_quad("veil", vec3(0, 0, 4.95), vec3(5, 0, 0), vec3(0, 5, 0), mat)}});
  b.add_node({{"name", "wall"}, {"mesh", b.add_quad("wall", vec3(0, 0, -2), vec3(50, 0, 0), vec3(0, 50, 0), mat)}});
  b.add_node(camera_node(b, vec3(0, 0, 5), 0.0, 0.1));
  const Scene s = load_gltf(test::write_temp("veil.gltf", b.finish()));
  const ChannelImage ref = render_reference(s, 0, 0.0, 16, 16, ReferenceOptions{}, nullptr);
  const ChannelImage ras = render_splat(s, 0, 0.0, 16, 16, SplatOptions{}, nullptr);
  const View view = make_view(s, 0, 0.0, 16, 16);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      const double expect = 7.0 / -camera_ray_direction(view, x + 0.5, y + 0.5).z;
      EXPECT_NEAR(chan(ref, x, y, "distance"), expect, 1e-6 * expect);
      EXPECT_NEAR(chan(ras, x, y, "distance"), expect, 1e-6 * expect);
    }
}

// A node with scale 0: no radius-0, infinite-density particles, no NaN;
// both sides leave them out and `info` names the node.
TEST(Exact, SingularNodeTransformIsReportedNotRendered) {
  const Scene s = axis_particle_scene("flat.gltf", 1.0, {{"scale", {1.0, 0.0, 1.0}}});
  ReferenceStats rst;
  const ChannelImage ref = render_reference(s, 0, 0.0, 8, 8, ReferenceOptions{}, &rst);
  SplatStats sst;
  const ChannelImage ras = render_splat(s, 0, 0.0, 8, 8, SplatOptions{}, &sst);
  EXPECT_EQ(rst.culled.degenerate, 1u);
  EXPECT_EQ(sst.culled.degenerate, 1u);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      EXPECT_EQ(chan(ref, x, y, "tau"), 0.0f);
      EXPECT_EQ(chan(ras, x, y, "tau"), 0.0f);
    }
  const json info = scene_info(s);
  ASSERT_EQ(info["degenerate"].size(), 1u);
  EXPECT_NE(info["degenerate"][0].get<std::string>().find("/nodes/0"), std::string::npos);
}

// The renderer's tau channel holds the optical depth the fragments
// computed, even where their alpha rounds to 0 in float.
TEST(Exact, RendererTauCountsFragmentsWhoseAlphaRoundsToZero) {
  const Scene s = axis_particle_scene("thin.gltf", 1e-8);
  SplatOptions so;
  so.method = splat_method("spherical-exact");
  const ChannelImage ras = render_splat(s, 0, 0.0, 9, 9, so, nullptr);
  EXPECT_EQ(chan(ras, 4, 4, "A"), 0.0f);  // 1 - exp(-2e-8) in float
  EXPECT_NEAR(chan(ras, 4, 4, "tau"), 2e-8, 2e-8 * 1e-3);
}

}  // namespace
}  // namespace sbv
