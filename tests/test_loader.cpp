// The loader against real Khronos sample models (scenes/real), with the
// expected values read independently from the files' JSON.
#include <sbv/scene/animation.h>
#include <sbv/scene/camera.h>
#include <sbv/scene/gltf_load.h>
#include "test_util.h"

#include <nlohmann/json.hpp>

#include <cmath>

namespace sbv {
namespace {

using nlohmann::json;
using test::source_path;

json read_json(const std::string& rel) { return json::parse(read_file(source_path(rel))); }

// Triangles of each node's mesh, from the raw JSON: index (or vertex) count / 3.
size_t json_triangles(const json& doc) {
  size_t tris = 0;
  for (const auto& node : doc["nodes"]) {
    if (!node.contains("mesh")) continue;
    for (const auto& prim : doc["meshes"][node["mesh"].get<int>()]["primitives"]) {
      const int mode = prim.value("mode", 4);
      const size_t n = prim.contains("indices") ? doc["accessors"][prim["indices"].get<int>()]["count"].get<size_t>()
                                                : doc["accessors"][prim["attributes"]["POSITION"].get<int>()]["count"].get<size_t>();
      if (mode == 4) tris += n / 3;
      if (mode == 5 || mode == 6) tris += n - 2;
    }
  }
  return tris;
}

size_t total_triangles(const Scene& s) {
  size_t t = 0;
  for (const auto& inst : s.instances) t += triangle_count(s.meshes[inst.mesh]);
  return t;
}

TEST(Loader, TriangleCountsPerInstanceMatchTheJson) {
  const char* models[] = {"Box/glTF/Box.gltf", "Duck/glTF/Duck.gltf", "FlightHelmet/glTF/FlightHelmet.gltf",
                          "OrientationTest/glTF/OrientationTest.gltf", "TextureTransformTest/glTF/TextureTransformTest.gltf",
                          "TriangleWithoutIndices/glTF/TriangleWithoutIndices.gltf", "SimpleSparseAccessor/glTF/SimpleSparseAccessor.gltf",
                          "Cameras/glTF/Cameras.gltf"};
  for (const char* m : models) {
    const std::string rel = std::string("scenes/real/") + m;
    const Scene s = load_gltf(source_path(rel));
    EXPECT_EQ(total_triangles(s), json_triangles(read_json(rel))) << m;
  }
}

TEST(Loader, KnownTriangleCounts) {
  EXPECT_EQ(total_triangles(load_gltf(source_path("scenes/real/Box/glTF-Binary/Box.glb"))), 12u);
  EXPECT_EQ(total_triangles(load_gltf(source_path("scenes/real/Duck/glTF-Binary/Duck.glb"))), 4212u);
  EXPECT_EQ(total_triangles(load_gltf(source_path("scenes/real/TriangleWithoutIndices/glTF/TriangleWithoutIndices.gltf"))), 1u);
  const Scene helmet = load_gltf(source_path("scenes/real/FlightHelmet/glTF/FlightHelmet.gltf"));
  EXPECT_EQ(helmet.instances.size(), 6u);
  EXPECT_EQ(total_triangles(helmet), 94722u);
}

TEST(Loader, DuckCamera) {
  const Scene s = load_gltf(source_path("scenes/real/Duck/glTF/Duck.gltf"));
  ASSERT_EQ(s.cameras.size(), 1u);
  const Camera& c = s.cameras[0];
  EXPECT_EQ(c.type, CameraType::perspective);
  EXPECT_DOUBLE_EQ(c.yfov, 0.6605925559997559);
  EXPECT_DOUBLE_EQ(c.aspect, 1.5);
  EXPECT_DOUBLE_EQ(c.znear, 1.0);
  EXPECT_DOUBLE_EQ(c.zfar, 10000.0);
  EXPECT_FALSE(s.default_camera);
  // The camera node's matrix times the root's 0.01 scale, scale removed:
  // the eye sits at 0.01 * (400.113, 463.264, -431.078).
  const View v = make_view(s, 0, 0.0, 300, 200);
  const vec3 eye(v.world_from_camera[3]);
  EXPECT_NEAR(eye.x, 4.00113, 1e-5);
  EXPECT_NEAR(eye.y, 4.63264, 1e-5);
  EXPECT_NEAR(eye.z, -4.31078, 1e-5);
  // It looks down its -Z: the third column of the node matrix, negated.
  const vec3 fwd = -vec3(v.world_from_camera[2]);
  EXPECT_NEAR(fwd.x, -0.5364750623703003, 1e-6);
  EXPECT_NEAR(fwd.y, -0.6211478114128113, 1e-6);
  EXPECT_NEAR(fwd.z, 0.571287989616394, 1e-6);
  EXPECT_NEAR(v.tan_half_x / v.tan_half_y, 1.5, 1e-12);
}

TEST(Loader, CamerasModelHasPerspectiveAndOrthographic) {
  const Scene s = load_gltf(source_path("scenes/real/Cameras/glTF/Cameras.gltf"));
  ASSERT_EQ(s.cameras.size(), 2u);
  EXPECT_EQ(s.cameras[0].type, CameraType::perspective);
  EXPECT_DOUBLE_EQ(s.cameras[0].yfov, 0.7);
  EXPECT_DOUBLE_EQ(s.cameras[0].aspect, 1.0);
  EXPECT_DOUBLE_EQ(s.cameras[0].znear, 0.01);
  EXPECT_DOUBLE_EQ(s.cameras[0].zfar, 100.0);
  EXPECT_EQ(s.cameras[1].type, CameraType::orthographic);
  // Rendering the orthographic camera is refused by name.
  try {
    make_view(s, 1, 0.0, 64, 64);
    FAIL() << "orthographic camera accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("orthographic"), std::string::npos) << e.what();
  }
  EXPECT_EQ(find_camera(s, "1"), 1);
  EXPECT_EQ(find_camera(s, "camera0"), 0);
  EXPECT_THROW(find_camera(s, "nope"), Error);
  EXPECT_THROW(find_camera(s, "7"), Error);
}

TEST(Loader, SparseAccessorValuesAreSubstituted) {
  const Scene s = load_gltf(source_path("scenes/real/SimpleSparseAccessor/glTF/SimpleSparseAccessor.gltf"));
  ASSERT_EQ(s.meshes.size(), 1u);
  const auto& p = s.meshes[0].positions;
  ASSERT_EQ(p.size(), 14u);
  // Base values: a 7x2 grid (x = 0..6, y = 0, 1); sparse indices 8, 10, 12
  // replaced by (1, 2, 0), (3, 3, 0), (5, 4, 0).
  EXPECT_EQ(p[7], vec3f(0, 1, 0));
  EXPECT_EQ(p[8], vec3f(1, 2, 0));
  EXPECT_EQ(p[9], vec3f(2, 1, 0));
  EXPECT_EQ(p[10], vec3f(3, 3, 0));
  EXPECT_EQ(p[12], vec3f(5, 4, 0));
  EXPECT_EQ(p[13], vec3f(6, 1, 0));
}

// Rotation of v by the unit quaternion (x, y, z, w), written out (not glm).
vec3 rotate_by(const json& q, const vec3& v) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  const vec3 u(x, y, z);
  return 2.0 * glm::dot(u, v) * u + (w * w - glm::dot(u, u)) * v + 2.0 * w * glm::cross(u, v);
}

TEST(Loader, OrientationTestNodeTransforms) {
  const std::string rel = "scenes/real/OrientationTest/glTF/OrientationTest.gltf";
  const Scene s = load_gltf(source_path(rel));
  const json doc = read_json(rel);
  const std::vector<mat4> world = world_from_nodes(s, 0.0);
  ASSERT_EQ(world.size(), doc["nodes"].size());
  int checked = 0;
  for (size_t i = 0; i < doc["nodes"].size(); ++i) {
    const json& n = doc["nodes"][i];
    if (!n.contains("rotation") || s.nodes[i].parent >= 0) continue;
    const vec3 t = n.contains("translation") ? vec3(n["translation"][0], n["translation"][1], n["translation"][2]) : vec3(0.0);
    const vec3 sc = n.contains("scale") ? vec3(n["scale"][0], n["scale"][1], n["scale"][2]) : vec3(1.0);
    for (const vec3 p : {vec3(1, 0, 0), vec3(0, 1, 0), vec3(0.3, -0.7, 2.0)}) {
      const vec3 expect = rotate_by(n["rotation"], p * sc) + t;
      const vec3 got = transform_point(world[i], p);
      EXPECT_NEAR(glm::length(got - expect), 0.0, 1e-6) << "node " << i << " " << n.value("name", "");
    }
    ++checked;
  }
  EXPECT_GE(checked, 3);
  // Children inherit: each child's world = parent world * local.
  for (size_t i = 0; i < s.nodes.size(); ++i)
    if (s.nodes[i].parent >= 0) {
      const mat4 expect = world[s.nodes[i].parent] * local_transform(s.nodes[i]);
      for (int c = 0; c < 4; ++c) EXPECT_NEAR(glm::length(world[i][c] - expect[c]), 0.0, 1e-12);
    }
}

TEST(Loader, BoxNodeMatrixIsApplied) {
  const Scene s = load_gltf(source_path("scenes/real/Box/glTF/Box.gltf"));
  // Box's root matrix turns +Y up into the file's Z-up: (0,0,1) -> (0,1,0)... read it.
  const json doc = read_json("scenes/real/Box/glTF/Box.gltf");
  const json& m = doc["nodes"][0]["matrix"];
  const std::vector<mat4> world = world_from_nodes(s, 0.0);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_DOUBLE_EQ(world[0][c][r], m[size_t(c * 4 + r)].get<double>());
}

TEST(Loader, TextureTransformIsRead) {
  const std::string rel = "scenes/real/TextureTransformTest/glTF/TextureTransformTest.gltf";
  const Scene s = load_gltf(source_path(rel));
  const json doc = read_json(rel);
  ASSERT_EQ(s.materials.size(), doc["materials"].size());
  int with_tt = 0;
  for (size_t i = 0; i < s.materials.size(); ++i) {
    const json& ti = doc["materials"][i]["pbrMetallicRoughness"]["baseColorTexture"];
    if (!ti.contains("extensions")) continue;
    const json& tt = ti["extensions"]["KHR_texture_transform"];
    const auto& got = s.materials[i].uv_transform;
    if (tt.contains("offset")) { EXPECT_DOUBLE_EQ(got.offset.x, tt["offset"][0].get<double>()) << i; }
    if (tt.contains("scale")) { EXPECT_DOUBLE_EQ(got.scale.y, tt["scale"][1].get<double>()) << i; }
    if (tt.contains("rotation")) { EXPECT_DOUBLE_EQ(got.rotation, tt["rotation"].get<double>()) << i; }
    ++with_tt;
  }
  EXPECT_GE(with_tt, 5);
  ASSERT_FALSE(s.textures.empty());
  EXPECT_GT(s.textures[0].width, 0);
}

TEST(Loader, FoxAnimationsAndSkinAreReported) {
  const Scene s = load_gltf(source_path("scenes/real/Fox/glTF-Binary/Fox.glb"));
  ASSERT_EQ(s.animations.size(), 3u);
  EXPECT_EQ(s.animations[0].name, "Survey");
  EXPECT_NEAR(s.animations[0].end - s.animations[0].start, 3.4166, 1e-3);
  bool skin = false;
  for (const auto& i : s.ignored) skin |= i.find("skin") != std::string::npos;
  EXPECT_TRUE(skin) << "a skin must be reported, not silently dropped";
}

TEST(Loader, DefaultCameraFramesTheBounds) {
  const Scene s = load_gltf(source_path("scenes/real/Box/glTF/Box.gltf"));
  ASSERT_TRUE(s.default_camera);
  ASSERT_EQ(s.cameras.size(), 1u);
  const View v = make_view(s, 0, 0.0, 64, 64);
  // Box spans [-0.5, 0.5]^3: bounding-sphere radius sqrt(3)/2, so the eye
  // is at z = r / sin(yfov/2) on the +Z side of the centre.
  const double r = std::sqrt(3.0) / 2;
  EXPECT_NEAR(v.world_from_camera[3].z, r / std::sin(pi / 8), 1e-12);
  EXPECT_NEAR(v.world_from_camera[3].x, 0.0, 1e-12);
  EXPECT_NEAR(v.yfov, pi / 4, 1e-15);
}

TEST(Loader, MillimetreScaleMillionTriangles) {
  const Scene s = load_gltf(source_path("scenes/real/MetalRoughSpheresNoTextures/glTF/MetalRoughSpheresNoTextures.gltf"));
  EXPECT_EQ(total_triangles(s), json_triangles(read_json("scenes/real/MetalRoughSpheresNoTextures/glTF/MetalRoughSpheresNoTextures.gltf")));
  const Bounds3 b = world_bounds(s, 0.0);
  EXPECT_LT(b.max.x - b.min.x, 0.01);  // millimetre scale survives
}

}  // namespace
}  // namespace sbv
