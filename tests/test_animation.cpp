// Node animations sampled at key times and between them, against values
// computed by hand from the glTF interpolation rules.
#include "gltf_builder.h"
#include <sbv/scene/animation.h>
#include <sbv/scene/camera.h>
#include <sbv/scene/gltf_load.h>
#include "test_util.h"

namespace sbv {
namespace {

using scenes::Builder;
using scenes::json;

// Nodes: 0 translated LINEAR, 1 rotated LINEAR, 2 scaled STEP,
// 3 translated CUBICSPLINE, 4 a camera child of node 0 at (0, 0, 1).
std::string animated_scene() {
  Builder b(scenes::new_doc());
  const int n0 = b.add_node({{"name", "lin"}});
  b.add_node({{"name", "rot"}});
  b.add_node({{"name", "step"}});
  b.add_node({{"name", "cubic"}});
  const int cam = b.add_camera("cam", 0.8, 1.0, 0.1, 0.0);
  b.doc["nodes"].push_back({{"name", "camnode"}, {"translation", {0.0, 0.0, 1.0}}, {"camera", cam}});
  b.doc["nodes"][n0]["children"] = {4};
  const double s = std::sqrt(0.5);
  auto sampler = [&](std::vector<float> t, std::vector<float> v, int ncomp, const char* interp) {
    return json{{"input", b.add_floats(t, 1, 0)}, {"output", b.add_floats(v, ncomp, 0)}, {"interpolation", interp}};
  };
  json samplers = json::array(), channels = json::array();
  samplers.push_back(sampler({0, 2}, {0, 0, 0, 2, 4, 6}, 3, "LINEAR"));
  channels.push_back({{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}});
  samplers.push_back(sampler({0, 1}, {0, 0, 0, 1, 0, float(s), 0, float(s)}, 4, "LINEAR"));  // 0 -> 90 deg about Y
  channels.push_back({{"sampler", 1}, {"target", {{"node", 1}, {"path", "rotation"}}}});
  samplers.push_back(sampler({0, 1}, {1, 1, 1, 2, 2, 2}, 3, "STEP"));
  channels.push_back({{"sampler", 2}, {"target", {{"node", 2}, {"path", "scale"}}}});
  // CUBICSPLINE keys: (in-tangent, value, out-tangent) per key.
  samplers.push_back(sampler({0, 1}, {0, 0, 0, 0, 0, 0, 2, 0, 0, /*key 1*/ 0, 0, 0, 1, 0, 0, 0, 0, 0}, 3, "CUBICSPLINE"));
  channels.push_back({{"sampler", 3}, {"target", {{"node", 3}, {"path", "translation"}}}});
  b.doc["animations"].push_back({{"name", "a"}, {"samplers", samplers}, {"channels", channels}});
  b.doc["scenes"][0]["nodes"] = {0, 1, 2, 3};
  return b.finish();
}

class Animated : public ::testing::Test {
 protected:
  void SetUp() override { scene = load_gltf(test::write_temp("animated.gltf", animated_scene())); }
  vec3 origin(double t, int node) { return vec3(world_from_nodes(scene, t)[node][3]); }
  Scene scene;
};

TEST_F(Animated, LinearTranslationAtKeysBetweenAndOutside) {
  EXPECT_EQ(origin(0.0, 0), vec3(0, 0, 0));
  EXPECT_EQ(origin(2.0, 0), vec3(2, 4, 6));
  EXPECT_NEAR(glm::length(origin(0.5, 0) - vec3(0.5, 1.0, 1.5)), 0.0, 1e-7);
  EXPECT_EQ(origin(-1.0, 0), vec3(0, 0, 0));  // clamped before the first key
  EXPECT_EQ(origin(9.0, 0), vec3(2, 4, 6));   // and after the last
  EXPECT_DOUBLE_EQ(scene.animations[0].end, 2.0);
}

TEST_F(Animated, LinearRotationIsSlerp) {
  // Halfway between 0 and 90 degrees about +Y: 45 degrees; +X turns to
  // (cos 45, 0, -sin 45).
  const vec3 x = transform_vector(world_from_nodes(scene, 0.5)[1], vec3(1, 0, 0));
  EXPECT_NEAR(x.x, std::sqrt(0.5), 1e-7);
  EXPECT_NEAR(x.z, -std::sqrt(0.5), 1e-7);
  // A quarter of the way: 22.5 degrees (slerp, not normalised lerp).
  const vec3 q = transform_vector(world_from_nodes(scene, 0.25)[1], vec3(1, 0, 0));
  EXPECT_NEAR(std::atan2(-q.z, q.x), pi / 8, 1e-7);
}

TEST_F(Animated, StepHoldsUntilTheNextKey) {
  EXPECT_NEAR(world_from_nodes(scene, 0.99)[2][0].x, 1.0, 1e-12);
  EXPECT_NEAR(world_from_nodes(scene, 1.0)[2][0].x, 2.0, 1e-12);
}

TEST_F(Animated, CubicSplineHermite) {
  // p(s) = (s^3 - 2s^2 + s) * td * m0 + (-2s^3 + 3s^2) * p1 with p0 = 0,
  // m0 = 2, m1 = 0, td = 1: at s = 0.5, 0.25 + 0.5 = 0.75; at s = 0.25,
  // (0.015625 - 0.125 + 0.25) * 2 + (-0.03125 + 0.1875) = 0.4375.
  EXPECT_NEAR(origin(0.5, 3).x, 0.75, 1e-7);
  EXPECT_NEAR(origin(0.25, 3).x, 0.4375, 1e-7);
  EXPECT_NEAR(origin(1.0, 3).x, 1.0, 1e-7);
}

TEST_F(Animated, CameraFollowsItsAnimatedParent) {
  const int cam = find_camera(scene, "cam");
  EXPECT_TRUE(node_is_animated(scene, scene.cameras[cam].node));
  const View v = make_view(scene, cam, 0.5, 32, 32);
  EXPECT_NEAR(glm::length(vec3(v.world_from_camera[3]) - vec3(0.5, 1.0, 2.5)), 0.0, 1e-7);
  const View v2 = make_view(scene, cam, 2.0, 32, 32);
  EXPECT_NEAR(glm::length(vec3(v2.world_from_camera[3]) - vec3(2.0, 4.0, 7.0)), 0.0, 1e-7);
}

TEST(CameraRays, PixelCentresAndRoundTrip) {
  View v;
  v.width = 4;
  v.height = 2;
  v.tan_half_y = 1.0;
  v.tan_half_x = 2.0;
  // The image centre looks straight down -Z.
  const vec3 c = camera_ray_direction(v, 2.0, 1.0);
  EXPECT_NEAR(glm::length(c - vec3(0, 0, -1)), 0.0, 1e-15);
  // Pixel (0, 0)'s centre is (0.5, 0.5): x = (2*0.5/4 - 1) * 2 = -1.5, y = +0.5.
  const vec3 d = camera_ray_direction(v, 0.5, 0.5);
  EXPECT_NEAR(d.x / -d.z, -1.5, 1e-15);
  EXPECT_NEAR(d.y / -d.z, 0.5, 1e-15);
  const vec2 r = camera_to_raster(v, d * 3.0);
  EXPECT_NEAR(r.x, 0.5, 1e-12);
  EXPECT_NEAR(r.y, 0.5, 1e-12);
}

}  // namespace
}  // namespace sbv
