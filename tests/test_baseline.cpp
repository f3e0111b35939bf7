// sbv baseline: margins in closed form, and baseline -> the same run
// passes -> a worse renderer fails; an update keeps hand-written gates.
#include <sbv/app/baseline.h>

#include "test_util.h"
#include <sbv/util/error.h>

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

namespace sbv {
namespace {

TEST(Baseline, MarginsInClosedForm) {
  const BaselineMargin m{0.1, 1e-7, 16};
  EXPECT_DOUBLE_EQ(margin_bound(2.0, false, m), 2.2);           // relative
  EXPECT_DOUBLE_EQ(margin_bound(2.0, true, m), 1.8);            // PSNR: below
  EXPECT_DOUBLE_EQ(margin_bound(0.0, false, m), 1e-7);          // absolute, for a zero
  const BaselineMargin ulps{0.0, 0.0, 16};
  EXPECT_DOUBLE_EQ(margin_bound(1.0, false, ulps), 1.0 + 16 * std::ldexp(1.0, -23));  // float32 ulp of 1
  const BaselineMargin p = parse_margin("rel=0.05,ulps=4");
  EXPECT_EQ(p.relative, 0.05);
  EXPECT_EQ(p.ulps, 4);
  EXPECT_EQ(p.absolute, 1e-7);  // left at its default
  for (const char* bad : {"rel", "rel=-1", "rel=x", "tol=0.1", "rel=0.1,", "abs=inf"}) EXPECT_THROW(parse_margin(bad), Error) << bad;
}

std::string read(const std::string& p) {
  std::ifstream f(p);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

TEST(Baseline, SameRunPassesWorseRendererFailsUpdateKeepsHandWritten) {
  const std::string dir = test::temp_dir("baseline");
  const std::string scene = test::source_path("scenes/ground-clip/ground-clip.gltf");
  const std::string run = "validate " + scene + " --size 48x48 --metrics pixel,clipping --methods spherical,spherical-exact,planar";
  ASSERT_EQ(test::run_sbv(run + " --out " + dir + "/a"), 0);
  ASSERT_EQ(test::run_sbv("baseline " + dir + "/a --out " + dir + "/t.json"), 0);
  const nlohmann::json t = nlohmann::json::parse(read(dir + "/t.json"));
  // Every method's headline values (5 pixel + clipping score each) and the reference's bounds.
  EXPECT_EQ(t["thresholds"].size(), 3u * 5u + 3u);
  EXPECT_EQ(t["run"]["size"], nlohmann::json({48, 48}));
  for (const auto& g : t["thresholds"]) EXPECT_EQ(g["reason"].get<std::string>().rfind("baseline of ", 0), 0u) << g.dump();
  // The same run holds every gate (the renderers are deterministic).
  EXPECT_EQ(test::run_sbv(run + " --thresholds " + dir + "/t.json --out " + dir + "/b"), 0);
  // A worse renderer (particles at half resolution) fails them: exit 2.
  EXPECT_EQ(test::run_sbv(run + " --particle-scale 2 --thresholds " + dir + "/t.json --out " + dir + "/c"), 2);
  const nlohmann::json c = nlohmann::json::parse(read(dir + "/c/results.json"));
  EXPECT_GT(c["gate_summary"]["failed"].get<int>(), 0);
  // Writing over an existing file needs --update: exit 4, the file unchanged.
  EXPECT_EQ(test::run_sbv("baseline " + dir + "/c --out " + dir + "/t.json"), 4);
  EXPECT_EQ(nlohmann::json::parse(read(dir + "/t.json")), t);
  // Update: a hand-written gate is kept as written and replaces the
  // generated one on its metric and method; generated gates are renewed.
  nlohmann::json edited = t;
  const nlohmann::json hand = {{"metric", "pixel.alpha.max"}, {"method", "spherical-exact"}, {"bound", 0.5}, {"reason", "set by hand"}};
  edited["thresholds"].push_back(hand);
  std::ofstream(dir + "/t.json") << edited.dump(1);
  ASSERT_EQ(test::run_sbv("baseline " + dir + "/c --update --out " + dir + "/t.json"), 0);
  const nlohmann::json u = nlohmann::json::parse(read(dir + "/t.json"));
  EXPECT_EQ(u["thresholds"][0], hand);
  int same_pair = 0;
  for (const auto& g : u["thresholds"]) same_pair += g["metric"] == "pixel.alpha.max" && g["method"] == "spherical-exact";
  EXPECT_EQ(same_pair, 1);
  EXPECT_EQ(u["thresholds"].size(), t["thresholds"].size());
  EXPECT_EQ(u["run"]["particle_scale"], 2);  // the new run is recorded
  // The updated baseline holds on the run it was made from.
  EXPECT_EQ(test::run_sbv(run + " --particle-scale 2 --thresholds " + dir + "/t.json --out " + dir + "/d"), 0);
}

// sbv diff: a run against itself holds everything (exit 0); against a
// worse renderer it flags regressions (exit 2) and the option that
// differs; a wide margin lets the same pair through with a warning
// (exit 1: the runs differ) -- the control that the margin is read.
TEST(Diff, RunsAgainstEachOther) {
  const std::string dir = test::temp_dir("diff");
  const std::string scene = test::source_path("scenes/ground-clip/ground-clip.gltf");
  const std::string run = "validate " + scene + " --size 40x40 --metrics pixel --methods spherical,planar";
  ASSERT_EQ(test::run_sbv(run + " --out " + dir + "/a"), 0);
  ASSERT_EQ(test::run_sbv(run + " --particle-scale 2 --out " + dir + "/b"), 0);
  const std::string out = dir + "/d.json";
  EXPECT_EQ(test::run_sbv("diff " + dir + "/a " + dir + "/a/results.json --format json", out), 0);
  nlohmann::json d = nlohmann::json::parse(read(out));
  EXPECT_EQ(d["summary"]["compared"], 2 * 4 + 3);  // 4 pixel columns per method, 3 reference bounds
  EXPECT_EQ(d["summary"]["regressed"], 0);
  EXPECT_EQ(test::run_sbv("diff " + dir + "/a " + dir + "/b --format json", out), 2);
  d = nlohmann::json::parse(read(out));
  EXPECT_GT(d["summary"]["regressed"].get<int>(), 0);
  bool spherical_rmse = false;
  for (const auto& r : d["rows"])
    if (r["method"] == "spherical" && r["metric"] == "pixel.alpha.rmse") {
      spherical_rmse = r["status"] == "regressed";
      EXPECT_DOUBLE_EQ(r["change"].get<double>(), r["b"].get<double>() - r["a"].get<double>());
    }
  EXPECT_TRUE(spherical_rmse);
  ASSERT_EQ(d["option_differences"].size(), 1u);
  EXPECT_NE(d["option_differences"][0].get<std::string>().find("particle_scale"), std::string::npos);
  EXPECT_EQ(test::run_sbv("diff " + dir + "/a " + dir + "/b --margin rel=1000 --format json", out), 1);
  EXPECT_EQ(nlohmann::json::parse(read(out))["summary"]["regressed"], 0);
  // The markdown table for a pull request: a header and a flagged row.
  EXPECT_EQ(test::run_sbv("diff " + dir + "/a " + dir + "/b --format markdown", out), 2);
  const std::string md = read(out);
  EXPECT_EQ(md.rfind("| method | metric |", 0), 0u) << md;
  EXPECT_NE(md.find("**regressed**"), std::string::npos);
}

}  // namespace
}  // namespace sbv
