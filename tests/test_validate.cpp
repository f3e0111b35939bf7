// The validator: gates on the bundled scenes' thresholds, negative controls
// that must fail them, thresholds-file errors, and `sbv check` end to end.
#include "gltf_builder.h"
#include <sbv/io/image_io.h>
#include <sbv/splat/budget.h>
#include <sbv/app/gates.h>
#include <sbv/metrics/metrics.h>
#include <sbv/app/validation.h>
#include <sbv/scene/gltf_load.h>
#include <sbv/splat/splat.h>
#include "test_util.h"
#include <sbv/trace/reference.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

namespace sbv {
namespace {

Scene load_bundled(const std::string& name) { return load_gltf(test::source_path("scenes/" + name + "/" + name + ".gltf")); }
// A bundled scene's thresholds; with `method`, only its pixel gates and the
// "*" ones (what a candidate presented as that method can be held to).
ThresholdsFile thresholds_of(const std::string& name, const std::string& method = "") {
  ThresholdsFile t = load_thresholds(test::source_path("scenes/" + name + "/thresholds.json"), validate_gate_catalog());
  if (!method.empty())
    t.thresholds.erase(std::remove_if(t.thresholds.begin(), t.thresholds.end(),
                                      [&](const Threshold& th) {
                                        return (th.method != method && th.method != "*") || th.metric.rfind("pixel.", 0) != 0;
                                      }),
                       t.thresholds.end());
  return t;
}

// Pixel results of a candidate image presented as method `method`, with
// what the fraction gates of `t` need.
nlohmann::json as_results(const ChannelImage& candidate, const ChannelImage& ref, const std::string& method, const ThresholdsFile& t) {
  const nlohmann::json px = candidate_metrics(candidate, ref, "candidate", true, fraction_requests(t));
  return {{"metrics", {"pixel"}}, {"times", {0.0}}, {"results", {{method, {{"frames", {{{"time", 0.0}, {"pixel", px}}}}}}}}};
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
  const auto th = thresholds_of("single-sphere", "spherical-exact");
  ASSERT_GE(th.thresholds.size(), 2u);
  EXPECT_EQ(failed_gates(evaluate_gates(as_results(img, ref, "spherical-exact", th), th)), 0);
  const nlohmann::json bad = evaluate_gates(as_results(shifted(img, 1), ref, "spherical-exact", th), th);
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
  const auto th = thresholds_of("single-sphere", "spherical-exact");
  EXPECT_GE(failed_gates(evaluate_gates(as_results(img, ref, "spherical-exact", th), th)), 1);
}

TEST(Validate, MissingMeshFailsTheGate) {
  const Scene s = load_bundled("duck-smoke");
  const ChannelImage ref = render_reference(s, 0, 0.0, 192, 128, ReferenceOptions{}, nullptr);
  Scene no_duck = s;
  no_duck.instances.clear();
  SplatOptions o;
  o.method = splat_method("spherical-exact");
  const auto th = thresholds_of("duck-smoke", "spherical-exact");
  EXPECT_EQ(failed_gates(evaluate_gates(as_results(render_splat(s, 0, 0.0, 192, 128, o, nullptr), ref, "spherical-exact", th), th)), 0);
  EXPECT_GE(failed_gates(evaluate_gates(as_results(render_splat(no_duck, 0, 0.0, 192, 128, o, nullptr), ref, "spherical-exact", th), th)), 1);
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
  const nlohmann::json gates = evaluate_gates(r, thresholds_of("ground-clip"));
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

TEST(Budget, ShapleySharesAddUpOnEveryBundledScene) {
  // On every bundled scene and method: the stage contributions and the
  // residual sum to the alpha MSE; spherical-exact has nothing to share;
  // planar's error is its intrinsic approximation (full chord, depth test).
  for (const char* name : {"single-sphere", "ground-clip", "duck-smoke", "flythrough"}) {
    ValidateOptions vo;
    vo.width = 64;
    vo.height = 48;
    vo.times = {std::string(name) == "flythrough" ? 1.5 : 0.0};
    vo.metrics = {"budget"};
    vo.methods = test::all_methods();
    const nlohmann::json r = run_validation(load_bundled(name), vo).results;
    for (auto it = r["results"].begin(); it != r["results"].end(); ++it) {
      const auto& sh = it.value()["frames"][0]["budget"]["shapley"];
      double sum = sh["residual"].get<double>();
      for (const auto& st : sh["stages"]) sum += st["alpha_mse"].get<double>();
      const double total = sh["total"].get<double>();
      EXPECT_NEAR(sum, total, 1e-9 * std::max(total, 1e-30)) << name << " " << it.key();
      EXPECT_NEAR(total, std::pow(it.value()["frames"][0]["budget"]["alpha_rmse"].get<double>(), 2), 1e-12 * std::max(total, 1e-30));
      if (it.key() == "spherical-exact") {
        for (const auto& st : sh["stages"]) EXPECT_LT(std::abs(st["alpha_mse"].get<double>()), 1e-12) << name << " " << st;
      }
    }
    if (std::string(name) == "ground-clip") {
      EXPECT_EQ(r["results"]["planar"]["frames"][0]["budget"]["shapley"]["top"], "intrinsic approximation");
    }
  }
}

// A stage with moot_with is not read once that stage is exact: for every
// method, on every bundled scene, with any other stages exact too, the
// render with it is the render without it, bit for bit (the Shapley split
// renders such a set once). Without the stage that makes it moot it does
// change the image of some method: the check can fail.
TEST(Budget, MootStagesChangeNoBit) {
  const std::vector<BudgetStage>& stages = budget_stages();
  auto stage = [&](const char* label) -> const BudgetStage& {
    for (const BudgetStage& st : stages)
      if (std::string(st.label) == label) return st;
    throw std::runtime_error(std::string("no stage ") + label);
  };
  int moot_checked = 0, changed_without = 0;
  SplatRenderer r;
  for (const char* name : {"single-sphere", "ground-clip", "duck-smoke", "flythrough", "explosion"}) {
    const Scene scene = load_bundled(name);
    const double t = std::string(name) == "flythrough" ? 1.5 : 0.0;
    ReferenceOptions ro;
    const Plane<float> distance = channel_plane(render_reference(scene, 0, t, 48, 40, ro, nullptr), "distance");
    for (SplatMethod m : test::all_methods())
      for (const BudgetStage& st : stages) {
        if (!st.moot_with || !st.make_exact) continue;
        const BudgetStage& by = stage(st.moot_with);
        // With and without the other stages that touch the fragment's inputs.
        for (int others = 0; others < 4; ++others) {
          SplatOptions base;
          base.method = m;
          if (others & 1) stage("distance map").make_exact(base, &distance.data);
          if (others & 2) stage("coverage").make_exact(base, &distance.data);
          SplatOptions without = base, with = base;
          st.make_exact(with, &distance.data);
          const std::vector<float> plain = r.render(scene, 0, t, 48, 40, without, nullptr).data;
          changed_without += r.render(scene, 0, t, 48, 40, with, nullptr).data != plain;
          by.make_exact(without, &distance.data);
          by.make_exact(with, &distance.data);
          const std::vector<float> a = r.render(scene, 0, t, 48, 40, without, nullptr).data;
          const std::vector<float> b = r.render(scene, 0, t, 48, 40, with, nullptr).data;
          EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0) << name << " " << to_string(m) << " " << st.label;
          ++moot_checked;
        }
      }
  }
  EXPECT_GE(moot_checked, 5 * 7 * 2 * 4);
  EXPECT_GT(changed_without, 0) << "the moot stages change nothing even on their own: the check proves nothing";
}

// The budget at 1/S of the output: its renders, reference and stages at
// that size, and everything else at the output's; automatic S keeps at most
// kBudgetAutoRows rows; other scales are refused.
TEST(Budget, RunsAtItsOwnScale) {
  const Scene scene = load_bundled("ground-clip");
  auto budget_of = [&](int scale) {
    ValidateOptions vo;
    vo.width = 64;
    vo.height = 48;
    vo.metrics = {"pixel", "budget"};
    vo.methods = {splat_method("planar"), splat_method("spherical")};
    vo.budget_scale = scale;
    return run_validation(scene, vo).results;
  };
  const nlohmann::json full = budget_of(1), half = budget_of(2);
  EXPECT_EQ(half["options"]["budget_scale"], 2);
  for (const char* m : {"planar", "spherical"}) {
    const auto& fb = full["results"][m]["frames"][0];
    const auto& hb = half["results"][m]["frames"][0];
    EXPECT_EQ(fb["budget"]["size"], nlohmann::json({64, 48}));
    EXPECT_EQ(hb["budget"]["size"], nlohmann::json({32, 24}));
    EXPECT_EQ(hb["budget"]["reference_stages"]["size"], nlohmann::json({32, 24}));
    // At full size the budget's total is the frame's alpha RMSE; at half
    // size it is its own (a render of 32 x 24), and the output's pixel
    // metrics do not move.
    EXPECT_EQ(fb["budget"]["alpha_rmse"], fb["pixel"]["alpha"]["rmse"]);
    EXPECT_NE(hb["budget"]["alpha_rmse"], hb["pixel"]["alpha"]["rmse"]);
    EXPECT_EQ(hb["pixel"], fb["pixel"]);
    const auto& sh = hb["budget"]["shapley"];
    double sum = sh["residual"].get<double>();
    for (const auto& st : sh["stages"]) sum += st["alpha_mse"].get<double>();
    EXPECT_NEAR(sum, sh["total"].get<double>(), 1e-9 * sh["total"].get<double>()) << m;
    EXPECT_NEAR(sh["total"].get<double>(), std::pow(hb["budget"]["alpha_rmse"].get<double>(), 2), 1e-12) << m;
  }
  EXPECT_EQ(full["results"]["planar"]["frames"][0]["budget"]["shapley"]["top"], "intrinsic approximation");
  EXPECT_EQ(half["results"]["planar"]["frames"][0]["budget"]["shapley"]["top"], "intrinsic approximation");

  ValidateOptions vo;
  vo.width = 900;
  for (const auto& [h, s] : std::vector<std::pair<int, int>>{{128, 1}, {129, 2}, {256, 2}, {512, 4}, {600, 8}, {1080, 8}, {4000, 8}}) {
    vo.height = h;
    EXPECT_EQ(budget_scale(vo), s) << h;
  }
  vo.budget_scale = 3;
  try {
    budget_scale(vo);
    ADD_FAILURE() << "scale 3 accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.where().path, "budget_scale");
  }
}

// --layers separate on the explosion: the budget's layers stage composites
// every system in one sorted target again; that changes the radiance (the
// systems interleave in depth), not alpha (a product in any order).
TEST(Budget, LayersStageMeasuresSeparateComposition) {
  ValidateOptions vo;
  vo.width = vo.height = 40;
  vo.times = {1.5};
  vo.metrics = {"budget"};
  vo.methods = {splat_method("spherical")};
  vo.base.separate_layers = true;
  const nlohmann::json r = run_validation(load_bundled("explosion"), vo).results;
  EXPECT_EQ(r["options"]["layers"], "separate");
  const auto& b = r["results"]["spherical"]["frames"][0]["budget"];
  bool found = false;
  for (const auto& st : b["stages"])
    if (st["stage"] == "layers") {
      found = true;
      EXPECT_NEAR(st["alpha_rmse"].get<double>(), b["alpha_rmse"].get<double>(), 1e-6);
      EXPECT_LT(st["radiance_rmse"].get<double>(), 0.8 * b["radiance_rmse"].get<double>());
    }
  EXPECT_TRUE(found);
  // Its fire reads the black-body table per fragment: a stage of its own,
  // changing radiance and not alpha.
  found = false;
  for (const auto& st : b["stages"])
    if (st["stage"] == "black-body table") {
      found = true;
      EXPECT_NEAR(st["alpha_rmse"].get<double>(), b["alpha_rmse"].get<double>(), 1e-9);
      EXPECT_NE(st["radiance_rmse"].get<double>(), b["radiance_rmse"].get<double>());
    }
  EXPECT_TRUE(found);
  vo.base.separate_layers = false;  // joint: no layers stage
  const nlohmann::json j = run_validation(load_bundled("explosion"), vo).results;
  for (const auto& st : j["results"]["spherical"]["frames"][0]["budget"]["stages"]) EXPECT_NE(st["stage"], "layers");
  // No detailed fire, no black-body table stage.
  vo.times = {0.0};
  const nlohmann::json g = run_validation(load_bundled("ground-clip"), vo).results;
  for (const auto& st : g["results"]["spherical"]["frames"][0]["budget"]["stages"]) EXPECT_NE(st["stage"], "black-body table");
}

// Peak resident memory (KiB) of `sbv ARGS...` run as a child.
long peak_kib(const std::vector<std::string>& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    std::string bin = SBV_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> a = args;
    for (std::string& x : a) argv.push_back(x.data());
    argv.push_back(nullptr);
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, 1);
    dup2(null, 2);
    test::sbv_child_environment();
#if defined(__SANITIZE_ADDRESS__)
    // ASan keeps up to 256 MiB of freed blocks in quarantine (to catch a
    // use after free), which fills over the frames: what this measures is
    // the process's own memory, so the child keeps none.
    ::setenv("ASAN_OPTIONS", "abort_on_error=1:detect_leaks=0:quarantine_size_mb=0", 1);
#endif
    execv(bin.c_str(), argv.data());
    _exit(127);
  }
  int status = 0;
  struct rusage ru {};
  wait4(pid, &status, 0, &ru);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  return ru.ru_maxrss;
}

TEST(Validate, PeakMemoryDoesNotGrowWithFrames) {
  // Frames are streamed: 30 frames need what 3 need (measured 155 and 164
  // MiB at 64x64 with every group, most of it the process itself; the
  // budget's 2^k renders per frame are left out to keep the test short).
  const std::string scene = test::source_path("scenes/flythrough/flythrough.gltf");
  const std::string out = test::temp_dir("memory");
  const std::string metrics = "pixel,fragment,coverage,clipping,popping,flip";
  const long three = peak_kib({"validate", scene, "--size", "64x64", "--metrics", metrics, "--frames", "1.5:1.54:0.02", "--out", out});
  const long thirty = peak_kib({"validate", scene, "--size", "64x64", "--metrics", metrics, "--frames", "1.5:2.08:0.02", "--out", out});
  EXPECT_LT(double(thirty), 1.2 * double(three)) << three << " KiB for 3 frames, " << thirty << " KiB for 30";
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

TEST(Validate, ThresholdsFileErrorsNameTheField) {
  const std::string f = test::temp_dir("thresholds") + "/th.json";
  auto expect_path = [&](const std::string& text, const std::string& path) {
    write_text(f, text);
    try {
      load_thresholds(f, validate_gate_catalog());
      ADD_FAILURE() << text;
    } catch (const Error& e) {
      EXPECT_EQ(e.where().path, path) << e.what();
    }
  };
  expect_path(R"({"thresholds": [{"metric": "pixel.alpha.max", "bound": "x", "reason": "r"}]})", "/thresholds/0/bound");
  expect_path(R"({"thresholds": [{"metric": "pixel.alpha.max", "bound": 1}]})", "/thresholds/0/reason");
  expect_path(R"({"thresholds": [{"bound": 1, "reason": "r"}]})", "/thresholds/0/metric");
  expect_path(R"({"thresholds": [{"metric": "pixel.alpha.max", "bound": 1, "reason": "r", "kind": "avg"}]})", "/thresholds/0/kind");
  expect_path(R"({"limits": []})", "/thresholds");
  // Checked before any work: metric paths, methods, fields, run options.
  expect_path(R"({"thresholds": [{"metric": "pixel.alpah.max", "bound": 1, "reason": "typo"}]})", "/thresholds/0/metric");
  expect_path(R"({"thresholds": [{"metric": "pixels.alpha.max", "bound": 1, "reason": "typo"}]})", "/thresholds/0/metric");
  expect_path(R"({"thresholds": [{"metric": "pixel.alpha.max", "method": "spherica", "bound": 1, "reason": "r"}]})", "/thresholds/0/method");
  expect_path(R"({"thresholds": [{"metric": "pixel.alpha.max", "bound": 1, "reason": "r", "bnd": 2}]})", "/thresholds/0/bnd");
  expect_path(R"({"thresholds": [{"metric": "pixel.alpha", "kind": "fraction", "bound": 1, "reason": "r"}]})", "/thresholds/0/above");
  expect_path(R"({"thresholds": [{"metric": "clipping.score", "kind": "fraction", "above": 0.1, "bound": 1, "reason": "r"}]})", "/thresholds/0/metric");
  expect_path(R"({"thresholds": [{"metric": "pixel.alpha", "kind": "fraction", "above": 0.1, "bound": 101, "reason": "r"}]})", "/thresholds/0/bound");
  expect_path(R"({"thresholds": [{"metric": "pixel.alpha.max", "bound": 1, "reason": "r", "optional": "yes"}]})", "/thresholds/0/optional");
  expect_path(R"({"run": {"sise": [1, 1]}, "thresholds": []})", "/run/sise");
}

// Results of one method, one or two frames, with the given pixel stats.
nlohmann::json results_with(const nlohmann::json& pixel, int frames = 1, const char* group = "pixel") {
  nlohmann::json fr = nlohmann::json::array();
  for (int i = 0; i < frames; ++i) fr.push_back({{"time", double(i)}, {"pixel", pixel}});
  return {{"metrics", {group}}, {"times", frames == 1 ? nlohmann::json({0.0}) : nlohmann::json({0.0, 1.0})},
          {"results", {{"spherical", {{"frames", fr}}}}}};
}

ThresholdsFile thresholds_text(const std::string& text) {
  const std::string f = test::write_temp("gates.json", text);
  return load_thresholds(f, validate_gate_catalog());
}

TEST(Gates, NotComputedFailsUnlessOptional) {
  const nlohmann::json r = results_with({{"alpha", {{"max", 0.1}, {"nonfinite", 0}}}});
  // popping on one frame, a group not asked for, a method not run: each fails, saying why.
  const nlohmann::json g = evaluate_gates(r, thresholds_text(R"({"thresholds": [
    {"metric": "popping.score", "method": "spherical", "bound": 1, "reason": "r"},
    {"metric": "clipping.score", "method": "spherical", "bound": 1, "reason": "r"},
    {"metric": "pixel.alpha.max", "method": "planar", "bound": 1, "reason": "r"},
    {"metric": "clipping.score", "method": "spherical", "bound": 1, "reason": "r", "optional": true}]})"));
  ASSERT_EQ(g.size(), 4u);
  EXPECT_EQ(g[0]["status"], "failed");
  EXPECT_NE(g[0]["why"].get<std::string>().find("two or more frames"), std::string::npos) << g[0];
  EXPECT_EQ(g[1]["status"], "failed");
  EXPECT_NE(g[1]["why"].get<std::string>().find("clipping was not computed"), std::string::npos);
  EXPECT_EQ(g[2]["status"], "failed");
  EXPECT_NE(g[2]["why"].get<std::string>().find("planar was not run"), std::string::npos);
  EXPECT_EQ(g[3]["status"], "skipped");
  const GateSummary s = summarize(g);
  EXPECT_EQ(s.failed, 3);
  EXPECT_EQ(s.skipped, 1);
  EXPECT_EQ(s.held, 0);
}

TEST(Gates, NonFiniteValuesFailUnlessAllowed) {
  // All pixels infinite: max is 0 over no finite value, yet the gate fails.
  const nlohmann::json r = results_with({{"distance_rel", {{"max", 0.0}, {"count", 0}, {"nonfinite", 4096}}}});
  const nlohmann::json g = evaluate_gates(r, thresholds_text(R"({"thresholds": [
    {"metric": "pixel.distance_rel.max", "bound": 1e-4, "reason": "r"},
    {"metric": "pixel.distance_rel.max", "bound": 1e-4, "reason": "r", "allow_nonfinite": true}]})"));
  EXPECT_EQ(g[0]["status"], "failed");
  EXPECT_EQ(g[0]["nonfinite"], 4096);
  EXPECT_EQ(g[1]["status"], "held");
}

TEST(Gates, WarningBoundWarnsAndSummaryCountsEachStatus) {
  const nlohmann::json r = results_with({{"alpha", {{"rmse", 0.02}, {"max", 0.5}, {"nonfinite", 0}}}});
  const nlohmann::json g = evaluate_gates(r, thresholds_text(R"({"thresholds": [
    {"metric": "pixel.alpha.rmse", "bound": 0.05, "warn": 0.01, "reason": "r"},
    {"metric": "pixel.alpha.rmse", "bound": 0.05, "warn": 0.03, "reason": "r"},
    {"metric": "pixel.alpha.max", "bound": 0.1, "reason": "r"},
    {"metric": "pixel.alpha.max", "kind": "min", "bound": 0.4, "reason": "r"}]})"));
  EXPECT_EQ(g[0]["status"], "warned");
  EXPECT_EQ(g[1]["status"], "held");
  EXPECT_EQ(g[2]["status"], "failed");
  EXPECT_EQ(g[3]["status"], "held");
  const GateSummary s = summarize(g);
  EXPECT_EQ(s.held, 2);
  EXPECT_EQ(s.warned, 1);
  EXPECT_EQ(s.failed, 1);
  // JUnit: one testcase per gate, the failure and the warning shown.
  const nlohmann::json res = {{"scene", "scenes/ground-clip/ground-clip.gltf"}, {"gates", g},
                              {"run_differences", {"size: thresholds set for [1,1], this run has [2,2]"}}};
  const std::string x = junit_xml(res);
  EXPECT_NE(x.find("<testsuite name=\"ground-clip\" tests=\"5\" failures=\"1\" errors=\"0\" skipped=\"2\""), std::string::npos) << x;
  EXPECT_NE(x.find("classname=\"ground-clip.spherical\" name=\"pixel.alpha.max\""), std::string::npos) << x;
  EXPECT_NE(x.find("<failure message=\"pixel.alpha.max = 0.5, bound &lt;= 0.1 at t = 0"), std::string::npos) << x;
  EXPECT_NE(x.find("name=\"pixel.alpha.max min\""), std::string::npos) << x;
  EXPECT_NE(x.find("warning: the run differs from the thresholds' run: size"), std::string::npos);
  EXPECT_EQ(x.find("message=\"\""), std::string::npos);  // no empty messages
}

TEST(Gates, PixelFractionGates) {
  // 100 pixels, one with error 0.5 (a silhouette pixel), one NaN.
  Plane<double> e(10, 10, 0.001);
  e(3, 4) = 0.5;
  e(7, 7) = std::nan("");
  const ThresholdsFile t = thresholds_text(R"({"thresholds": [
    {"metric": "pixel.alpha", "kind": "fraction", "above": 0.01, "bound": 2, "reason": "two in a hundred may be off"},
    {"metric": "pixel.alpha", "kind": "fraction", "above": 0.01, "bound": 1.5, "reason": "r"},
    {"metric": "pixel.alpha", "kind": "fraction", "above": 0.01, "per": "pixels", "bound": 1, "reason": "r"},
    {"metric": "pixel.alpha", "kind": "fraction", "above": 1.0, "per": "pixels", "bound": 1, "reason": "r"}]})");
  const nlohmann::json stats = pixel_stats_json(e, "pixel.alpha", fraction_requests(t));
  ASSERT_EQ(stats["above"].size(), 2u);
  const nlohmann::json g = evaluate_gates(results_with({{"alpha", stats}}), t);
  EXPECT_EQ(g[0]["status"], "held") << g[0] << stats;  // 2 % (the NaN counts)
  EXPECT_EQ(g[0]["value"], 2.0);
  EXPECT_EQ(g[1]["status"], "failed");
  EXPECT_EQ(g[2]["status"], "failed");  // 2 pixels > 1
  EXPECT_EQ(g[3]["status"], "held");    // only the NaN is above 1.0
  EXPECT_EQ(g[3]["value"], 1.0);
}

TEST(Gates, RunDifferencesAreListed) {
  nlohmann::json r = results_with({{"alpha", {{"max", 0.0}, {"nonfinite", 0}}}});
  r["options"] = {{"size", {128, 128}}, {"particle_scale", 1}};
  const ThresholdsFile t = thresholds_text(R"({"run": {"size": [256, 256], "particle_scale": 1}, "thresholds": []})");
  const std::vector<std::string> d = run_differences(r, t);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NE(d[0].find("size"), std::string::npos);
  r["options"]["size"] = {256, 256};
  EXPECT_TRUE(run_differences(r, t).empty());
}

// Extra metric groups or methods change nothing that was gated; a missing
// one does, and so does a different one (the controls).
TEST(Gates, MoreGroupsOrMethodsThanRecordedAreNoDifference) {
  nlohmann::json r = results_with({{"alpha", {{"max", 0.0}, {"nonfinite", 0}}}});
  const ThresholdsFile t =
      thresholds_text(R"({"run": {"metrics": ["pixel", "clipping"], "methods": ["planar"]}, "thresholds": []})");
  r["options"] = {{"metrics", {"pixel", "clipping", "budget"}}, {"methods", {"spherical", "planar"}}};
  EXPECT_TRUE(run_differences(r, t).empty());
  r["options"]["metrics"] = {"pixel"};
  ASSERT_EQ(run_differences(r, t).size(), 1u);
  EXPECT_NE(run_differences(r, t)[0].find("metrics"), std::string::npos);
  r["options"]["metrics"] = {"pixel", "clipping"};
  r["options"]["methods"] = {"spherical"};
  ASSERT_EQ(run_differences(r, t).size(), 1u);
  EXPECT_NE(run_differences(r, t)[0].find("methods"), std::string::npos);
}

int sbv(const std::string& args) { return test::run_sbv(args); }

TEST(Check, ReferencePassesShiftFailsRenderEndToEnd) {
  const std::string dir = test::temp_dir("check");
  const std::string scene = test::source_path("scenes/duck-smoke/duck-smoke.gltf");
  ASSERT_EQ(sbv("reference " + scene + " --size 96x64 --out " + dir + "/ref"), 0);
  // The reference as a candidate passes the default bounds.
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/ref/reference.exr --out " + dir + "/c1"), 0);
  const nlohmann::json r1 = nlohmann::json::parse(read_file(dir + "/c1/results.json"));
  EXPECT_TRUE(r1["pass"].get<bool>());
  // Shifted by one pixel, it fails them (exit 2), and results.json says why.
  write_exr(dir + "/shifted.exr", shifted(read_image(dir + "/ref/reference.exr"), 1));
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/shifted.exr --out " + dir + "/c2"), 2);
  const nlohmann::json r2 = nlohmann::json::parse(read_file(dir + "/c2/results.json"));
  EXPECT_FALSE(r2["pass"].get<bool>());
  // The path an outside renderer takes: sbv render writes an EXR, check reads it.
  ASSERT_EQ(sbv("render " + scene + " --size 96x64 --method spherical-exact --out " + dir + "/r"), 0);
  write_text(dir + "/loose.json", R"({"thresholds": [{"metric": "pixel.alpha.max", "bound": 1e-3, "reason": "exact method"}]})");
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/r/render.exr --thresholds " + dir + "/loose.json --out " + dir + "/c3"), 0);
  ASSERT_EQ(sbv("render " + scene + " --size 96x64 --method planar --out " + dir + "/p"), 0);
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/p/render.exr --thresholds " + dir + "/loose.json --out " + dir + "/c4"), 2);
  // --junit writes the gates for CI.
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/p/render.exr --thresholds " + dir + "/loose.json --junit " + dir +
                "/junit.xml --out " + dir + "/c5"), 2);
  EXPECT_NE(read_file(dir + "/junit.xml").find("<failure"), std::string::npos);
}

// A run with more metric groups than its thresholds recorded passes (exit
// 0); a run at another size warns (exit 1) and its report says so above
// the gates.
TEST(Gates, OnlyDifferencesInWhatWasGatedWarnEndToEnd) {
  const std::string dir = test::temp_dir("run_diff");
  const std::string scene = test::source_path("scenes/single-sphere/single-sphere.gltf");
  write_text(dir + "/t.json", R"({"run": {"size": [32, 32], "metrics": ["pixel"]}, "thresholds": [
    {"metric": "pixel.alpha.max", "method": "spherical-exact", "bound": 1e-3, "reason": "exact method"}]})");
  const std::string common = "validate " + scene + " --methods spherical-exact --thresholds " + dir + "/t.json";
  EXPECT_EQ(sbv(common + " --size 32x32 --metrics pixel,clipping,budget --out " + dir + "/more"), 0);
  EXPECT_EQ(read_file(dir + "/more/report.html").find("run-differences"), std::string::npos);
  // Control: another size changes what was gated.
  EXPECT_EQ(sbv(common + " --size 24x24 --metrics pixel --out " + dir + "/size"), 1);
  const std::string html = read_file(dir + "/size/report.html");
  const size_t diff = html.find("id=\"run-differences\""), gates = html.find("Regression gates");
  ASSERT_NE(diff, std::string::npos);
  EXPECT_LT(diff, gates);
  EXPECT_NE(html.find("size: thresholds set for [32,32]"), std::string::npos);
}

// --gate: each kind of the grammar parses into the gate a file would
// hold, and what a file would refuse is refused, at --gate.
TEST(Gates, CommandLineGates) {
  const GateCatalog cat = validate_gate_catalog();
  const Threshold mx = parse_gate("spherical:pixel.alpha.rmse<=0.02", cat);
  EXPECT_EQ(mx.method, "spherical");
  EXPECT_EQ(mx.metric, "pixel.alpha.rmse");
  EXPECT_EQ(mx.kind, "max");
  EXPECT_EQ(mx.bound, 0.02);
  EXPECT_EQ(mx.reason, "--gate spherical:pixel.alpha.rmse<=0.02");
  const Threshold mn = parse_gate("pixel.radiance.psnr>=30", cat);
  EXPECT_EQ(mn.kind, "min");
  EXPECT_EQ(mn.method, "*");
  const Threshold fr = parse_gate("planar:pixel.alpha>0.05<=1.5%", cat);
  EXPECT_EQ(fr.kind, "fraction");
  EXPECT_EQ(fr.above, 0.05);
  EXPECT_EQ(fr.bound, 1.5);
  EXPECT_EQ(fr.per, "percent");
  const Threshold px = parse_gate("pixel.tau>0.1<=12px", cat);
  EXPECT_EQ(px.per, "pixels");
  EXPECT_EQ(px.bound, 12);
  for (const char* bad : {"pixel.alpha.rmse", "pixel.alpha.rmse<=x", "pixel.alpha.nope<=1", "nomethod:pixel.alpha.rmse<=1",
                          "pixel.alpha>0.1<=5", "pixel.alpha>0.1>=5%", "pixel.alpha>0.1<=150%", "pixel.alpha.rmse<=inf"}) {
    try {
      parse_gate(bad, cat);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.where().path, "gate") << bad;
    }
  }
}

// --gate composes with a thresholds file: both files' and the command
// line's gates are evaluated; a failing quick gate fails the run (exit 2).
TEST(Gates, CommandLineGatesComposeWithAFile) {
  const std::string dir = test::temp_dir("quick_gates");
  const std::string scene = test::source_path("scenes/ground-clip/ground-clip.gltf");
  write_text(dir + "/t.json", R"({"thresholds": [{"metric": "pixel.alpha.max", "method": "spherical-exact", "bound": 1e-3, "reason": "exact"}]})");
  const std::string run = "validate " + scene + " --size 32x32 --metrics pixel --methods spherical-exact,planar --thresholds " + dir + "/t.json";
  EXPECT_EQ(sbv(run + " --gate 'spherical-exact:pixel.alpha.rmse<=1e-4' --gate 'pixel.alpha>0.5<=100%' --out " + dir + "/ok"), 0);
  const nlohmann::json ok = nlohmann::json::parse(read_file(dir + "/ok/results.json"));
  EXPECT_EQ(ok["gates"].size(), 1u + 1u + 2u);  // the file's, one for spherical-exact, one per method
  // Control: planar's clipping seam fails a tight fraction gate.
  EXPECT_EQ(sbv(run + " --gate 'planar:pixel.alpha>0.05<=1%' --out " + dir + "/fail"), 2);
}

// --summary and --csv: the markdown verdict names the failed gate first;
// each CSV row's value reads back as the results.json's, bit for bit. The
// control: a passing run's summary says pass and has no failed row.
TEST(Gates, MarkdownSummaryAndCsvOfEveryGate) {
  const std::string dir = test::temp_dir("summary");
  const std::string scene = test::source_path("scenes/ground-clip/ground-clip.gltf");
  const std::string run = "validate " + scene + " --size 32x32 --metrics pixel --methods spherical,planar --gate 'pixel.alpha>0.05<=5%'"
                          " --gate 'spherical:pixel.radiance.psnr>=20'";
  EXPECT_EQ(sbv(run + " --summary " + dir + "/s.md --csv " + dir + "/s.csv --out " + dir + "/a"), 2);
  const nlohmann::json r = nlohmann::json::parse(read_file(dir + "/a/results.json"));
  const std::string md = read_file(dir + "/s.md");
  EXPECT_EQ(md.rfind("### sbv: **FAIL**", 0), 0u) << md;
  const size_t first_row = md.find("| **FAIL** | planar | `pixel.alpha` |");
  EXPECT_NE(first_row, std::string::npos) << md;
  EXPECT_LT(first_row, md.find("| ok |"));
  std::istringstream csv(read_file(dir + "/s.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "scene,method,metric,kind,bound,warn,value,status,worst_time,worst_x,worst_y,reason");
  size_t rows = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    ASSERT_GE(f.size(), 12u) << line;
    bool found = false;
    for (const auto& g : r["gates"])
      if (g["method"] == f[1] && g["metric"] == f[2]) {
        found = true;
        EXPECT_EQ(std::strtod(f[6].c_str(), nullptr), g["value"].get<double>()) << line;
      }
    EXPECT_TRUE(found) << line;
    ++rows;
  }
  EXPECT_EQ(rows, r["gates"].size());
  EXPECT_EQ(sbv("validate " + scene + " --size 32x32 --metrics pixel --methods spherical --gate 'pixel.alpha>0.05<=50%' --summary " + dir +
                "/p.md --out " + dir + "/b"), 0);
  const std::string pass = read_file(dir + "/p.md");
  EXPECT_EQ(pass.rfind("### sbv: pass", 0), 0u) << pass;
  EXPECT_EQ(pass.find("**FAIL**"), std::string::npos);
}

TEST(Check, BadCandidatesAreRefused) {
  const std::string dir = test::temp_dir("check_bad");
  const std::string scene = test::source_path("scenes/duck-smoke/duck-smoke.gltf");
  ChannelImage img;
  img.width = 96;
  img.height = 64;
  img.names = {"R", "G", "B"};
  img.data.assign(96 * 64 * 3, 0.5f);
  write_exr(dir + "/no_alpha.exr", img);
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/no_alpha.exr --out " + dir + "/o"), 4);  // missing channel
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/missing.exr --out " + dir + "/o"), 4);   // unreadable
  img.names = {"A"};
  img.width = 64;
  img.data.assign(64 * 64, 0.1f);
  write_exr(dir + "/square.exr", img);
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/square.exr --out " + dir + "/o"), 3);  // the Duck's camera is 1.5:1
  EXPECT_FALSE(std::ifstream(dir + "/o/results.json").good()) << "no results for a refused candidate";
  // A renderer's NaN is a failure of the render (exit 2), counted in the results.
  img.width = 96;
  img.data.assign(96 * 64, 0.1f);
  img.data[100] = std::nanf("");
  write_exr(dir + "/nan.exr", img);
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/nan.exr --out " + dir + "/o"), 2);
  const nlohmann::json r = nlohmann::json::parse(read_file(dir + "/o/results.json"));
  EXPECT_EQ(r["results"]["candidate"]["frames"][0]["pixel"]["alpha"]["nan"], 1);
}

TEST(Validate, FailedRunKeepsThePreviousResults) {
  const std::string dir = test::temp_dir("keep");
  const std::string scene = test::source_path("scenes/single-sphere/single-sphere.gltf");
  ASSERT_EQ(sbv("validate " + scene + " --size 32x32 --metrics pixel --out " + dir), 0);
  const std::string before = read_file(dir + "/results.json");
  EXPECT_EQ(sbv("validate " + scene + " --size 32x32 --metrics pixel --thresholds /nonexistent.json --out " + dir), 4);
  EXPECT_EQ(read_file(dir + "/results.json"), before);
  EXPECT_NO_THROW(nlohmann::json::parse(before));
}

// A run writes its folder whole: leftovers of killed runs (staging
// folders, temporaries of processes that are gone) are cleaned, nothing of
// the new run is left beside old results when it fails, and an output that
// cannot be written is refused (exit 5) before any work.
TEST(Output, RunsAreStagedAndLeftoversOfKilledRunsCleaned) {
  const std::string root = test::temp_dir("output");
  const std::string dir = root + "/out";
  const std::string scene = test::source_path("scenes/single-sphere/single-sphere.gltf");
  ASSERT_EQ(sbv("reference " + scene + " --size 16x16 --out " + dir), 0);  // a folder sbv made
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
  EXPECT_EQ(sbv("reference " + scene + " --size 16x16 --camera nope --out " + dir), 4);
  EXPECT_EQ(read_file(dir + "/reference.exr"), before);
  for (const auto& e : std::filesystem::directory_iterator(root)) EXPECT_EQ(e.path().filename(), "out");
  // The output path cannot be a folder: exit 5, nothing rendered.
  write_file_atomic(root + "/file", "x");
  EXPECT_EQ(sbv("reference " + scene + " --size 16x16 --out " + root + "/file"), 5);
  EXPECT_EQ(sbv("reference " + scene + " --size 16x16 --out " + root + "/file/sub"), 5);
}

// A folder that holds one of the run's inputs is refused (exit 4), not
// replaced: the candidate, the scene, a shard's results and the reference
// cache survive. A folder beside them is fine (the control).
TEST(Output, AFolderHoldingAnInputIsNotReplaced) {
  const std::string dir = test::temp_dir("output_inputs");
  const std::string scene = test::source_path("scenes/single-sphere/single-sphere.gltf");
  ASSERT_EQ(sbv("render " + scene + " --size 16x16 --out " + dir + "/r"), 0);
  const std::string candidate = read_file(dir + "/r/render.exr");
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/r/render.exr --out " + dir + "/r"), 4);
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/r/./render.exr --out " + dir + "/r/"), 4);
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/r/render.exr --out " + dir), 4);  // a folder above
  EXPECT_EQ(read_file(dir + "/r/render.exr"), candidate);
  // The scene itself, copied into the output folder.
  make_dirs(dir + "/s");
  write_file_atomic(dir + "/s/scene.gltf", read_file(scene));
  EXPECT_EQ(sbv("reference " + dir + "/s/scene.gltf --size 16x16 --out " + dir + "/s"), 4);
  EXPECT_TRUE(std::filesystem::exists(dir + "/s/scene.gltf"));
  // A shard's results merged into its own folder; the reference cache inside the output.
  ASSERT_EQ(sbv("validate " + scene + " --size 16x16 --metrics pixel --out " + dir + "/v"), 0);
  EXPECT_EQ(sbv("merge " + dir + "/v/results.json --out " + dir + "/v"), 4);
  EXPECT_TRUE(std::filesystem::exists(dir + "/v/results.json"));
  EXPECT_EQ(sbv("validate " + scene + " --size 16x16 --metrics pixel --reference-cache " + dir + "/v/cache --out " + dir + "/v"), 4);
  EXPECT_EQ(sbv("validate " + scene + " --size 16x16 --metrics pixel --reference-cache " + dir + "/v --out " + dir + "/v"), 4);
  EXPECT_TRUE(std::filesystem::exists(dir + "/v/results.json"));
  // The control: a sibling folder whose name starts like the input's.
  EXPECT_EQ(sbv("check " + scene + " --candidate " + dir + "/r/render.exr --out " + dir + "/r2"), 2);
}

// validate copies the frame of a method whose quads are the silhouette
// instead of rendering its coverage-exact frame again: that is only right
// while exact coverage changes nothing for such a method, checked bit for
// bit on every bundled scene (control: for spherical, which draws the far
// quad, exact coverage does change the frame).
TEST(Validate, ExactCoverageChangesNothingForSilhouetteQuads) {
  for (const char* name : {"single-sphere", "ground-clip", "duck-smoke", "flythrough", "explosion"}) {
    const Scene scene = load_bundled(name);
    auto frame = [&](const char* method, bool exact) {
      SplatOptions o;
      o.method = splat_method(method);
      o.exact_coverage = exact;
      return render_splat(scene, 0, 1.5, 64, 48, o, nullptr).data;
    };
    EXPECT_EQ(frame("spherical-exact", false), frame("spherical-exact", true)) << name;
    EXPECT_NE(frame("spherical", false), frame("spherical", true)) << name;
  }
}

}  // namespace
}  // namespace sbv
