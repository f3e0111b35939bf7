// The report's reading aids: the warning when no particle is visible, the
// compositing note, per-method heatmap scales with the shared one a tick
// away, and plot axes whose ticks name the values they sit on. Each with a
// control where the aid must not appear.
#include <sbv/app/gates.h>
#include <sbv/app/validation.h>
#include "html_report.h"
#include <sbv/scene/gltf_load.h>
#include "svg_plot.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace sbv {
namespace {

Scene ground_clip() { return load_gltf(test::source_path("scenes/ground-clip/ground-clip.gltf")); }

nlohmann::json validate_pixels(const Scene& s) {
  ValidateOptions vo;
  vo.width = vo.height = 32;
  vo.methods = {splat_method("spherical")};
  vo.metrics = {"pixel"};
  return run_validation(s, vo).results;
}

bool has(const std::string& page, const std::string& what) { return page.find(what) != std::string::npos; }

TEST(Report, NoVisibleParticleIsWarnedOf) {
  // The general case: the scene has particles, but none in view (all moved
  // behind the camera), and the trivial one: no particles at all.
  Scene behind = ground_clip(), none = ground_clip();
  for (ParticleSystem& ps : behind.particles)
    for (vec3& p : ps.positions) p = p + vec3{0, 0, 1000};
  none.particles.clear();
  for (const Scene* s : {&behind, &none}) {
    const nlohmann::json r = validate_pixels(*s);
    EXPECT_EQ(r["reference"]["alpha_max"].get<double>(), 0.0);
    ASSERT_TRUE(r.contains("warnings"));
    ASSERT_EQ(r["warnings"].size(), 1u);
    EXPECT_TRUE(has(r["warnings"][0].get<std::string>(), "no particle is visible"));
    EXPECT_TRUE(has(html_report(r, {}, {}), "<div class=\"warn\" id=\"warnings\">"));
  }
  // Control: the scene as bundled warns of nothing.
  const nlohmann::json r = validate_pixels(ground_clip());
  EXPECT_GT(r["reference"]["alpha_max"].get<double>(), 0.5);
  EXPECT_FALSE(r.contains("warnings"));
  EXPECT_FALSE(has(html_report(r, {}, {}), "id=\"warnings\""));
}

TEST(Report, EveryRealModelWithoutParticlesIsWarnedOf) {
  // Every model of scenes/real (meshes, cameras, no particles) validates to
  // zeros: each must carry the warning (the control is the test above's
  // bundled scene, which has none).
  int models = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(test::source_path("scenes/real"))) {
    const std::string ext = e.path().extension().string();
    if (ext != ".gltf" && ext != ".glb") continue;
    const Scene s = load_gltf(e.path().string());
    ASSERT_TRUE(s.particles.empty()) << e.path();
    const nlohmann::json r = validate_pixels(s);
    ASSERT_TRUE(r.contains("warnings")) << e.path();
    EXPECT_TRUE(has(r["warnings"][0].get<std::string>(), "no particle is visible")) << e.path();
    ++models;
  }
  EXPECT_GE(models, 14);
}

nlohmann::json one_method(const std::string& method, double alpha_rmse, double psnr) {
  return {{"scene", "s.gltf"}, {"size", {4, 4}}, {"times", {0.0}}, {"particle_scale", 1},
          {"results", {{method, {{"frames", {{{"time", 0.0}, {"pixel", {{"alpha", {{"rmse", alpha_rmse}}}, {"radiance", {{"psnr", psnr}}}}}}}}}}}}};
}

TEST(Report, CompositingErrorOfAnExactAlphaIsNamed) {
  EXPECT_TRUE(has(html_report(one_method("spherical-exact", 4e-8, 44.2), {}, {}), "<p class=\"note\" data-method=\"spherical-exact\">"));
  // Controls: an α error of the method's own, or a radiance that is exact too.
  EXPECT_FALSE(has(html_report(one_method("spherical", 0.01, 44.2), {}, {}), "class=\"note\""));
  EXPECT_FALSE(has(html_report(one_method("spherical-exact", 4e-8, 120.0), {}, {}), "class=\"note\""));
}

TEST(Report, EachMethodHasItsOwnScaleAndTheSharedOneIsATickAway) {
  nlohmann::json r = one_method("planar", 0.04, 30);
  r["results"]["huge"] = r["results"]["planar"];
  const nlohmann::json shared = {{"max", 1e7}, {"decades", 4}, {"colour_map", "inferno"}, {"legend", "legend_inferno.png"}};
  r["heatmaps"] = {{"alpha_error", shared},
                   {"alpha_error_by_method", {{"planar", {{"max", 0.2}, {"decades", 4}}}, {"huge", {{"max", 1e7}, {"decades", 4}}}}}};
  const std::string page = html_report(r, {}, {});
  EXPECT_TRUE(has(page, "id=\"shared-scale\""));
  EXPECT_TRUE(has(page, "src=\"planar/alpha_error.png\""));
  EXPECT_TRUE(has(page, "src=\"planar/alpha_error_shared.png\""));
  EXPECT_TRUE(has(page, "own scale, log, 2e-05 to 0.2"));
  // The method that sets the shared scale has one picture only.
  EXPECT_FALSE(has(page, "huge/alpha_error_shared.png"));
  // Control: every method on the shared scale already: nothing to toggle.
  r["heatmaps"]["alpha_error_by_method"]["planar"]["max"] = 1e7;
  EXPECT_FALSE(has(html_report(r, {}, {}), "id=\"shared-scale\""));
}

TEST(Report, APoppingGateSaysWhichFramePairAndPixel) {
  const Scene s = load_gltf(test::source_path("scenes/flythrough/flythrough.gltf"));
  ValidateOptions vo;
  vo.width = vo.height = 32;
  vo.times = {1.0, 1.05, 1.1};
  vo.methods = {splat_method("planar")};
  vo.metrics = {"pixel", "popping"};
  const ValidateOutput out = run_validation(s, vo);
  const nlohmann::json& where = out.results["results"]["planar"]["popping"]["where"];
  ASSERT_TRUE(where.is_object());
  const double t = where["time"].get<double>(), prev = where["previous_time"].get<double>();
  EXPECT_TRUE((prev == 1.0 && t == 1.05) || (prev == 1.05 && t == 1.1)) << where.dump();
  // The pair's pictures are those two frames' coverage-exact renders.
  ASSERT_EQ(out.popping_pairs.count("planar"), 1u);
  EXPECT_EQ(out.popping_pairs.at("planar").first.width, 32);
  ThresholdsFile th;
  th.thresholds = {parse_gate("planar:popping.score<=1e-9", validate_gate_catalog()),
                   parse_gate("planar:pixel.alpha.max<=1e-9", validate_gate_catalog())};
  const nlohmann::json gates = evaluate_gates(out.results, th);
  ASSERT_EQ(gates.size(), 2u);
  EXPECT_EQ(gates[0]["worst"], where);
  // Control: a per-frame statistic's worst is its own frame and pixel.
  EXPECT_FALSE(gates[1]["worst"].contains("previous_time"));
  EXPECT_TRUE(gates[1]["worst"]["time"].is_number());
}

TEST(Report, AxisTicksAreRoundAndFew) {
  // The per-frame axis of 1.5 s to 1.6 s padded by 5 %: ticks on round
  // values, so frames at 1.5, 1.52, ... sit on them.
  const svg::Axis lin = svg::make_axis({1.5, 1.52, 1.54, 1.56, 1.58, 1.6}, false);
  const std::vector<double> t = lin.ticks(9);
  ASSERT_GE(t.size(), 3u);
  ASSERT_LE(t.size(), 9u);
  for (double u : t) {
    EXPECT_GE(u, lin.lo);
    EXPECT_LE(u, lin.hi);
    EXPECT_NEAR(u / 0.02, std::round(u / 0.02), 1e-9) << u;
  }
  EXPECT_EQ(lin.label(t[1]), "1.52");
  // Fourteen decades in at most 6 labels, each a decade's exact name.
  const svg::Axis lg = svg::make_axis({1e-8, 1e6}, true);
  const std::vector<double> d = lg.ticks(6);
  EXPECT_LE(d.size(), 6u);
  EXPECT_EQ(lg.label(d.front()), "1e-8");
  EXPECT_EQ(lg.label(-2), "0.01");
  // Control: the old rule (lo + k (hi - lo) / 5) puts ticks off round values.
  const double old = lin.lo + (lin.hi - lin.lo) / 5;
  EXPECT_GT(std::abs(old / 0.02 - std::round(old / 0.02)), 1e-3);
}

}  // namespace
}  // namespace sbv
