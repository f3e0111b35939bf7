// `sbv check` as a harness for outside renderers: every method's render,
// rewritten in each depth convention and as a y-flipped, Blender-named
// multi-part EXR, passes with the matching options and fails with each
// wrong one; the camera export reproduces sbv's own rays.
#include <sbv/io/image_io.h>
#include <sbv/app/check.h>
#include <sbv/app/validation.h>
#include <sbv/scene/camera_export.h>
#include <sbv/scene/gltf_load.h>
#include <sbv/splat/splat.h>
#include "test_util.h"
#include <sbv/util/version.h>

#include <cstdlib>
#include <filesystem>

namespace sbv {
namespace {

const int kW = 96, kH = 64;

// A fresh scratch folder per test (ctest runs tests in parallel processes).
std::string dir() {
  static const std::string d = [] {
    return test::temp_dir(std::string("conventions_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  }();
  return d;
}

// The candidate's distance channel rewritten in convention `conv`.
ChannelImage with_depth(const ChannelImage& img, const View& v, const std::string& conv) {
  ChannelImage o = img;
  const int cd = o.channel("distance");
  const mat4 gl = projection_gl(v), zo = projection_zo(v), rz = projection_reversed(v);
  auto ndc = [](const mat4& p, double z) {  // camera-space depth z > 0 to NDC z
    const vec4 c = p * vec4(0.0, 0.0, -z, 1.0);
    return c.z / c.w;
  };
  for (int y = 0; y < o.height; ++y)
    for (int x = 0; x < o.width; ++x) {
      const double d = o.at(x, y, cd);
      const vec3 ray = camera_ray_direction(v, x + 0.5, y + 0.5);
      const double z = std::isinf(d) ? inf : d * -ray.z;  // view depth
      double out = z;
      if (conv == "ndc-gl") out = std::isinf(z) ? 1.0 : ndc(gl, z);
      else if (conv == "ndc-zo") out = std::isinf(z) ? 1.0 : ndc(zo, z);
      else if (conv == "ndc-zo-reversed") out = std::isinf(z) ? 0.0 : ndc(rz, z);
      o.at(x, y, cd) = float(out);
    }
  return o;
}

ChannelImage flipped(const ChannelImage& img) {
  ChannelImage o = img;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (size_t c = 0; c < img.names.size(); ++c) o.at(x, img.height - 1 - y, int(c)) = img.at(x, y, int(c));
  return o;
}

// Channels `names` of img, renamed.
ChannelImage part(const ChannelImage& img, const std::vector<std::pair<const char*, const char*>>& names) {
  ChannelImage o;
  o.width = img.width;
  o.height = img.height;
  for (auto [from, to] : names) o.names.push_back(to);
  o.data.resize(size_t(img.width) * size_t(img.height) * names.size());
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (size_t k = 0; k < names.size(); ++k) o.at(x, y, int(k)) = img.at(x, y, img.channel(names[k].first));
  return o;
}

// Bounds a faithful reading of the file must meet: the plain check's own
// values (up to float rounding of the conversions) and a distance map
// within 1e-4 relative.
ThresholdsFile bounds_of(const nlohmann::json& px) {
  ThresholdsFile t;
  auto add = [&](const char* metric, double bound) {
    Threshold th;
    th.metric = metric;
    th.bound = bound;
    th.reason = "as read directly";
    t.thresholds.push_back(th);
  };
  add("pixel.alpha.max", px["alpha"]["max"].get<double>() * (1 + 1e-6) + 1e-7);
  add("pixel.transmittance.max", px["transmittance"]["max"].get<double>() * (1 + 1e-6) + 1e-7);
  add("pixel.tau.rmse", px["tau"]["rmse"].get<double>() * (1 + 1e-6) + 1e-7);
  add("pixel.distance_rel.max", 1e-4);
  return t;
}

int failed(const nlohmann::json& results, const ThresholdsFile& t) { return summarize(evaluate_gates(results, t)).failed; }

TEST(Conventions, EveryMethodInEveryConventionPassesOnlyWithMatchingOptions) {
  const Scene scene = load_gltf(test::source_path("scenes/duck-smoke/duck-smoke.gltf"));
  const View view = make_view(scene, 0, 0.0, kW, kH);
  for (SplatMethod m : test::all_methods()) {
    SplatOptions so;
    so.method = m;
    const ChannelImage img = render_splat(scene, 0, 0.0, kW, kH, so, nullptr);
    const std::string base = dir() + "/" + m->name;
    write_exr(base + ".exr", img);
    CheckOptions plain;
    plain.files = {base + ".exr"};
    const nlohmann::json direct = run_check(scene, plain).results;
    const ThresholdsFile t = bounds_of(direct["results"]["candidate"]["frames"][0]["pixel"]);
    ASSERT_EQ(failed(direct, t), 0) << m->name;
    ASSERT_GT(direct["results"]["candidate"]["frames"][0]["pixel"]["distance_rel"]["count"].get<double>(), 1000);
    // Each depth convention: passes read as such, fails read as euclidean.
    for (const char* conv : {"view-z", "ndc-gl", "ndc-zo", "ndc-zo-reversed"}) {
      const std::string f = base + "." + conv + ".exr";
      write_exr(f, with_depth(img, view, conv));
      CheckOptions o = plain;
      o.files = {f};
      o.conventions.depth = find_depth_convention(conv);
      EXPECT_EQ(failed(run_check(scene, o).results, t), 0) << m->name << " " << conv;
      o.conventions.depth = find_depth_convention("euclidean");
      EXPECT_GE(failed(run_check(scene, o).results, t), 1) << m->name << " " << conv << " read as euclidean must fail";
    }
    // Blender-style: rows bottom-up, a multi-part file, view-z depth,
    // channels named by pass.
    const std::string bf = base + ".blender.exr";
    const ChannelImage up = flipped(with_depth(img, view, "view-z"));
    write_exr_parts(bf, {{"ViewLayer", part(up, {{"R", "Combined.R"}, {"G", "Combined.G"}, {"B", "Combined.B"}, {"A", "Combined.A"}, {"distance", "Depth.Z"}})},
                         {"sbv", part(up, {{"tau", "tau"}, {"transmittance", "transmittance"}})}});
    CheckOptions o = plain;
    o.files = {bf};
    o.conventions.flip_y = true;
    o.conventions.depth = find_depth_convention("view-z");
    o.conventions.channels = {{"A", "ViewLayer.Combined.A"}, {"distance", "ViewLayer.Depth.Z"}, {"tau", "sbv.tau"},
                              {"transmittance", "sbv.transmittance"}};
    const CheckOutput good = run_check(scene, o);
    EXPECT_EQ(failed(good.results, t), 0) << m->name << " blender";
    EXPECT_EQ(good.results["ignored_channels"].size(), 3u) << good.results["ignored_channels"];  // Combined.R G B
    o.conventions.flip_y = false;
    EXPECT_GE(failed(run_check(scene, o).results, t), 1) << m->name << " blender without --flip-y must fail";
    o.conventions.flip_y = true;
    o.conventions.depth = find_depth_convention("ndc-zo");
    EXPECT_GE(failed(run_check(scene, o).results, t), 1) << m->name << " blender with the wrong depth must fail";
    o.conventions.depth = find_depth_convention("view-z");
    o.conventions.channels.erase("A");
    o.conventions.channels.erase("transmittance");
    EXPECT_THROW(run_check(scene, o), Error) << "no A or transmittance channel without the mapping";
  }
}

TEST(Conventions, EveryModelsDepthReadsBackInEveryConvention) {
  // The exact method's render of every model in scenes/ (each with its own
  // near and far, finite or infinite), its distance rewritten in each
  // convention: the distance gate holds read as such and fails read as
  // euclidean, wherever the view shows a surface.
  int checked = 0;
  for (const std::string& path : test::every_model()) {
    const Scene scene = load_gltf(path);
    const int cam = test::perspective_camera(scene);
    if (cam < 0 || scene.instances.empty()) continue;
    const int w = 48, h = scene.cameras[size_t(cam)].aspect > 0 ? int(std::lround(48 / scene.cameras[size_t(cam)].aspect)) : 32;
    const View view = make_view(scene, cam, 0.0, w, h);
    SplatOptions so;
    so.method = splat_method("spherical-exact");
    const ChannelImage img = render_splat(scene, cam, 0.0, w, h, so, nullptr);
    int surface = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) surface += std::isfinite(img.at(x, y, img.channel("distance")));
    if (surface < 50) continue;
    ++checked;
    ThresholdsFile t;
    Threshold th;
    th.metric = "pixel.distance_rel";
    th.kind = "fraction";
    th.above = 1e-4;
    th.bound = 2.0;  // silhouette pixels, where rasterizer and Embree may pick different triangles
    th.reason = "read back";
    t.thresholds.push_back(th);
    for (const char* conv : {"view-z", "ndc-gl", "ndc-zo", "ndc-zo-reversed"}) {
      const std::string f = dir() + "/model" + std::to_string(checked) + "." + conv + ".exr";
      write_exr(f, with_depth(img, view, conv));
      CheckOptions o;
      o.camera = cam;
      o.files = {f};
      o.fraction = fraction_requests(t);
      o.conventions.depth = find_depth_convention(conv);
      EXPECT_EQ(failed(run_check(scene, o).results, t), 0) << path << " " << conv;
      o.conventions.depth = find_depth_convention("euclidean");
      EXPECT_GE(failed(run_check(scene, o).results, t), 1) << path << " " << conv << " read as euclidean must fail";
    }
  }
  EXPECT_GE(checked, 8);
}

int sbv(const std::string& args) { return test::run_sbv(args); }

TEST(Conventions, TheCommandLineTakesTheSameOptions) {
  // The exact method's Blender-style file passes the default bounds with
  // the flags, and fails (or is refused) without each.
  const Scene scene = load_gltf(test::source_path("scenes/duck-smoke/duck-smoke.gltf"));
  const View view = make_view(scene, 0, 0.0, kW, kH);
  SplatOptions so;
  so.method = splat_method("spherical-exact");
  const ChannelImage up = flipped(with_depth(render_splat(scene, 0, 0.0, kW, kH, so, nullptr), view, "ndc-zo-reversed"));
  const std::string f = dir() + "/cli.blender.exr";
  write_exr_parts(f, {{"ViewLayer", part(up, {{"A", "Combined.A"}, {"distance", "Depth.Z"}})}});
  const std::string scene_path = test::source_path("scenes/duck-smoke/duck-smoke.gltf");
  const std::string ok = "check " + scene_path + " --candidate " + f + " --channel A=ViewLayer.Combined.A --channel distance=ViewLayer.Depth.Z";
  EXPECT_EQ(sbv(ok + " --flip-y --depth ndc-zo-reversed --out " + dir() + "/o1"), 0);
  EXPECT_EQ(sbv(ok + " --depth ndc-zo-reversed --out " + dir() + "/o2"), 2);
  EXPECT_EQ(sbv(ok + " --flip-y --out " + dir() + "/o3"), 2);
  EXPECT_EQ(sbv("check " + scene_path + " --candidate " + f + " --flip-y --depth ndc-zo-reversed --out " + dir() + "/o4"), 4);
  EXPECT_EQ(sbv(ok + " --flip-y --depth ndc-zo-reversd --out " + dir() + "/o5"), 4);
  // The report's pictures exist.
  for (const char* p : {"/o1/reference.png", "/o1/candidate/render.png", "/o1/candidate/alpha_error.png", "/o1/report.html"})
    EXPECT_TRUE(std::filesystem::exists(dir() + p)) << p;
}

TEST(Conventions, SequencesScorePoppingOfAnOutsideRenderer) {
  // sbv render writes render_0000.exr ...; check reads them back as a sequence.
  const std::string scene = test::source_path("scenes/flythrough/flythrough.gltf");
  ASSERT_EQ(sbv("render " + scene + " --size 48x48 --method planar --frames 1.5:1.6:0.02 --out " + dir() + "/seq"), 0);
  const std::string th = test::write_temp("seq.json", R"({"thresholds": [
    {"metric": "popping.score", "kind": "min", "bound": 0.0, "reason": "computed"},
    {"metric": "pixel.alpha.max", "bound": 1, "reason": "computed on every frame"}]})");
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir() + "/seq/render_%04d.exr --frames 1.5:1.6:0.02 --thresholds " + th + " --out " +
                dir() + "/seqc"),
            0);
  const nlohmann::json r = nlohmann::json::parse(read_file(dir() + "/seqc/results.json"));
  EXPECT_EQ(r["results"]["candidate"]["frames"].size(), 6u);
  EXPECT_TRUE(r["results"]["candidate"].contains("popping"));
  EXPECT_EQ(candidate_file("a/f_%04d.exr", 7), "a/f_0007.exr");
  EXPECT_EQ(candidate_file("f%d.exr", 12), "f12.exr");
  EXPECT_THROW(candidate_file("f%s.exr", 1), Error);
}

TEST(Conventions, ClippingOfAnOutsideRendererIsValidatesScore) {
  // A planar render's clipping under check is validate's score on the same
  // image: planar's quads are discs and its coverage-exact render is the
  // same image, so the two must agree to the bit, on every bundled scene.
  // Control: spherical-exact (no seam) scores at rounding under the same check.
  const std::string scene = test::source_path("scenes/ground-clip/ground-clip.gltf");
  ASSERT_EQ(sbv("render " + scene + " --size 48x48 --method planar --out " + dir() + "/clip_planar"), 0);
  ASSERT_EQ(sbv("render " + scene + " --size 48x48 --method spherical-exact --out " + dir() + "/clip_exact"), 0);
  ASSERT_EQ(sbv("validate " + scene + " --size 48x48 --methods planar --metrics clipping --out " + dir() + "/clip_validate"), 0);
  auto score = [&](const std::string& run) {
    const nlohmann::json r = nlohmann::json::parse(read_file(dir() + "/" + run + "/results.json"));
    const auto& res = r["results"].contains("candidate") ? r["results"]["candidate"] : r["results"]["planar"];
    return res["frames"][0]["clipping"]["score"].get<double>();
  };
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir() + "/clip_planar/render.exr --gate 'clipping.score<=0.025' --out " + dir() +
                "/clip_check_planar"),
            2);
  EXPECT_EQ(score("clip_check_planar"), score("clip_validate"));
  EXPECT_GT(score("clip_check_planar"), 0.3);
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir() + "/clip_exact/render.exr --gate 'clipping.score<=0.025' --out " + dir() +
                "/clip_check_exact"),
            0);
  EXPECT_LT(score("clip_check_exact"), 1e-4);
  // Every other bundled scene (surfaces cutting particles or not, a detail
  // texture, many overlapping particles): the same equality, to the bit.
  for (const char* name : {"duck-smoke", "single-sphere", "flythrough", "explosion"}) {
    const std::string other = test::source_path(std::string("scenes/") + name + "/" + name + ".gltf");
    const std::string size = std::string(name) == "duck-smoke" ? "48x32" : "32x32", run = std::string("clip_") + name;
    ASSERT_EQ(sbv("render " + other + " --size " + size + " --method planar --out " + dir() + "/" + run + "_r"), 0) << name;
    ASSERT_EQ(sbv("validate " + other + " --size " + size + " --methods planar --metrics clipping --out " + dir() + "/" + run + "_v"), 0)
        << name;
    ASSERT_NE(sbv("check " + other + " --candidate " + dir() + "/" + run + "_r/render.exr --out " + dir() + "/" + run + "_c"), 4) << name;
    EXPECT_EQ(score(run + "_c"), score(run + "_v")) << name;
  }
}

TEST(Conventions, EveryExrCarriesItsProvenance) {
  const std::string scene = test::source_path("scenes/duck-smoke/duck-smoke.gltf");
  ASSERT_EQ(sbv("reference " + scene + " --size 48x32 --time 0.25 --out " + dir() + "/ref"), 0);
  ASSERT_EQ(sbv("render " + scene + " --size 48x32 --time 0.25 --out " + dir() + "/ren"), 0);
  const Scene s = load_gltf(scene);
  const View v = make_view(s, 0, 0.25, 48, 32);
  for (const char* f : {"/ref/reference.exr", "/ren/render.exr"}) {
    const std::string path = dir() + f;
    EXPECT_EQ(image_attribute(path, "sbv:camera"), "\"camera0\"") << f;
    EXPECT_NE(image_attribute(path, "sbv:options").find("--size 48x32 --time 0.25"), std::string::npos) << f;
    EXPECT_EQ(image_attribute(path, "sbv:options").find("--out"), std::string::npos) << "the output folder never changes an image";
    EXPECT_FALSE(image_attribute(path, "sbv:version").empty());
    EXPECT_EQ(image_attribute(path, "sbv:build"), "\"" + std::string(sbv_build_id()) + "\"") << f;
    EXPECT_EQ(image_attribute(path, "sbv:scene_hash"), "\"" + scene_content_hash(scene) + "\"") << f;
    // worldToCamera: row vectors (p' = p M), so the translation is the last row.
    const std::string w2c = image_attribute(path, "worldToCamera");
    std::vector<double> m;
    for (size_t i = 0; i < w2c.size();) {
      size_t n = 0;
      m.push_back(std::stod(w2c.substr(i), &n));
      i += n;
      while (i < w2c.size() && (w2c[i] == ',' || w2c[i] == ' ')) ++i;
    }
    ASSERT_EQ(m.size(), 16u) << w2c;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(m[size_t(12 + c)], v.camera_from_world[3][c], 1e-5) << f;
    EXPECT_FALSE(image_attribute(path, "worldToNDC").empty());
  }
}

TEST(Conventions, CameraExportReproducesSbvsRays) {
  // For every perspective camera of every model in scenes/ (real models,
  // bundled scenes, synthesized defaults): every pixel centre of each
  // exported projection maps back to the ray sbv traces, NDC
  // (2 (i + 0.5) / W - 1, 1 - 2 (j + 0.5) / H) unprojected.
  int cameras = 0;
  for (const std::string& path : test::every_model()) {
    const Scene scene = load_gltf(path);
    for (size_t cam = 0; cam < scene.cameras.size(); ++cam) {
      if (scene.cameras[cam].type != CameraType::perspective) continue;
      ++cameras;
      const View v = make_view(scene, int(cam), 0.0, kW, kH);
      const nlohmann::json j = camera_json(scene, int(cam), 0.0, kW, kH);
      for (const char* p : {"gl", "zero_to_one", "reversed_z"}) {
        mat4 P(0.0);
        for (int r = 0; r < 4; ++r)
          for (int c = 0; c < 4; ++c) P[c][r] = j["projection"][p][r][c].get<double>();
        const mat4 inv = glm::inverse(P);
        for (auto [i, jj] : {std::pair{0, 0}, {47, 31}, {95, 63}, {10, 50}}) {
          const vec4 ndc((2.0 * (i + 0.5) / kW - 1.0), (1.0 - 2.0 * (jj + 0.5) / kH), 0.5, 1.0);
          vec4 c = inv * ndc;
          const vec3 dir = glm::normalize(vec3(c) / c.w);
          const vec3 sbv_dir = camera_ray_direction(v, i + 0.5, jj + 0.5);
          EXPECT_LT(glm::length(dir - sbv_dir), 1e-9) << path << " camera " << cam << " " << p << " " << i << "," << jj;
        }
      }
      auto z_ndc = [&](const mat4& P, double z) {
        const vec4 c = P * vec4(0, 0, -z, 1);
        return c.z / c.w;
      };
      EXPECT_NEAR(z_ndc(projection_gl(v), v.znear), -1.0, 1e-9) << path;
      EXPECT_NEAR(z_ndc(projection_zo(v), v.znear), 0.0, 1e-9) << path;
      EXPECT_NEAR(z_ndc(projection_reversed(v), v.znear), 1.0, 1e-9) << path;
      EXPECT_EQ(j["synthesized_default"], scene.cameras[cam].node < 0) << path;
    }
  }
  EXPECT_GT(cameras, 15);
  const Scene scene = load_gltf(test::source_path("scenes/duck-smoke/duck-smoke.gltf"));
  const View v = make_view(scene, 0, 0.0, kW, kH);
  const nlohmann::json j = camera_json(scene, 0, 0.0, kW, kH);
  // Near maps to the convention's near value.
  auto z_ndc = [&](const mat4& P, double z) {
    const vec4 c = P * vec4(0, 0, -z, 1);
    return c.z / c.w;
  };
  EXPECT_NEAR(z_ndc(projection_gl(v), v.znear), -1.0, 1e-12);
  EXPECT_NEAR(z_ndc(projection_zo(v), v.znear), 0.0, 1e-12);
  EXPECT_NEAR(z_ndc(projection_reversed(v), v.znear), 1.0, 1e-12);
  EXPECT_EQ(j["synthesized_default"], false);
  // The particle blob: header and one 40-byte record per particle in view.
  const std::string b = particles_blob(scene, 0, 0.0, kW, kH);
  ASSERT_GE(b.size(), 12u);
  EXPECT_EQ(b.substr(0, 4), "SBVP");
  const uint32_t n = uint32_t(uint8_t(b[8])) | uint32_t(uint8_t(b[9])) << 8 | uint32_t(uint8_t(b[10])) << 16 | uint32_t(uint8_t(b[11])) << 24;
  EXPECT_EQ(b.size(), 12u + 40u * n);
  EXPECT_EQ(particles_json(scene, 0, 0.0, kW, kH).size(), n);
}

// Run only by cli.leak_check_is_live in the ASan build, which passes when
// LeakSanitizer reports this leak: the suite's leak options (TLS left out
// of the root set, other libraries' blocks suppressed) still catch one of
// sbv's, in a process that has loaded the image module.
TEST(LeakCheck, DISABLED_ALeakAfterLoadingImagesIsReported) {
  const std::string path = test::scratch_dir() + "/leak.exr";
  const ChannelImage img{4, 4, {"R"}, std::vector<float>(16, 0.5f)};
  write_exr(path, img);
  EXPECT_EQ(read_image(path).width, 4);
  static int* volatile lost;
  lost = new int[64];  // never freed, and the last pointer to it is dropped
  EXPECT_NE(lost, nullptr);
  lost = nullptr;
}

}  // namespace
}  // namespace sbv
