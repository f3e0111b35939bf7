// The bundled scenes round-trip: what `sbv info` reports matches how
// scenes/make_scenes.cpp made them.
#include <sbv/scene/camera.h>
#include <sbv/scene/gltf_load.h>
#include <sbv/scene/scene_info.h>
#include "test_util.h"

namespace sbv {
namespace {

nlohmann::json info_of(const std::string& name) {
  return scene_info(load_gltf(test::source_path("scenes/" + name + "/" + name + ".gltf")));
}

TEST(Scenes, SingleSphere) {
  const auto j = info_of("single-sphere");
  EXPECT_EQ(j["triangles"], 0);
  EXPECT_EQ(j["particles"]["total"], 1);
  EXPECT_EQ(j["particles"]["smoke"], 1);
  ASSERT_EQ(j["cameras"].size(), 1u);
  EXPECT_FALSE(j["cameras"][0]["animated"].get<bool>());
  EXPECT_NEAR(j["cameras"][0]["yfov_deg"].get<double>(), 0.5 * 180 / pi, 1e-9);
  const Scene s = load_gltf(test::source_path("scenes/single-sphere/single-sphere.gltf"));
  const View v = make_view(s, 0, 0.0, 64, 64);
  EXPECT_EQ(vec3(v.world_from_camera[3]), vec3(0, 0, 5));  // the known distance L = 5
  EXPECT_EQ(s.particles[0].radius[0], 1.0);
  EXPECT_EQ(s.lights.size(), 1u);
}

TEST(Scenes, GroundClip) {
  const auto j = info_of("ground-clip");
  EXPECT_EQ(j["triangles"], 4);
  EXPECT_EQ(j["particles"]["total"], 9);
  // Every particle cuts the ground or the wall.
  const Scene s = load_gltf(test::source_path("scenes/ground-clip/ground-clip.gltf"));
  for (size_t i = 0; i < s.particles[0].positions.size(); ++i) {
    const vec3 p = s.particles[0].positions[i];
    const double r = s.particles[0].radius[i];
    EXPECT_TRUE(std::abs(p.y) < r || std::abs(p.z + 4.0) < r) << i;
  }
}

TEST(Scenes, Flythrough) {
  const auto j = info_of("flythrough");
  EXPECT_EQ(j["particles"]["dust"], 300);
  EXPECT_TRUE(j["cameras"][0]["animated"].get<bool>());
  EXPECT_DOUBLE_EQ(j["animations"][0]["duration"].get<double>(), 6.0);
  // The camera starts outside the cloud and ends beyond it.
  const Scene s = load_gltf(test::source_path("scenes/flythrough/flythrough.gltf"));
  EXPECT_NEAR(make_view(s, 0, 0.0, 8, 8).world_from_camera[3].z, 14.0, 1e-6);
  EXPECT_NEAR(make_view(s, 0, 6.0, 8, 8).world_from_camera[3].z, -10.0, 1e-6);
}

TEST(Scenes, DuckSmoke) {
  const auto j = info_of("duck-smoke");
  EXPECT_EQ(j["triangles"], 4212);
  EXPECT_EQ(j["particles"]["smoke"], 120);
  // The smoke node is a child of the Duck's 0.01-scaled root: world radii are
  // 0.18..0.35, and the duck (y in 0.1..1.6) is inside the cloud's bounds.
  const Scene s = load_gltf(test::source_path("scenes/duck-smoke/duck-smoke.gltf"));
  EXPECT_GE(s.nodes[s.particles[0].node].parent, 0);
  const auto& b = j["bounds"];
  EXPECT_LT(b["min"][1].get<double>(), 0.1);
  EXPECT_GT(b["max"][1].get<double>(), 1.6);
}

}  // namespace
}  // namespace sbv
