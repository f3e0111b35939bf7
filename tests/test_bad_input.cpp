// Every kind of bad input raises sbv::Error naming the file and the JSON
// pointer of the offending value. Each case starts from a valid file
// (checked first) and breaks one thing.
#include "gltf_builder.h"
#include "png.h"
#include <sbv/scene/animation.h>
#include <sbv/scene/camera.h>
#include <sbv/scene/gltf_load.h>
#include "test_util.h"

#include <cstring>
#include <functional>
#include <limits>

namespace sbv {
namespace {

using scenes::Builder;
using scenes::json;

// Accessors: 0 quad POSITION, 1 NORMAL, 2 indices; 3 particle POSITION,
// 4 _SBV_RADIUS, 5 _SBV_DENSITY, 6 _SBV_ALBEDO. Meshes: 0 quad, 1 particles.
// Nodes: 0 quad, 1 particles, 2 camera. Buffer views match accessors.
std::string make_file(const std::function<void(Builder&)>& breakit) {
  Builder b(scenes::new_doc());
  const int mat = b.add_material("m", vec3(0.5));
  const int quad = b.add_quad("quad", vec3(0.0), vec3(1, 0, 0), vec3(0, 1, 0), mat);
  b.add_node({{"name", "quad"}, {"mesh", quad}});
  Builder::Particles ps{{vec3(0, 0, 1), vec3(1, 0, 1), vec3(0, 1, 1)}, {0.5, 0.5, 0.5}, {1.0, 1.0, 1.0}, {0.2, 0.3, 0.4}, {}, {}, {}};
  const int m = b.add_particles("ps", "smoke", 0.0, ps);
  b.add_node({{"name", "ps"}, {"mesh", m}});
  const int cam = b.add_camera("cam", 0.8, 1.0, 0.1, 0.0);
  b.add_node({{"name", "cam"}, {"translation", {0, 0, 5}}, {"camera", cam}});
  breakit(b);
  return b.finish();
}

void put_float(Builder& b, int view, size_t element, float v) {
  const size_t off = b.doc["bufferViews"][view]["byteOffset"].get<size_t>() + element * 4;
  std::memcpy(&b.bin[off], &v, 4);
}

// Loads the broken file; expects an Error at `path` whose message holds `words`.
void expect_error(const std::string& name, const std::function<void(Builder&)>& breakit, const std::string& path,
                  const std::string& words = "") {
  const std::string file = test::write_temp(name + ".gltf", make_file(breakit));
  try {
    load_gltf(file);
    ADD_FAILURE() << name << ": loaded without error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where().file, file) << name;
    EXPECT_EQ(e.where().path, path) << name << ": " << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << name << ": " << e.what();
  }
}

TEST(BadInput, TheUnbrokenFileLoads) {
  const Scene s = load_gltf(test::write_temp("good.gltf", make_file([](Builder&) {})));
  EXPECT_EQ(s.particles.size(), 1u);
  EXPECT_EQ(s.particles[0].albedo[2], float(0.4));
  EXPECT_EQ(s.instances.size(), 1u);
}

TEST(BadInput, ShortBuffer) {
  expect_error("short_view", [](Builder& b) { b.doc["bufferViews"][3]["byteLength"] = 1 << 20; }, "/bufferViews/3/byteLength",
               "holds");
}

TEST(BadInput, AccessorCountBeyondItsView) {
  expect_error("count", [](Builder& b) { b.doc["accessors"][4]["count"] = 4; }, "/accessors/4/count", "bufferView 4");
}

TEST(BadInput, HugeCountIsRefusedBeforeAllocating) {
  expect_error("huge", [](Builder& b) { b.doc["accessors"][0]["count"] = 1ull << 40; }, "/accessors/0/count", "limit");
}

TEST(BadInput, IndexOutOfRange) {
  expect_error("index", [](Builder& b) {
    const size_t off = b.doc["bufferViews"][2]["byteOffset"].get<size_t>() + 4;  // second index
    const uint32_t bad = 99;
    std::memcpy(&b.bin[off], &bad, 4);
  }, "/accessors/2", "index 99");
}

TEST(BadInput, NonFinitePosition) {
  expect_error("nan", [](Builder& b) { put_float(b, 3, 4, std::numeric_limits<float>::quiet_NaN()); },
               "/meshes/1/primitives/0/attributes/POSITION", "particle 1");
  expect_error("inf_mesh", [](Builder& b) { put_float(b, 0, 0, std::numeric_limits<float>::infinity()); },
               "/meshes/0/primitives/0/attributes/POSITION", "vertex 0");
}

TEST(BadInput, RadiusDensityAlbedoOutOfRange) {
  expect_error("radius0", [](Builder& b) { put_float(b, 4, 2, 0.0f); }, "/meshes/1/primitives/0/attributes/_SBV_RADIUS", "particle 2");
  expect_error("radiusneg", [](Builder& b) { put_float(b, 4, 0, -1.0f); }, "/meshes/1/primitives/0/attributes/_SBV_RADIUS", "> 0");
  expect_error("radiusinf", [](Builder& b) { put_float(b, 4, 0, std::numeric_limits<float>::infinity()); },
               "/meshes/1/primitives/0/attributes/_SBV_RADIUS");
  expect_error("density", [](Builder& b) { put_float(b, 5, 1, -0.5f); }, "/meshes/1/primitives/0/attributes/_SBV_DENSITY", ">= 0");
  expect_error("albedo", [](Builder& b) { put_float(b, 6, 0, 1.5f); }, "/meshes/1/primitives/0/attributes/_SBV_ALBEDO", "[0, 1]");
}

TEST(BadInput, UnknownOrMissingParticleKind) {
  expect_error("kind", [](Builder& b) { b.doc["meshes"][1]["primitives"][0]["extensions"]["SBV_particles"]["kind"] = "plasma"; },
               "/meshes/1/primitives/0/extensions/SBV_particles/kind", "plasma");
  expect_error("nokind", [](Builder& b) { b.doc["meshes"][1]["primitives"][0]["extensions"]["SBV_particles"].erase("kind"); },
               "/meshes/1/primitives/0/extensions/SBV_particles/kind");
  expect_error("g", [](Builder& b) { b.doc["meshes"][1]["primitives"][0]["extensions"]["SBV_particles"]["g"] = 1.0; },
               "/meshes/1/primitives/0/extensions/SBV_particles/g");
}

TEST(BadInput, ParticleParametersInEitherForm) {
  // The extension's value must be an object.
  expect_error("ext_not_object", [](Builder& b) { b.doc["meshes"][1]["primitives"][0]["extensions"]["SBV_particles"] = 3; },
               "/meshes/1/primitives/0/extensions/SBV_particles", "object");
  // The deprecated extras form: errors point into extras and at its names.
  auto to_extras = [](Builder& b) { ASSERT_TRUE(test::particles_to_extras_form(b.doc["meshes"][1]["primitives"][0])); };
  expect_error("extras_kind", [&](Builder& b) {
    to_extras(b);
    b.doc["meshes"][1]["primitives"][0]["extras"]["kind"] = "plasma";
  }, "/meshes/1/primitives/0/extras/kind", "plasma");
  expect_error("extras_radius", [&](Builder& b) {
    to_extras(b);
    put_float(b, 4, 2, 0.0f);
  }, "/meshes/1/primitives/0/attributes/_RADIUS", "particle 2");
  // The extension's attributes are its own: a plain _RADIUS beside the
  // extension is not its radius.
  expect_error("ext_plain_names", [&](Builder& b) {
    to_extras(b);
    json& prim = b.doc["meshes"][1]["primitives"][0];
    prim["extensions"]["SBV_particles"] = prim["extras"];
  }, "/meshes/1/primitives/0/attributes", "_SBV_RADIUS");
}

TEST(BadInput, FireNeedsTemperature) {
  expect_error("fire", [](Builder& b) { b.doc["meshes"][1]["primitives"][0]["extensions"]["SBV_particles"]["kind"] = "fire"; },
               "/meshes/1/primitives/0/attributes", "_SBV_TEMPERATURE");
}

// A detail texture on the particles: a 4-frame 8 x 2 atlas (data URI) and
// per-particle _SBV_DETAIL; each test breaks one part of it.
void add_detail(Builder& b, int width = 8) {
  std::vector<uint8_t> grey(size_t(width) * 2, 128);
  b.doc["images"] = {{{"uri", "data:image/png;base64," + scenes::base64(scenes::png_grey8(width, 2, grey))}}};
  auto& prim = b.doc["meshes"][1]["primitives"][0];
  prim["extensions"]["SBV_particles"]["detail"] = {{"image", 0}, {"frames", 4}, {"fps", 2.0}};
  prim["attributes"]["_SBV_DETAIL"] = b.add_floats({0.1f, 0.2f, 0.0f, 0.3f, 0.4f, 1.0f, 0.5f, 0.6f, 2.0f}, 3);
}

TEST(BadInput, DetailTexturesSayWhatIsWrong) {
  const Scene good = load_gltf(test::write_temp("detail_good.gltf", make_file([](Builder& b) { add_detail(b); })));
  ASSERT_EQ(good.details.size(), 1u);
  EXPECT_EQ(good.details[0].width, 2);
  EXPECT_EQ(good.details[0].frames, 4);
  EXPECT_EQ(good.particles[0].detail.texture, 0);
  EXPECT_EQ(good.particles[0].detail_at[2], vec3(0.5f, 0.6f, 2.0f));
  EXPECT_NEAR(good.details[0].at(3, 1, 1), 128.0 / 255.0, 1e-7);
  const std::string prim = "/meshes/1/primitives/0";
  expect_error("detail_noattr", [](Builder& b) {
    add_detail(b);
    b.doc["meshes"][1]["primitives"][0]["attributes"].erase("_SBV_DETAIL");
  }, prim + "/attributes", "_SBV_DETAIL");
  expect_error("detail_noextras", [](Builder& b) {
    add_detail(b);
    b.doc["meshes"][1]["primitives"][0]["extensions"]["SBV_particles"].erase("detail");
  }, prim + "/attributes/_SBV_DETAIL", "SBV_particles.detail");
  expect_error("detail_image", [](Builder& b) {
    add_detail(b);
    b.doc["meshes"][1]["primitives"][0]["extensions"]["SBV_particles"]["detail"]["image"] = 3;
  }, prim + "/extensions/SBV_particles/detail/image", "image");
  expect_error("detail_frames", [](Builder& b) {
    add_detail(b, 9);
    (void)b;
  }, "/images/0", "divisible");
  expect_error("detail_t1", [](Builder& b) {
    add_detail(b);
    b.doc["meshes"][1]["primitives"][0]["extensions"]["SBV_particles"]["detail"]["T1"] = 500.0;
  }, prim + "/extensions/SBV_particles/detail/T1", "fire");
  expect_error("detail_amplitude", [](Builder& b) {
    add_detail(b);
    b.doc["meshes"][1]["primitives"][0]["extensions"]["SBV_particles"]["detail"]["amplitude"] = 2.0;
  }, prim + "/extensions/SBV_particles/detail/amplitude", "[0, 1]");
  expect_error("detail_count", [](Builder& b) {
    add_detail(b);
    b.doc["meshes"][1]["primitives"][0]["attributes"]["_SBV_DETAIL"] = b.add_floats({0.1f, 0.2f, 0.0f}, 3);
  }, prim + "/attributes/_SBV_DETAIL", "POSITION has 3");
  // An image that does not decode fails the file (the glTF reader's
  // message names the image).
  expect_error("detail_bad_image", [](Builder& b) {
    add_detail(b);
    b.doc["images"][0]["uri"] = "data:image/png;base64,AAAA";
  }, "/images/0", "STB cannot decode");
}

TEST(BadInput, UnsupportedRequiredExtension) {
  expect_error("ext", [](Builder& b) {
    b.doc["extensionsUsed"] = {"KHR_draco_mesh_compression"};
    b.doc["extensionsRequired"] = {"KHR_draco_mesh_compression"};
  }, "/extensionsRequired/0", "KHR_draco_mesh_compression");
}

TEST(BadInput, CameraIndexThatDoesNotExist) {
  expect_error("camera", [](Builder& b) { b.doc["nodes"][2]["camera"] = 5; }, "/nodes/2/camera", "does not exist");
}

TEST(BadInput, SparseIndexOutOfRange) {
  expect_error("sparse", [](Builder& b) {
    const std::vector<uint32_t> idx = {7};
    const std::vector<float> val = {1.0f};
    const int iv = b.add_view(idx.data(), 4, 0), vv = b.add_view(val.data(), 4, 0);
    b.doc["accessors"][4]["sparse"] = {{"count", 1}, {"indices", {{"bufferView", iv}, {"componentType", 5125}}},
                                       {"values", {{"bufferView", vv}}}};
  }, "/accessors/4/sparse/indices", "index 7");
}

TEST(BadInput, CycleInTheNodeHierarchy) {
  expect_error("cycle", [](Builder& b) {
    b.doc["nodes"][0]["children"] = {1};
    b.doc["nodes"][1]["children"] = {0};
    b.doc["scenes"][0]["nodes"] = {2};
  }, "/nodes/0", "cycle");
}

TEST(BadInput, AnimationOutputCountMismatch) {
  expect_error("anim", [](Builder& b) {
    const int in = b.add_floats({0, 1, 2}, 1, 0), out = b.add_floats({0, 0, 0, 1, 1, 1}, 3, 0);
    b.doc["animations"].push_back({{"samplers", {{{"input", in}, {"output", out}}}},
                                   {"channels", {{{"sampler", 0}, {"target", {{"node", 2}, {"path", "translation"}}}}}}});
  }, "/accessors/8/count", "3 keys");
}

// A morph target on the particles (accessor 7: _SBV_RADIUS deltas, 3 values),
// its weight animated on node 1; each case breaks one part of it.
void add_morph(Builder& b) {
  auto& prim = b.doc["meshes"][1]["primitives"][0];
  prim["targets"] = {{{"_SBV_RADIUS", b.add_floats({0.1f, 0.2f, 0.3f}, 1)}}};
}

TEST(BadInput, MorphTargetsSayWhatIsWrong) {
  const Scene good = load_gltf(test::write_temp("morph_good.gltf", make_file(add_morph)));
  ASSERT_EQ(good.particles[0].targets.size(), 1u);
  EXPECT_EQ(good.nodes[1].weights, std::vector<double>{0.0});  // no weights given: 0 per target
  expect_error("morph_count", [](Builder& b) {
    add_morph(b);
    b.doc["meshes"][1]["primitives"][0]["targets"][0]["_SBV_DENSITY"] = b.add_floats({1.0f, 2.0f}, 1);
  }, "/meshes/1/primitives/0/targets/0/_SBV_DENSITY", "has 2 values but POSITION has 3");
  expect_error("morph_nan", [](Builder& b) {
    add_morph(b);
    put_float(b, 7, 1, std::numeric_limits<float>::quiet_NaN());
  }, "/meshes/1/primitives/0/targets/0/_SBV_RADIUS", "particle 1 has a non-finite delta");
  expect_error("morph_temperature", [](Builder& b) {
    add_morph(b);
    b.doc["meshes"][1]["primitives"][0]["targets"][0]["_SBV_TEMPERATURE"] = b.add_floats({1.0f, 2.0f, 3.0f}, 1);
  }, "/meshes/1/primitives/0/targets/0/_SBV_TEMPERATURE", "needs the primitive's _SBV_TEMPERATURE");
  expect_error("morph_weights", [](Builder& b) {
    add_morph(b);
    b.doc["nodes"][1]["weights"] = {0.5, 0.5};
  }, "/nodes/1/weights", "2 weights for 1 morph targets");
  expect_error("morph_mesh_weights", [](Builder& b) {
    add_morph(b);
    b.doc["meshes"][1]["weights"] = {0.1, 0.2, 0.3};
  }, "/meshes/1/weights", "3 weights for 1 morph targets");
  expect_error("morph_no_targets", [](Builder& b) {
    const int in = b.add_floats({0, 1}, 1, 0), out = b.add_floats({0, 1}, 1, 0);
    b.doc["animations"].push_back({{"samplers", {{{"input", in}, {"output", out}}}},
                                   {"channels", {{{"sampler", 0}, {"target", {{"node", 1}, {"path", "weights"}}}}}}});
  }, "/animations/0/channels/0/target/node", "no morph targets");
  expect_error("morph_keys", [](Builder& b) {
    add_morph(b);
    const int in = b.add_floats({0, 1}, 1, 0), out = b.add_floats({0, 1, 2}, 1, 0);
    b.doc["animations"].push_back({{"samplers", {{{"input", in}, {"output", out}}}},
                                   {"channels", {{{"sampler", 0}, {"target", {{"node", 1}, {"path", "weights"}}}}}}});
  }, "/accessors/9/count", "2 keys of 1 morph weights");
}

TEST(BadInput, NotGltfAndMissingFile) {
  const std::string junk = test::write_temp("junk.gltf", "{ this is not json");
  EXPECT_THROW(load_gltf(junk), Error);
  try {
    load_gltf("/nonexistent/x.gltf");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.where().file, "/nonexistent/x.gltf");
  }
  const std::string v1 = test::write_temp("v1.gltf", R"({"asset": {"version": "1.0"}})");
  EXPECT_THROW(load_gltf(v1), Error);
}

TEST(BadInput, LinesAreReportedNotDropped) {
  const Scene s = load_gltf(test::write_temp("lines.gltf", make_file([](Builder& b) {
    b.doc["meshes"][0]["primitives"][0]["mode"] = 1;
  })));
  EXPECT_TRUE(s.instances.empty());
  bool reported = false;
  for (const auto& i : s.ignored) reported |= i.find("/meshes/0/primitives/0: LINES") == 0;
  EXPECT_TRUE(reported);
}

TEST(Loader, StripsFansNormalisedAttributesAndMirrors) {
  // One strip of 4 vertices (2 triangles), one fan of 5 (3 triangles), a
  // TEXCOORD_0 of normalised unsigned bytes, and the fan's node mirrored.
  Builder b(scenes::new_doc());
  const int pos = b.add_floats({0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 2, 1, 0}, 3);
  const std::vector<uint8_t> uv = {0, 255, 128, 64, 255, 0, 0, 0, 51, 204};
  const int view = b.add_view(uv.data(), uv.size(), 34962);
  b.doc["accessors"].push_back({{"bufferView", view}, {"componentType", 5121}, {"normalized", true}, {"count", 5}, {"type", "VEC2"}});
  const int tc = int(b.doc["accessors"].size()) - 1;
  b.doc["meshes"].push_back({{"primitives", {{{"attributes", {{"POSITION", pos}, {"TEXCOORD_0", tc}}}, {"mode", 5}}}}});
  b.doc["meshes"].push_back({{"primitives", {{{"attributes", {{"POSITION", pos}}}, {"mode", 6}}}}});
  b.add_node({{"name", "strip"}, {"mesh", 0}});
  b.add_node({{"name", "fan"}, {"mesh", 1}, {"scale", {-1.0, 1.0, 1.0}}});
  const Scene s = load_gltf(test::write_temp("strips.gltf", b.finish()));
  ASSERT_EQ(s.meshes.size(), 2u);
  // Strip: (0 1 2), then (2 1 3) with the winding of the first kept.
  EXPECT_EQ(s.meshes[0].indices, (std::vector<uint32_t>{0, 1, 2, 2, 1, 3, 2, 3, 4}));
  EXPECT_EQ(s.meshes[1].indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 3, 4}));
  EXPECT_FLOAT_EQ(s.meshes[0].texcoords0[0].y, 1.0f);
  EXPECT_FLOAT_EQ(s.meshes[0].texcoords0[1].x, 128.0f / 255.0f);
  EXPECT_FLOAT_EQ(s.meshes[0].texcoords0[4].y, 0.8f);
  const std::vector<mat4> world = world_from_nodes(s, 0.0);
  EXPECT_LT(linear_det(world[size_t(s.instances[1].node)]), 0.0);  // mirrored: winding flips
}

TEST(BadInput, TruncatedGlb) {
  std::string glb = read_file(test::source_path("scenes/real/Box/glTF-Binary/Box.glb"));
  const std::string cut = test::write_temp("cut.glb", glb.substr(0, glb.size() / 2));
  EXPECT_THROW(load_gltf(cut), Error);
}

}  // namespace
}  // namespace sbv
