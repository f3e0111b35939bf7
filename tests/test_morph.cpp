// Morph targets on particle systems: weights from node, mesh or animation,
// the morph rule against values worked out by hand, both renderers seeing
// the same morphed sphere, and the explosion's fire cooling into soot.
#include "gltf_builder.h"
#include <sbv/scene/animation.h>
#include <sbv/scene/camera.h>
#include <sbv/scene/gltf_load.h>
#include <sbv/splat/splat.h>
#include "test_util.h"
#include <sbv/trace/reference.h>

namespace sbv {
namespace {

using scenes::Builder;
using scenes::json;

float channel(const ChannelImage& img, int x, int y, const char* name) {
  const int c = img.channel(name);
  EXPECT_GE(c, 0) << name;
  return img.at(x, y, c);
}

// Two particles, two targets:
//   base      p0 (0,0,0) r 1 tau 1 T 1000;  p1 (2,0,0) r 0.5 tau 2 T 1200
//   target 0  POSITION (0,1,0),(0,0,1)  _SBV_RADIUS +1,-1  _SBV_TEMPERATURE -500,-500
//   target 1  _SBV_DENSITY -1,+1  _SBV_ALBEDO +1,+1
// Nodes: 0 takes the mesh's weights (0.5, 0.25); 1 has its own (1, -2);
// 2 is animated LINEAR (0, 0) -> (1, 1) over [0, 2]; 3 STEP (0, 1) then
// (1, 0) at t = 1; 4 CUBICSPLINE with zero tangents from (0, 0) to (1, 2).
std::string morph_scene() {
  Builder b(scenes::new_doc());
  Builder::Particles ps{{vec3(0.0), vec3(2, 0, 0)}, {1.0, 0.5}, {1.0, 2.0}, {0.25, 0.5}, {1000.0, 1200.0}, {}, {}};
  std::vector<Builder::ParticleTarget> targets(2);
  targets[0].p = {vec3(0, 1, 0), vec3(0, 0, 1)};
  targets[0].r = {1.0, -1.0};
  targets[0].temperature = {-500.0, -500.0};
  targets[1].tau = {-1.0, 1.0};
  targets[1].albedo = {1.0, 1.0};
  const int m = b.add_particles("flame", "fire", 0.0, ps, nullptr, targets);
  b.doc["meshes"][size_t(m)]["weights"] = {0.5, 0.25};
  b.add_node({{"name", "mesh-weights"}, {"mesh", m}});
  b.add_node({{"name", "own-weights"}, {"mesh", m}, {"weights", {1.0, -2.0}}});
  for (const char* name : {"linear", "step", "cubic"}) b.add_node({{"name", name}, {"mesh", m}, {"translation", {0.0, 10.0, 0.0}}});
  auto sampler = [&](std::vector<float> t, std::vector<float> v, const char* interp) {
    return json{{"input", b.add_floats(t, 1, 0)}, {"output", b.add_floats(v, 1, 0)}, {"interpolation", interp}};
  };
  json samplers = json::array(), channels = json::array();
  samplers.push_back(sampler({0, 2}, {0, 0, 1, 1}, "LINEAR"));
  samplers.push_back(sampler({0, 1}, {0, 1, 1, 0}, "STEP"));
  // CUBICSPLINE: per key (in-tangents, values, out-tangents), 2 weights each.
  samplers.push_back(sampler({0, 1}, {0, 0, 0, 0, 0, 0, /*key 1*/ 0, 0, 1, 2, 0, 0}, "CUBICSPLINE"));
  for (int k = 0; k < 3; ++k) channels.push_back({{"sampler", k}, {"target", {{"node", 2 + k}, {"path", "weights"}}}});
  b.doc["animations"].push_back({{"name", "morph"}, {"samplers", samplers}, {"channels", channels}});
  b.add_node({{"name", "cam"}, {"translation", {1.0, 0.0, 8.0}}, {"camera", b.add_camera("cam", 0.8, 1.0, 0.1, 0.0)}});
  return b.finish();
}

class Morph : public ::testing::Test {
 protected:
  void SetUp() override { scene = load_gltf(test::write_temp("morph.gltf", morph_scene())); }
  std::vector<double> weights(double t, int node) { return scene_pose(scene, t).weights[size_t(node)]; }
  const ParticleSystem& system(int node) {
    for (const ParticleSystem& ps : scene.particles)
      if (ps.node == node) return ps;
    throw Error({"", ""}, "no system on that node");
  }
  Scene scene;
};

TEST_F(Morph, TargetsAreLoadedAsStored) {
  ASSERT_EQ(scene.particles.size(), 5u);
  const ParticleSystem& ps = scene.particles[0];
  ASSERT_EQ(ps.targets.size(), 2u);
  EXPECT_EQ(ps.targets[0].position[1], vec3(0, 0, 1));
  EXPECT_EQ(ps.targets[0].radius, (std::vector<double>{1.0, -1.0}));
  EXPECT_TRUE(ps.targets[0].density.empty());
  EXPECT_EQ(ps.targets[1].density, (std::vector<double>{-1.0, 1.0}));
  EXPECT_TRUE(ps.targets[1].position.empty());
  EXPECT_TRUE(scene.ignored.empty()) << scene.ignored[0];
}

TEST_F(Morph, WeightsComeFromTheNodeTheMeshOrTheAnimation) {
  EXPECT_EQ(weights(0.0, 0), (std::vector<double>{0.5, 0.25}));   // the mesh's
  EXPECT_EQ(weights(7.0, 1), (std::vector<double>{1.0, -2.0}));   // the node's own
  EXPECT_EQ(weights(0.5, 2), (std::vector<double>{0.25, 0.25}));  // LINEAR
  EXPECT_EQ(weights(9.0, 2), (std::vector<double>{1.0, 1.0}));    // held after the last key
  EXPECT_EQ(weights(0.99, 3), (std::vector<double>{0.0, 1.0}));   // STEP
  EXPECT_EQ(weights(1.0, 3), (std::vector<double>{1.0, 0.0}));
  // Hermite with zero tangents: p1 (3 s^2 - 2 s^3); at s = 0.25, 0.15625.
  const std::vector<double> c = weights(0.25, 4);
  EXPECT_NEAR(c[0], 0.15625, 1e-15);
  EXPECT_NEAR(c[1], 0.3125, 1e-15);
}

void expect_morphed(const MorphedParticle& m, vec3 p, double r, double tau, double albedo, double kelvin) {
  EXPECT_EQ(m.position, p);
  EXPECT_EQ(m.radius, r);
  EXPECT_EQ(m.density, tau);
  EXPECT_EQ(m.albedo, albedo);
  EXPECT_EQ(m.temperature, kelvin);
}

TEST_F(Morph, AttributesAreBasePlusWeightedDeltasHeldToTheirRange) {
  // Mesh weights (0.5, 0.25), particle 0: p + 0.5 (0,1,0); r 1 + 0.5;
  // tau 1 - 0.25; albedo 0.25 + 0.25; T 1000 - 250.
  expect_morphed(morphed_particle(system(0), weights(0.0, 0), 0), vec3(0, 0.5, 0), 1.5, 0.75, 0.5, 750.0);
  // Own weights (1, -2), particle 1: r 0.5 - 1 -> 0 (held), tau 2 - 2 = 0,
  // albedo 0.5 - 2 -> 0, T 1200 - 500.
  expect_morphed(morphed_particle(system(1), weights(0.0, 1), 1), vec3(2, 0, 1), 0.0, 0.0, 0.0, 700.0);
  // Weights of 0: the stored values, bit for bit.
  expect_morphed(morphed_particle(system(2), weights(0.0, 2), 1), vec3(2, 0, 0), 0.5, 2.0, 0.5, 1200.0);
}

TEST_F(Morph, AParticleMorphedToNoRadiusIsNotDrawn) {
  const View v = make_view(scene, 0, 0.0, 32, 32);
  ParticleCull cull;
  const std::vector<ViewParticle> ps = view_particles(scene, scene_pose(scene, 0.0), v, &cull);
  // Particle 1 at r 0.5 - 0.5 (mesh weights) and at 0.5 - 1 (own weights).
  EXPECT_EQ(cull.degenerate, 2u);
  for (const ViewParticle& p : ps) EXPECT_GT(p.r, 0.0);
}

// One sphere at the origin (r 1, tau 1); target: POSITION (0, 0, -1),
// _SBV_RADIUS +1, _SBV_DENSITY +1; its weight goes 0 -> 1 over [0, 2]. The camera
// at z = 5 looks down -Z: the centre pixel's chord is 2 r.
Scene growing_sphere() {
  Builder b(scenes::new_doc());
  Builder::Particles ps{{vec3(0.0)}, {1.0}, {1.0}, {0.5}, {}, {}, {}};
  std::vector<Builder::ParticleTarget> targets(1);
  targets[0].p = {vec3(0, 0, -1)};
  targets[0].r = {1.0};
  targets[0].tau = {1.0};
  b.add_node({{"name", "s"}, {"mesh", b.add_particles("s", "smoke", 0.0, ps, nullptr, targets)}});
  b.add_node({{"name", "cam"}, {"translation", {0.0, 0.0, 5.0}}, {"camera", b.add_camera("cam", 1.2, 1.0, 0.1, 0.0)}});
  const int in = b.add_floats({0.0f, 2.0f}, 1, 0), out = b.add_floats({0.0f, 1.0f}, 1, 0);
  b.doc["animations"].push_back({{"name", "grow"},
                                 {"samplers", {{{"input", in}, {"output", out}, {"interpolation", "LINEAR"}}}},
                                 {"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "weights"}}}}}}});
  return load_gltf(test::write_temp("growing.gltf", b.finish()));
}

TEST(MorphRender, ReferenceAndRendererSeeTheMorphedSphere) {
  const Scene s = growing_sphere();
  ReferenceOptions ro;
  ro.density = density_model("constant");
  SplatOptions so;  // spherical: the chord through the billboard's centre plane
  // t = 0: r 1, tau 1: chord 2. t = 1: r 1.5, tau 1.5: chord 3, depth 4.5.
  // t = 2: r 2, tau 2, centre at z = -1: depth 8.
  for (auto [t, expect] : {std::pair{0.0, 2.0}, {1.0, 4.5}, {2.0, 8.0}}) {
    const ChannelImage ref = render_reference(s, 0, t, 33, 33, ro, nullptr);
    const ChannelImage spl = render_splat(s, 0, t, 33, 33, so, nullptr);
    EXPECT_NEAR(channel(ref, 16, 16, "tau"), expect, 4e-6 * expect) << "reference, t = " << t;
    EXPECT_NEAR(channel(spl, 16, 16, "tau"), expect, 4e-6 * expect) << "renderer, t = " << t;
  }
  // The sphere grows past its stored bounds: its silhouette does too.
  const ChannelImage small = render_reference(s, 0, 0.0, 33, 33, ro, nullptr);
  const ChannelImage big = render_reference(s, 0, 2.0, 33, 33, ro, nullptr);
  int covered_small = 0, covered_big = 0;
  for (int y = 0; y < 33; ++y)
    for (int x = 0; x < 33; ++x) {
      covered_small += channel(small, x, y, "tau") > 0;
      covered_big += channel(big, x, y, "tau") > 0;
    }
  EXPECT_GT(covered_big, 2 * covered_small);
  // And the scene's bounds follow it.
  EXPECT_NEAR(world_bounds(s, 2.0).max.x, 2.0, 1e-12);
  EXPECT_NEAR(world_bounds(s, 0.0).max.x, 1.0, 1e-12);
}

}  // namespace
}  // namespace sbv
