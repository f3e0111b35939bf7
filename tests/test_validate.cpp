// The validator: gates on the bundled scenes' thresholds, negative controls
// that must fail them, thresholds-file errors, and `sbv check` end to end.
#include "gltf_builder.h"
#include "io/image_io.h"
#include "metrics/gates.h"
#include "metrics/validation.h"
#include "scene/gltf_load.h"
#include "test_util.h"
#include "trace/reference.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace sbv {
namespace {

Scene load_bundled(const std::string& name) { return load_gltf(test::source_path("scenes/" + name + "/" + name + ".gltf")); }
std::vector<Threshold> thresholds_of(const std::string& name) {
  return load_thresholds(test::source_path("scenes/" + name + "/thresholds.json"));
}

// Pixel results of a candidate image presented as method `method`.
nlohmann::json as_results(const ChannelImage& candidate, const ChannelImage& ref, const std::string& method) {
  return {{"metrics", {"pixel"}}, {"results", {{method, {{"frames", {{{"time", 0.0}, {"pixel", candidate_metrics(candidate, ref, "candidate")}}}}}}}}};
}

int failed_gates(const nlohmann::json& gates) {
  int n = 0;
  for (const auto& g : gates) n += g.value("pass", true) ? 0 : 1;
  return n;
}

ChannelImage shifted(const ChannelImage& img, int dx) {
  ChannelImage s = img;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (size_t c = 0; c < img.names.size(); ++c) s.at(x, y, int(c)) = img.at(std::clamp(x - dx, 0, img.width - 1), y, int(c));
  return s;
}

TEST(Validate, ExactMethodPassesItsGateAndAOnePixelShiftFails) {
  const Scene s = load_bundled("single-sphere");
  const ChannelImage ref = render_reference(s, 0, 0.0, 128, 128, ReferenceOptions{}, nullptr);
  SplatOptions o;
  o.method = splat_method("spherical-exact");
  const ChannelImage img = render_splat(s, 0, 0.0, 128, 128, o, nullptr);
  const auto th = thresholds_of("single-sphere");
  EXPECT_EQ(failed_gates(evaluate_gates(as_results(img, ref, "spherical-exact"), th, "t")), 0);
  const nlohmann::json bad = evaluate_gates(as_results(shifted(img, 1), ref, "spherical-exact"), th, "t");
  EXPECT_GE(failed_gates(bad), 1) << bad.dump(1);
}

TEST(Validate, WrongNearPlaneFailsTheGate) {
  const Scene s = load_bundled("single-sphere");
  const ChannelImage ref = render_reference(s, 0, 0.0, 128, 128, ReferenceOptions{}, nullptr);
  Scene wrong = s;
  wrong.cameras[0].znear = 4.5;  // cuts the sphere, whose front is at 4
  SplatOptions o;
  o.method = splat_method("spherical-exact");
  const ChannelImage img = render_splat(wrong, 0, 0.0, 128, 128, o, nullptr);
  EXPECT_GE(failed_gates(evaluate_gates(as_results(img, ref, "spherical-exact"), thresholds_of("single-sphere"), "t")), 1);
}

TEST(Validate, MissingMeshFailsTheGate) {
  const Scene s = load_bundled("duck-smoke");
  const ChannelImage ref = render_reference(s, 0, 0.0, 192, 128, ReferenceOptions{}, nullptr);
  Scene no_duck = s;
  no_duck.instances.clear();
  SplatOptions o;
  o.method = splat_method("spherical-exact");
  const auto th = thresholds_of("duck-smoke");
  EXPECT_EQ(failed_gates(evaluate_gates(as_results(render_splat(s, 0, 0.0, 192, 128, o, nullptr), ref, "spherical-exact"), th, "t")), 0);
  EXPECT_GE(failed_gates(evaluate_gates(as_results(render_splat(no_duck, 0, 0.0, 192, 128, o, nullptr), ref, "spherical-exact"), th, "t")), 1);
}

TEST(Validate, UnclampedArticleVariantFailsTheFixedVariantsGate) {
  // Run spherical-article on ground-clip and hold it to the bounds that the
  // fixed `spherical` variant must meet: negative alpha must trip them.
  const Scene s = load_bundled("ground-clip");
  ValidateOptions vo;
  vo.width = vo.height = 256;
  vo.methods = {splat_method("spherical-article")};
  vo.metrics = {"fragment", "pixel"};
  nlohmann::json r = run_validation(s, vo).results;
  EXPECT_GT(r["results"]["spherical-article"]["frames"][0]["fragment"]["negative_alpha"].get<double>(), 1000);
  r["results"]["spherical"] = r["results"]["spherical-article"];
  r["results"].erase("spherical-article");
  const nlohmann::json gates = evaluate_gates(r, thresholds_of("ground-clip"), "t");
  bool negative_alpha_failed = false;
  for (const auto& g : gates) negative_alpha_failed |= g["metric"] == "fragment.negative_alpha" && !g["pass"].get<bool>();
  EXPECT_TRUE(negative_alpha_failed) << gates.dump(1);
}

TEST(Validate, PlanarScoresFarWorseThanSpherical) {
  const Scene s = load_bundled("ground-clip");
  ValidateOptions vo;
  vo.width = vo.height = 128;
  vo.methods = {splat_method("planar"), splat_method("spherical")};
  vo.metrics = {"clipping"};
  const nlohmann::json r = run_validation(s, vo).results;
  const double p = r["results"]["planar"]["frames"][0]["clipping"]["score"], sp = r["results"]["spherical"]["frames"][0]["clipping"]["score"];
  EXPECT_GT(p, 10 * sp) << "planar " << p << " spherical " << sp;
}

TEST(Validate, MetricsNotAskedForAreNotComputed) {
  ValidateOptions vo;
  vo.width = vo.height = 32;
  vo.methods = {splat_method("spherical")};
  vo.metrics = {"pixel"};
  const nlohmann::json r = run_validation(load_bundled("single-sphere"), vo).results;
  const auto& f = r["results"]["spherical"]["frames"][0];
  EXPECT_TRUE(f.contains("pixel"));
  EXPECT_FALSE(f.contains("fragment"));
  EXPECT_FALSE(f.contains("budget"));
  EXPECT_EQ(r["metrics"], nlohmann::json({"pixel"}));
}

TEST(Validate, BudgetStagesExplainTheError) {
  ValidateOptions vo;
  vo.width = vo.height = 96;
  vo.methods = {splat_method("spherical")};
  vo.metrics = {"budget"};
  const nlohmann::json r = run_validation(load_bundled("single-sphere"), vo).results;
  const auto& b = r["results"]["spherical"]["frames"][0]["budget"];
  double all = -1;
  for (const auto& st : b["stages"])
    if (st["stage"] == "all of the above") all = st["alpha_rmse"];
  EXPECT_GT(b["alpha_rmse"].get<double>(), 1e-3);
  EXPECT_GE(all, 0.0);
  EXPECT_LT(all, 1e-5) << "with every stage exact, only float rounding is left";
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

TEST(Validate, ThresholdsFileErrorsNameTheField) {
  const std::string dir = ::testing::TempDir() + "sbv_tests";
  make_dirs(dir);
  const std::string f = dir + "/th.json";
  auto expect_path = [&](const std::string& text, const std::string& path) {
    write_text(f, text);
    try {
      load_thresholds(f);
      ADD_FAILURE() << text;
    } catch (const Error& e) {
      EXPECT_EQ(e.where().path, path) << e.what();
    }
  };
  expect_path(R"({"thresholds": [{"metric": "pixel.alpha.max", "bound": "x", "reason": "r"}]})", "/thresholds/0/bound");
  expect_path(R"({"thresholds": [{"metric": "pixel.alpha.max", "bound": 1}]})", "/thresholds/0/reason");
  expect_path(R"({"thresholds": [{"bound": 1, "reason": "r"}]})", "/thresholds/0/metric");
  expect_path(R"({"thresholds": [{"metric": "m", "bound": 1, "reason": "r", "kind": "avg"}]})", "/thresholds/0/kind");
  expect_path(R"({"limits": []})", "/thresholds");
  write_text(f, R"({"thresholds": [{"metric": "pixel.alpah.max", "bound": 1, "reason": "typo"}]})");
  const nlohmann::json r = {{"metrics", {"pixel"}}, {"results", {{"m", {{"frames", {{{"time", 0}, {"pixel", {{"alpha", {{"max", 0.1}}}}}}}}}}}}};
  EXPECT_THROW(evaluate_gates(r, load_thresholds(f), f), Error);
}

// Runs the sbv binary; returns its exit code.
int sbv(const std::string& args) {
  const std::string cmd = std::string(SBV_BINARY) + " " + args + " > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(Check, ReferencePassesShiftFailsRenderEndToEnd) {
  const std::string dir = ::testing::TempDir() + "sbv_check";
  make_dirs(dir);
  const std::string scene = test::source_path("scenes/duck-smoke/duck-smoke.gltf");
  ASSERT_EQ(sbv("reference " + scene + " --size 96x64 --out " + dir + "/ref"), 0);
  // The reference as a candidate passes the default bounds.
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/ref/reference.exr --out " + dir + "/c1"), 0);
  const nlohmann::json r1 = nlohmann::json::parse(read_file(dir + "/c1/results.json"));
  EXPECT_TRUE(r1["pass"].get<bool>());
  // Shifted by one pixel, it fails them (exit 1), and results.json says why.
  write_exr(dir + "/shifted.exr", shifted(read_image(dir + "/ref/reference.exr"), 1));
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/shifted.exr --out " + dir + "/c2"), 1);
  const nlohmann::json r2 = nlohmann::json::parse(read_file(dir + "/c2/results.json"));
  EXPECT_FALSE(r2["pass"].get<bool>());
  // The path an outside renderer takes: sbv render writes an EXR, check reads it.
  ASSERT_EQ(sbv("render " + scene + " --size 96x64 --method spherical-exact --out " + dir + "/r"), 0);
  write_text(dir + "/loose.json", R"({"thresholds": [{"metric": "pixel.alpha.max", "bound": 1e-3, "reason": "exact method"}]})");
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/r/render.exr --thresholds " + dir + "/loose.json --out " + dir + "/c3"), 0);
  ASSERT_EQ(sbv("render " + scene + " --size 96x64 --method planar --out " + dir + "/p"), 0);
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/p/render.exr --thresholds " + dir + "/loose.json --out " + dir + "/c4"), 1);
}

TEST(Check, BadCandidatesAreRefused) {
  const std::string dir = ::testing::TempDir() + "sbv_check_bad";
  make_dirs(dir);
  const std::string scene = test::source_path("scenes/duck-smoke/duck-smoke.gltf");
  ChannelImage img;
  img.width = 96;
  img.height = 64;
  img.names = {"R", "G", "B"};
  img.data.assign(96 * 64 * 3, 0.5f);
  write_exr(dir + "/no_alpha.exr", img);
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/no_alpha.exr --out " + dir + "/o"), 2);  // missing channel
  img.names = {"A"};
  img.data.assign(96 * 64, 0.1f);
  img.data[100] = std::nanf("");
  write_exr(dir + "/nan.exr", img);
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/nan.exr --out " + dir + "/o"), 2);  // non-finite
  img.width = 64;
  img.data.assign(64 * 64, 0.1f);
  write_exr(dir + "/square.exr", img);
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/square.exr --out " + dir + "/o"), 2);  // the Duck's camera is 1.5:1
  EXPECT_FALSE(std::ifstream(dir + "/o/results.json").good()) << "no results for a refused candidate";
}

TEST(Validate, FailedRunKeepsThePreviousResults) {
  const std::string dir = ::testing::TempDir() + "sbv_keep";
  const std::string scene = test::source_path("scenes/single-sphere/single-sphere.gltf");
  ASSERT_EQ(sbv("validate " + scene + " --size 32x32 --metrics pixel --out " + dir), 0);
  const std::string before = read_file(dir + "/results.json");
  EXPECT_EQ(sbv("validate " + scene + " --size 32x32 --metrics pixel --thresholds /nonexistent.json --out " + dir), 2);
  EXPECT_EQ(read_file(dir + "/results.json"), before);
  EXPECT_NO_THROW(nlohmann::json::parse(before));
}

// A run writes its folder whole: leftovers of killed runs (staging
// folders, temporaries of processes that are gone) are cleaned, nothing of
// the new run is left beside old results when it fails, and an output that
// cannot be written is refused (exit 5) before any work.
TEST(Output, RunsAreStagedAndLeftoversOfKilledRunsCleaned) {
  const std::string root = ::testing::TempDir() + "sbv_output";
  std::filesystem::remove_all(root);
  const std::string dir = root + "/out";
  const std::string scene = test::source_path("scenes/single-sphere/single-sphere.gltf");
  make_dirs(dir);
  // What a killed run (pid 999999999 does not exist) leaves behind.
  make_dirs(root + "/.out.staging-999999999");
  write_file_atomic(dir + "/.render.tmp999999999_0.exr", "half");
  write_file_atomic(dir + "/stale.txt", "from an earlier run");
  ASSERT_EQ(sbv("reference " + scene + " --size 16x16 --out " + dir), 0);
  EXPECT_TRUE(std::filesystem::exists(dir + "/reference.exr"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/stale.txt"));  // the folder is this run's, whole
  size_t entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(root)) {
    ++entries;
    EXPECT_EQ(e.path().filename(), "out") << "left over: " << e.path();
  }
  EXPECT_EQ(entries, 1u);
  // A failed run (bad input after the output was prepared) changes nothing.
  const std::string before = read_file(dir + "/reference.exr");
  EXPECT_EQ(sbv("reference " + scene + " --size 16x16 --camera nope --out " + dir), 2);
  EXPECT_EQ(read_file(dir + "/reference.exr"), before);
  for (const auto& e : std::filesystem::directory_iterator(root)) EXPECT_EQ(e.path().filename(), "out");
  // The output path cannot be a folder: exit 5, nothing rendered.
  write_file_atomic(root + "/file", "x");
  EXPECT_EQ(sbv("reference " + scene + " --size 16x16 --out " + root + "/file"), 5);
  EXPECT_EQ(sbv("reference " + scene + " --size 16x16 --out " + root + "/file/sub"), 5);
}

}  // namespace
}  // namespace sbv
