// Hostile input: every file in tests/data/hostile (the reliability cases)
// ends in a located error or a correct result, in both builds; and each
// class behind them (ranges, nesting, non-finite data, URIs outside the
// folder, FIFOs, counts, quadratic graphs, unprintable names) has a test
// of its own on files made here.
#include "gltf_builder.h"
#include <sbv/scene/gltf_load.h>
#include <sbv/scene/gltf_safety.h>
#include <sbv/scene/scene_info.h>
#include <sbv/splat/splat.h>
#include "test_util.h"
#include <sbv/trace/reference.h>

#include <sys/stat.h>

#include <filesystem>

namespace sbv {
namespace {

using nlohmann::json;
using scenes::Builder;

// Loads, renders the reference and the splatting renderer at 16x16; returns
// "" on success or the error text. Any other exception fails the test.
std::string try_everything(const std::string& path, const LoadLimits& limits = {}) {
  try {
    const Scene s = load_gltf(path, limits);
    (void)scene_info(s);
    for (size_t c = 0; c < s.cameras.size(); ++c) {
      if (s.cameras[c].type != CameraType::perspective) continue;
      render_reference(s, int(c), 0.0, 16, 16, ReferenceOptions{}, nullptr);
      render_splat(s, int(c), 0.0, 16, 16, SplatOptions{}, nullptr);
    }
    return "";
  } catch (const Error& e) {
    EXPECT_EQ(e.where().file, path) << "an error must name the file: " << e.what();
    return e.what();
  }
}

std::string hostile(const std::string& name) { return test::source_path("tests/data/hostile/" + name); }

// What each reliability case must end in: "" = loads and renders, else a
// piece of the located error.
struct Case {
  const char* file;
  const char* expect;
};
const Case kCases[] = {
    {"abort_embree_huge_vertex.gltf", "/meshes/0/primitives/0/attributes/POSITION: vertex 8 is not finite or lies beyond"},
    {"crash_deep_extras_100000.gltf", "JSON nests deeper than sbv's limit of 128 levels"},
    {"crash_image_bufferview_offset.glb", "/bufferViews/3/byteLength: needs bytes"},
    {"crash_image_bufferview_offset.gltf", "/bufferViews/0/byteLength: needs bytes"},
    {"crash_texcoord_inf.gltf", "/attributes/TEXCOORD_0: texture coordinate 0 is not finite"},
    {"crash_texcoord_nan.gltf", "/attributes/TEXCOORD_0: texture coordinate 0 is not finite"},
    {"crash_textransform_scale_1e308.gltf", ""},  // finite: loads, samples a valid texel
    {"data_uri_not_base64.gltf", "/buffers/0/uri: a data: URI that is not base64"},
    {"png_header_30000.gltf", "/images/0: its header says 30000x30000 pixels, 3433 MiB decoded, more than sbv's limit of 512 MiB"},
    {"fuzz_glb_length_below_header.glb", "GLB header says 19 bytes, less than the header itself"},
    {"fuzz_leak_placed_vertex_beyond_1e15.gltf", "/meshes/0/primitives/0: vertex 0 placed by node 0 lies beyond 1e17 of the eye"},
    {"exit3_buffer_uri_is_directory.gltf", "/buffers/0/uri: '.' names the scene's folder, not a file"},
    {"mem_accessor_without_bufferview_134M.gltf", "/accessors/0/count: count 134217728 exceeds"},
    {"mem_particles_without_bufferview_134M.gltf", "/accessors/0/count: count 134217728 exceeds"},
    {"right_instance_matrix.gltf", ""},
    {"sec_buffer_etc_passwd.gltf", "/buffers/0/uri: refers to a file outside the scene's folder"},
    {"sec_image_outside_scene_dir.gltf", "/images/0/uri: refers to a file outside the scene's folder"},
    {"sec_size_oracle_etc_shadow.gltf", "/buffers/0/uri: refers to a file outside the scene's folder"},
    {"wrong_instance_matrix.gltf", ""},
    {"xss_names.gltf", ""},
};

TEST(Hostile, EveryReliabilityCaseEndsInALocatedErrorOrAResult) {
  size_t n = 0;
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.file);
    const std::string got = try_everything(hostile(c.file));
    if (*c.expect == '\0') EXPECT_EQ(got, "");
    else EXPECT_NE(got.find(c.expect), std::string::npos) << got;
    ++n;
  }
  // Every file in the folder has a row (a new case cannot go untested).
  size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(test::source_path("tests/data/hostile"))) files += e.is_regular_file();
  EXPECT_EQ(n, files);
}

TEST(Hostile, NoSizeOracleForFilesOutsideTheFolder) {
  const std::string got = try_everything(hostile("sec_size_oracle_etc_shadow.gltf"));
  EXPECT_EQ(got.find("631"), std::string::npos) << got;
  EXPECT_EQ(got.find("got "), std::string::npos) << got;
}

// A scene folder, and a file beside it (outside), for URI tests.
struct Folders {
  std::string root, scene_dir, outside;
  Folders() {
    root = test::temp_dir("hostile");
    scene_dir = root + "/scene";
    std::filesystem::create_directories(scene_dir + "/sub");
    outside = root + "/outside.bin";
    write_file_atomic(outside, std::string(12, '\0'));
    write_file_atomic(scene_dir + "/sub/inside.bin", std::string(12, '\0'));
  }
  ~Folders() {
    std::error_code ec;
    std::filesystem::remove_all(root, ec);
  }
};

// A triangle whose positions live in the external buffer `uri` (12 bytes
// read as one vertex, so the 3 indices all name it: a degenerate triangle).
std::string buffer_scene(const std::string& uri, int byte_length = 12) {
  json d = scenes::new_doc();
  d["buffers"] = {{{"uri", uri}, {"byteLength", byte_length}}};
  d["bufferViews"] = {{{"buffer", 0}, {"byteLength", 12}}};
  d["accessors"] = {{{"bufferView", 0}, {"componentType", 5126}, {"count", 1}, {"type", "VEC3"}, {"min", {0, 0, 0}}, {"max", {0, 0, 0}}}};
  d["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"mode", 0}}}}}};
  d["nodes"] = {{{"mesh", 0}}};
  d["scenes"][0]["nodes"] = {0};
  return d.dump();
}

TEST(Hostile, UrisResolveInsideTheSceneFolderOnly) {
  Folders f;
  const std::string scene = f.scene_dir + "/s.gltf";
  // Inside: loads (a POINTS primitive without _RADIUS is ignored, not an error).
  write_file_atomic(scene, buffer_scene("sub/inside.bin"));
  EXPECT_EQ(try_everything(scene), "");
  // Percent-encoded and plain escapes, absolute paths: refused, located.
  for (const std::string& uri : std::vector<std::string>{"../outside.bin", "sub/../../outside.bin", "%2e%2e/outside.bin", f.outside}) {
    SCOPED_TRACE(uri);
    write_file_atomic(scene, buffer_scene(uri));
    EXPECT_NE(try_everything(scene).find("/buffers/0/uri: refers to a file outside the scene's folder"), std::string::npos);
  }
  // A symbolic link inside that points outside: refused too.
  std::filesystem::create_symlink(f.outside, f.scene_dir + "/link.bin");
  write_file_atomic(scene, buffer_scene("link.bin"));
  EXPECT_NE(try_everything(scene).find("outside the scene's folder"), std::string::npos);
  // --allow-outside-uris: the user's choice.
  LoadLimits allow;
  allow.allow_outside_uris = true;
  write_file_atomic(scene, buffer_scene("../outside.bin"));
  EXPECT_EQ(try_everything(scene, allow), "");
  // Inside, but shorter than byteLength: located, with the size (no secret).
  write_file_atomic(scene, buffer_scene("sub/inside.bin", 64));
  EXPECT_NE(try_everything(scene).find("/buffers/0/byteLength: is 64 but 'sub/inside.bin' holds 12 bytes"), std::string::npos);
  // Missing: located.
  write_file_atomic(scene, buffer_scene("sub/nope.bin"));
  EXPECT_NE(try_everything(scene).find("/buffers/0/uri: 'sub/nope.bin' no such file"), std::string::npos);
}

TEST(Hostile, AFifoIsRefusedWithoutBlocking) {
  Folders f;
  const std::string fifo = f.scene_dir + "/pipe.bin";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string scene = f.scene_dir + "/s.gltf";
  write_file_atomic(scene, buffer_scene("pipe.bin"));
  EXPECT_NE(try_everything(scene).find("is not a regular file"), std::string::npos);
  // The scene file itself a FIFO: refused as well.
  const std::string fifo2 = f.scene_dir + "/scene.gltf";
  ASSERT_EQ(::mkfifo(fifo2.c_str(), 0600), 0);
  EXPECT_NE(try_everything(fifo2).find("is not a regular file"), std::string::npos);
}

TEST(Hostile, ZeroFilledAccessorsAreBounded) {
  for (const auto& [count, sparse, ok] : {std::tuple{1000, 0, true}, std::tuple{(1 << 20) + 1, 0, false}}) {
    json d = scenes::new_doc();
    d["accessors"] = {{{"componentType", 5126}, {"count", count}, {"type", "VEC3"}}};
    d["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"mode", 0}}}}}};
    d["nodes"] = {{{"mesh", 0}}};
    d["scenes"][0]["nodes"] = {0};
    (void)sparse;
    const std::string got = try_everything(test::write_temp("zeros.gltf", d.dump()));
    if (ok) EXPECT_EQ(got, "");
    else EXPECT_NE(got.find("/accessors/0/count: count 1048577 without a bufferView exceeds"), std::string::npos) << got;
  }
}

TEST(Hostile, NodeGraphsAreCheckedInLinearTimeAndBounded) {
  // A chain of 100000 nested nodes loads (the cycle check is linear).
  {
    json d = scenes::new_doc();
    const int n = 100000;
    d["nodes"] = json::array();
    for (int i = 0; i < n; ++i) d["nodes"].push_back(i + 1 < n ? json{{"children", {i + 1}}} : json::object());
    d["scenes"][0]["nodes"] = {0};
    LoadLimits deep;
    deep.max_json_depth = 128;
    const Scene s = load_gltf(test::write_temp("chain.gltf", d.dump()), deep);
    EXPECT_EQ(s.nodes.size(), size_t(n));
  }
  // A cycle: located.
  {
    json d = scenes::new_doc();
    d["nodes"] = {{{"children", {1}}}, {{"children", {2}}}, {{"children", {1}}}};
    d["scenes"][0]["nodes"] = json::array();
    EXPECT_NE(try_everything(test::write_temp("cycle3.gltf", d.dump())).find("/nodes/"), std::string::npos);
  }
  // One root listed twice: located, before any work per listing.
  {
    json d = scenes::new_doc();
    d["nodes"] = {json::object()};
    d["scenes"][0]["nodes"] = {0, 0};
    EXPECT_NE(try_everything(test::write_temp("twice.gltf", d.dump())).find("/scenes/0/nodes/1: node 0 is listed twice"),
              std::string::npos);
  }
  // More instances than the limit (one triangle mesh placed by many nodes).
  {
    LoadLimits small;
    small.max_instances = 3;
    json d = json::parse(read_file(test::source_path("scenes/ground-clip/ground-clip.gltf")));
    for (int i = 0; i < 4; ++i) d["nodes"].push_back({{"mesh", 0}});
    const std::string got = try_everything(test::write_temp("instances.gltf", d.dump()), small);
    EXPECT_NE(got.find("mesh instances (primitives placed by nodes) exceed sbv's limit of 3"), std::string::npos) << got;
  }
  // More nodes than the documented limit: refused up front.
  {
    LoadLimits small;
    small.max_nodes = 10;
    json d = scenes::new_doc();
    d["nodes"] = json::array();
    for (int i = 0; i < 11; ++i) d["nodes"].push_back(json::object());
    const std::string got = try_everything(test::write_temp("many.gltf", d.dump()), small);
    EXPECT_NE(got.find("/nodes: 11 nodes exceed sbv's limit of 10"), std::string::npos) << got;
  }
}

// A wrong type or a missing property anywhere tinygltf reads it is named by
// its JSON pointer (tinygltf's own messages say only what, not where).
TEST(Hostile, WrongShapesAreLocated) {
  const json base = json::parse(read_file(test::source_path("scenes/single-sphere/single-sphere.gltf")));
  struct Mutation {
    const char* pointer;
    json value;  // null: remove the property
    const char* expect;
  };
  const Mutation cases[] = {
      {"/accessors/0/componentType", nullptr, "/accessors/0/componentType: missing (required)"},
      {"/accessors/0/componentType", 4294967296.0, "/accessors/0/componentType: expected a non-negative integer"},
      {"/accessors/0/type", 3, "/accessors/0/type: expected a string"},
      {"/accessors/0/type", "VEC5", "/accessors/0/type: expected SCALAR"},
      {"/nodes/0", 5, "/nodes/0: expected an object"},
      {"/nodes/0/translation", json::array({1, 2}), "/nodes/0/translation: expected 3 numbers, got 2"},
      {"/nodes/0/children", json::array({-1}), "/nodes/0/children/0: expected a non-negative integer"},
      {"/cameras/0/perspective/yfov", "wide", "/cameras/0/perspective/yfov: expected a number"},
      {"/meshes/0/primitives", json::array(), "/meshes/0/primitives: expected at least one primitive"},
      {"/meshes/0/primitives/0/attributes/POSITION", "zero", "/meshes/0/primitives/0/attributes/POSITION: expected an accessor index"},
      {"/asset/version", nullptr, "/asset/version: missing (required)"},
      {"/cameras/0/type", "fisheye", "/cameras/0/type: expected \"perspective\" or \"orthographic\""},
      {"/cameras/0/perspective", nullptr, "/cameras/0/perspective: missing (required by type \"perspective\")"},
  };
  for (const Mutation& m : cases) {
    SCOPED_TRACE(m.pointer);
    json d = base;
    const json::json_pointer ptr(m.pointer);
    if (m.value.is_null()) d[ptr.parent_pointer()].erase(ptr.back());
    else d[ptr] = m.value;
    const std::string got = try_everything(test::write_temp("shape.gltf", d.dump()));
    EXPECT_NE(got.find(m.expect), std::string::npos) << got;
  }
}

TEST(Hostile, RequiredCompressionIsNamed) {
  json d = scenes::new_doc();
  d["extensionsUsed"] = {"KHR_draco_mesh_compression"};
  d["extensionsRequired"] = {"KHR_draco_mesh_compression"};
  const std::string got = try_everything(test::write_temp("draco.gltf", d.dump()));
  EXPECT_NE(got.find("/extensionsRequired/0: required extension KHR_draco_mesh_compression (mesh compression) is not supported"),
            std::string::npos)
      << got;
}

TEST(Hostile, NumbersArePrintedAsGivenAndNamesEscaped) {
  json d = scenes::new_doc();
  d["extensionsUsed"] = {"KHR_lights_punctual"};
  d["extensions"]["KHR_lights_punctual"]["lights"] = {{{"type", "directional"}}};
  d["nodes"] = {{{"extensions", {{"KHR_lights_punctual", {{"light", 1e300}}}}}}};
  d["scenes"][0]["nodes"] = {0};
  const std::string got = try_everything(test::write_temp("light1e300.gltf", d.dump()));
  EXPECT_NE(got.find("light 1.0000000000000001e+300 does not exist"), std::string::npos) << got;
  EXPECT_EQ(got.find("-2147483648"), std::string::npos) << got;
  EXPECT_EQ(printable("a\x1b[31mb\nc"), "a\\x1b[31mb\\x0ac");
}

// Non-finite data inside ranges that are otherwise valid: located errors,
// never texel indices or NaN rays.
TEST(Hostile, TextureLookupIsTotal) {
  // A texture transform scale of 1e308 makes uv * size infinite: texel 0.
  const Scene s = load_gltf(hostile("crash_textransform_scale_1e308.gltf"));
  const ChannelImage ref = render_reference(s, 0, 0.0, 8, 8, ReferenceOptions{}, nullptr);
  for (float v : ref.data) EXPECT_FALSE(std::isnan(v));
}

}  // namespace
}  // namespace sbv
