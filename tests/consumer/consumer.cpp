// An outside renderer's test, written against the installed sbv package:
// render the exact reference of a scene, render one candidate (here sbv's
// own splatting renderer, written to an EXR and read back as another
// renderer's output would be), compare its alpha, and see a bad scene
// refused with its location.
//
// Usage: sbv_consumer SCENE OUT_DIR
// Prints one "key value" line per figure; exits 0 when every check holds.
#include <scene/scene.h>  // the consumer's own (hostile/), not sbv's
#include <sbv/sbv.h>
#include <sbv/util/data_dir.h>

#include <glm/glm.hpp>

#include <cstdio>
#include <fstream>
#include <string>

namespace {

int failures = 0;

void expect(bool ok, const std::string& what) {
  std::printf("%s %s\n", ok ? "ok" : "FAILED", what.c_str());
  if (!ok) ++failures;
}

// The max |A - A_ref| of `method`'s render of `scene`, through an EXR.
double alpha_error(const sbv::Scene& scene, const sbv::ChannelImage& ref, const std::string& method, const std::string& out) {
  sbv::SplatOptions opt;
  opt.method = sbv::splat_method(method);
  const sbv::ChannelImage img = sbv::render_splat(scene, 0, 0.0, ref.width, ref.height, opt, nullptr);
  const std::string file = out + "/" + method + ".exr";
  sbv::write_exr(file, img);
  const sbv::ChannelImage back = sbv::read_image(file);
  const sbv::ErrorStats e = sbv::error_stats(sbv::channel_error(back, "A", ref, "A"));
  std::printf("%s.alpha.max %.9g\n", method.c_str(), e.max);
  return e.max;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: sbv_consumer SCENE|BUNDLED_NAME OUT_DIR\n");
    return 2;
  }
  const std::string out = argv[2];
  // The consumer's own types and GLM configuration live beside sbv's.
  const consumer::Scene mine;
  glm::vec4 colour(0.25f, 0.5f, 0.75f, 1.0f);
  colour.r *= 2.0f;
  expect(mine.mine == 42 && colour.r == 0.5f && colour.a == 1.0f, "the consumer's own scene/scene.h and GLM's .r .a");
  try {
    std::printf("sbv %s\n", sbv::sbv_version());
    // A file, or a bundled scene found in the installed share/sbv.
    const std::string arg = argv[1];
    const std::string scene_file = arg.find('/') == std::string::npos ? sbv::bundled_scene(arg) : arg;
    std::printf("scene %s\ndata_dir %s\n", scene_file.c_str(), sbv::data_dir().c_str());
    const sbv::Scene scene = sbv::load_gltf(scene_file);
    sbv::ReferenceStats stats;
    const sbv::ChannelImage ref = sbv::render_reference(scene, 0, 0.0, 64, 64, sbv::ReferenceOptions{}, &stats);
    std::printf("reference.rays %llu\n", static_cast<unsigned long long>(stats.rays));
    expect(ref.channel("A") >= 0 && ref.channel("distance") >= 0, "the reference has A and distance");
    // The exact fragment agrees with the reference to float rounding; the
    // planar billboard's clipping seam is a large error (the comparison
    // can fail).
    expect(alpha_error(scene, ref, "spherical-exact", out) < 1e-3, "spherical-exact matches the reference");
    expect(alpha_error(scene, ref, "planar", out) > 0.1, "planar shows its seam");
    // sbv check on candidates in memory, gated by its default bounds: the
    // reference's own alpha passes, planar's fails with diagnoses tried.
    sbv::ChannelImage alpha;
    alpha.width = ref.width;
    alpha.height = ref.height;
    alpha.names = {"A"};
    for (int y = 0; y < ref.height; ++y)
      for (int x = 0; x < ref.width; ++x) alpha.data.push_back(ref.at(x, y, ref.channel("A")));
    sbv::CheckOptions check;
    check.images = {alpha};
    expect(sbv::run_check(scene, check).passed, "run_check passes the reference's alpha");
    sbv::SplatOptions planar;
    planar.method = sbv::splat_method("planar");
    check.images = {sbv::render_splat(scene, 0, 0.0, ref.width, ref.height, planar, nullptr)};
    check.diagnose = true;
    const sbv::CheckOutput bad = sbv::run_check(scene, check);
    expect(!bad.passed && bad.results.contains("diagnoses"), "run_check fails planar's render and tries the slips");
    std::printf("image_module %s\n", sbv::image_module_path().c_str());
  } catch (const sbv::Error& e) {
    std::fprintf(stderr, "unexpected error: %s\n", e.what());
    return 1;
  }
  // A node that names a mesh the file does not have: refused, located.
  const std::string bad = out + "/bad.gltf";
  std::ofstream(bad) << R"({"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 7}]})";
  try {
    sbv::load_gltf(bad);
    expect(false, "a bad scene is refused");
  } catch (const sbv::Error& e) {
    std::printf("bad.file %s\nbad.pointer %s\n", e.where().file.c_str(), e.where().path.c_str());
    expect(e.where().file == bad && e.where().path == "/nodes/0/mesh", "the bad scene's error names its file and JSON pointer");
  }
  return failures == 0 ? 0 : 1;
}
