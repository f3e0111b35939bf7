// `sbv pareto`: the front against points worked out by hand and against an
// independent sweep on random points; a small sweep whose errors equal a
// plain validation of the same options; its pages drawn from its JSON.
// `sbv scaling`: the fit against a power law, the generated scenes' sizes,
// and a scene that lacks meshes or particles paying nothing for them.
#include <sbv/app/pareto.h>
#include <sbv/app/scaling.h>
#include "pareto_report.h"
#include <sbv/scene/gltf_load.h>
#include "test_util.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace sbv {
namespace {

using Points = std::vector<std::pair<double, double>>;

TEST(Pareto, FrontOfPointsWorkedOutByHand) {
  const double nan = std::nan("");
  // (time, error): 0 and 2 trade time for error; 1 is beaten by 0 on both;
  // 3 ties 0's time with a larger error; 4 duplicates 2 (neither beats the
  // other); 5 is not finite.
  const Points p = {{1, 5}, {2, 6}, {3, 1}, {1, 7}, {3, 1}, {nan, 0}, {0.5, nan}};
  const std::vector<bool> f = pareto_front(p);
  EXPECT_EQ(f, (std::vector<bool>{true, false, true, false, true, false, false}));
  EXPECT_TRUE(pareto_front({}).empty());
  EXPECT_EQ(pareto_front({{1, 1}}), std::vector<bool>{true});
}

// An independent front: sort by time (then error), sweep keeping the best
// error so far; a point is on the front if its error is below everything
// strictly faster, and no equally fast point has a smaller error.
std::vector<bool> sweep_front(const Points& p) {
  std::vector<size_t> order(p.size());
  for (size_t i = 0; i < p.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return p[a] < p[b]; });
  std::vector<bool> f(p.size(), false);
  double best = INFINITY;
  for (size_t k = 0; k < order.size();) {
    size_t e = k;  // the run of equal times
    while (e < order.size() && p[order[e]].first == p[order[k]].first) ++e;
    const double run_best = p[order[k]].second;  // sorted: the run's smallest error first
    for (size_t q = k; q < e; ++q) f[order[q]] = p[order[q]].second == run_best && run_best < best;
    best = std::min(best, run_best);
    k = e;
  }
  return f;
}

TEST(Pareto, FrontEqualsAnIndependentSweepOnRandomPoints) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    Points p(size_t(1 + rng() % 40));
    for (auto& [t, e] : p) t = double(rng() % 12), e = double(rng() % 12);  // many ties
    EXPECT_EQ(pareto_front(p), sweep_front(p)) << "trial " << trial;
  }
}

// The sweep's small grid on ground-clip: 3 methods x (1/1 + 1/2 with two
// filters) at 48 x 48 over 2 frames.
ParetoOptions small_grid() {
  ParetoOptions o;
  o.width = o.height = 48;
  o.times = {0.0, 0.02};
  o.methods = {find_splat_method("planar"), find_splat_method("spherical"), find_splat_method("spherical-exact")};
  o.scales = {1, 2};
  o.target_8bit = {false};
  o.distance_half = {false};
  o.repeats = 1;
  return o;
}

TEST(Pareto, SweepErrorsAreThoseOfAPlainValidation) {
  const Scene s = load_gltf(test::source_path("scenes/ground-clip/ground-clip.gltf"));
  const ParetoOptions o = small_grid();
  const nlohmann::json j = run_pareto(s, o);
  ASSERT_EQ(j["points"].size(), 9u);  // the 1/1 target has one filter
  EXPECT_EQ(j["schema"], "sbv-pareto/1");
  // Every measure the 2 frames allow, but FLIP.
  std::vector<std::string> names;
  for (const auto& m : j["measures"]) names.push_back(m["name"]);
  EXPECT_EQ(names, (std::vector<std::string>{"alpha_rmse", "radiance_psnr", "clipping", "popping", "coverage_missed"}));
  // The 1/2 nearest-depth points against validate at the same options,
  // without the shared references: the same numbers.
  ValidateOptions vo;
  vo.width = vo.height = 48;
  vo.times = o.times;
  vo.methods = o.methods;
  vo.metrics = {"pixel", "clipping", "popping", "coverage"};
  vo.base.particle_scale = 2;
  vo.base.upsample = Upsample::nearest_depth;
  const nlohmann::json v = run_validation(s, vo).results["results"];
  int compared = 0;
  for (const auto& p : j["points"]) {
    if (p["particle_scale"] != 2 || p["upsample"] != "nearest-depth") continue;
    const auto& r = v[p["method"].get<std::string>()];
    const double a = 0.5 * (r["frames"][0]["pixel"]["alpha"]["rmse"].get<double>() + r["frames"][1]["pixel"]["alpha"]["rmse"].get<double>());
    EXPECT_DOUBLE_EQ(p["errors"]["alpha_rmse"].get<double>(), a) << p["label"];
    EXPECT_EQ(p["errors"]["popping"], r["popping"]["score"]) << p["label"];
    ++compared;
  }
  EXPECT_EQ(compared, 3);
  // The fronts are pareto_front of the points; the exact interval at full
  // resolution is the most accurate in alpha, so it is on that front.
  for (const auto& m : j["measures"]) {
    const std::string name = m["name"];
    Points xy;
    for (const auto& p : j["points"]) {
      const auto& e = p["errors"][name];
      const double err = e.is_number() ? e.get<double>() : std::nan("");
      xy.push_back({p["seconds"]["median"].get<double>(), m["higher_is_better"].get<bool>() ? -err : err});
    }
    const std::vector<bool> f = pareto_front(xy);
    std::vector<size_t> idx;
    for (size_t i = 0; i < f.size(); ++i)
      if (f[i]) idx.push_back(i);
    EXPECT_EQ(j["fronts"][name].get<std::vector<size_t>>(), idx) << name;
  }
  bool exact_on_front = false;
  for (const auto& i : j["fronts"]["alpha_rmse"]) exact_on_front |= j["points"][i.get<size_t>()]["label"] == "spherical-exact 1/1";
  EXPECT_TRUE(exact_on_front);
  // Fig. 5.1.8: the full target is the unit of each method's ratios.
  for (const auto& f : j["article_fig_5_1_8"]) {
    ASSERT_EQ(f["targets"].size(), 2u);
    EXPECT_EQ(f["targets"][0]["ratio"], 1.0);
    EXPECT_EQ(f["targets"][1]["article_fps"], 40.0);
  }
}

TEST(Pareto, PagesDrawEveryPointAndTheFront) {
  const Scene s = load_gltf(test::source_path("scenes/ground-clip/ground-clip.gltf"));
  const nlohmann::json j = run_pareto(s, small_grid());
  for (const auto& m : j["measures"]) {
    const std::string name = m["name"], svg = pareto_svg(j, name);
    size_t circles = 0, drawable = 0;
    for (size_t at = svg.find("<circle cx"); at != std::string::npos; at = svg.find("<circle cx", at + 1)) ++circles;
    for (const auto& p : j["points"]) {
      const auto& e = p["errors"][name];
      drawable += e.is_number() && (!m["log_axis"].get<bool>() || e.get<double>() > 0);
    }
    EXPECT_EQ(circles, drawable + j["grid"]["methods"].size()) << name;  // the points and the legend's
    EXPECT_EQ(svg.find("class=\"front\"") != std::string::npos, !j["fronts"][name].empty()) << name;
  }
  const std::string html = pareto_html(j);
  for (const auto& p : j["points"]) EXPECT_NE(html.find(p["label"].get<std::string>()), std::string::npos) << p["label"];
  EXPECT_NE(html.find("Fig. 5.1.8"), std::string::npos);
}

TEST(Pareto, TimingNoiseThatDecidesTheFrontIsSaid) {
  const Scene s = load_gltf(test::source_path("scenes/ground-clip/ground-clip.gltf"));
  nlohmann::json j = run_pareto(s, small_grid());
  // No spread at all: every front point is faster than all more accurate ones.
  for (auto& p : j["points"]) p["seconds"]["min"] = p["seconds"]["max"] = p["seconds"]["median"];
  EXPECT_EQ(pareto_html(j).find("class=\"noise\""), std::string::npos);
  // The front's fastest point (its least accurate) with a slowest repetition
  // slower than everything: a more accurate point was as fast as it.
  std::vector<size_t> front = j["fronts"]["alpha_rmse"].get<std::vector<size_t>>();
  ASSERT_GE(front.size(), 2u);
  const size_t fastest = *std::min_element(front.begin(), front.end(), [&](size_t a, size_t b) {
    return j["points"][a]["seconds"]["median"].get<double>() < j["points"][b]["seconds"]["median"].get<double>();
  });
  j["points"][fastest]["seconds"]["max"] = 1e9;
  const std::string html = pareto_html(j);
  EXPECT_NE(html.find("<p class=\"noise\" data-measure=\"alpha_rmse\">"), std::string::npos);
  EXPECT_NE(html.find(j["points"][fastest]["label"].get<std::string>() + ")"), std::string::npos);
}

TEST(Pareto, ABadGridIsRefusedBeforeAnyWork) {
  const Scene s = load_gltf(test::source_path("scenes/ground-clip/ground-clip.gltf"));
  auto field_of = [&](const std::function<void(ParetoOptions&)>& breakit) {
    ParetoOptions o = small_grid();
    breakit(o);
    try {
      run_pareto(s, o);
    } catch (const Error& e) {
      return e.where().path;
    }
    return std::string("no error");
  };
  EXPECT_EQ(field_of([](ParetoOptions& o) { o.scales = {3}; }), "scales");
  EXPECT_EQ(field_of([](ParetoOptions& o) { o.upsample.clear(); }), "grid");
  EXPECT_EQ(field_of([](ParetoOptions& o) { o.repeats = 0; }), "repeats");
  EXPECT_EQ(field_of([](ParetoOptions& o) { o.measures = {"nope"}; }), "measures");
  EXPECT_EQ(field_of([](ParetoOptions& o) { o.times = {0.0}, o.measures = {"popping"}; }), "measures");
}

TEST(Scaling, FittedExponentOfAPowerLaw) {
  std::vector<double> x, y;
  for (double v : {10.0, 100.0, 1e3, 1e4}) x.push_back(v), y.push_back(3.0 * std::pow(v, 1.5));
  EXPECT_NEAR(fitted_exponent(x, y), 1.5, 1e-12);
  x.push_back(-1.0), y.push_back(5.0);  // not positive: left out
  EXPECT_NEAR(fitted_exponent(x, y), 1.5, 1e-12);
  EXPECT_TRUE(std::isnan(fitted_exponent({1.0}, {2.0})));
  EXPECT_TRUE(std::isnan(fitted_exponent({2.0, 2.0}, {1.0, 3.0})));  // one x: no slope
}

TEST(Scaling, GeneratedScenesHaveTheSizeTheyAreFor) {
  for (const ScalingAxis& a : scaling_axes()) {
    SCOPED_TRACE(a.name);
    ASSERT_FALSE(a.quick_sizes.empty());
    for (double size : a.quick_sizes) {
      const Scene s = a.scene(size);
      size_t triangles = 0;
      for (const Mesh& m : s.meshes) triangles += triangle_count(m);
      const std::string name = a.name;
      if (name == "particles") {
        EXPECT_EQ(double(particle_count(s)), size);
      } else if (name == "triangles") {
        EXPECT_NEAR(double(triangles), size, 0.05 * size);
      } else {
        EXPECT_EQ(double(a.side(size)) * a.side(size), size);
      }
    }
  }
}

TEST(Scaling, AScenePaysNothingForWhatItLacks) {
  ScalingOptions o;
  o.axes = {"particles", "triangles"};
  o.quick = true;
  o.repeats = 1;
  const nlohmann::json j = run_scaling(o);
  ASSERT_EQ(j["axes"].size(), 2u);
  for (const auto& p : j["axes"][0]["points"]) {  // particles, no meshes
    EXPECT_FALSE(p["reference"]["triangle_bvh"].get<bool>());
    EXPECT_FALSE(p["renderer"]["opaque_pass"].get<bool>());
    EXPECT_GT(p["reference"]["particle_rays"].get<double>(), 0.0);
    // About 7 particles a ray at every count (the radii shrink with it).
    EXPECT_NEAR(p["reference"]["segments_per_ray"].get<double>(), 7.0, 2.5) << p["size"];
  }
  for (const auto& p : j["axes"][1]["points"]) {  // triangles, no particles
    EXPECT_TRUE(p["reference"]["triangle_bvh"].get<bool>());
    EXPECT_FALSE(p["reference"]["sphere_bvh"].get<bool>());
    EXPECT_EQ(p["reference"]["particle_rays"], 0);
    EXPECT_EQ(p["renderer"]["fragments"], 0);
  }
  for (const auto& a : j["axes"]) {
    EXPECT_TRUE(a["exponent"]["reference"].is_number());
    EXPECT_TRUE(a["exponent"]["renderer"].is_number());
  }
  const std::string html = scaling_html(j);
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_NE(scaling_svg(j, "particles").find("class=\"curve\""), std::string::npos);
  EXPECT_TRUE(scaling_svg(j, "nope").empty());
}

TEST(Scaling, UnknownAxisIsRefused) {
  ScalingOptions o;
  o.axes = {"voxels"};
  EXPECT_THROW(run_scaling(o), Error);
}

}  // namespace
}  // namespace sbv
