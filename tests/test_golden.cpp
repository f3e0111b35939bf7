// Output identity across refactors: every bundled scene rendered by every
// method under several option sets, its reference, its fragment log and
// its validation results (timings and paths removed) are hashed and
// compared with tests/data/golden.txt. A line that changes means an output
// bit changed; a change that is meant must say so in its commit and rewrite
// the file with SBV_UPDATE_GOLDEN=1. New rows (a new method) only add lines.
#include <sbv/app/validation.h>
#include <sbv/scene/gltf_load.h>
#include <sbv/splat/splat.h>
#include "test_util.h"
#include <sbv/trace/reference.h>
#include <sbv/util/hash.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

namespace sbv {
namespace {

using Hash = Fnv1a;

std::string hash_image(const ChannelImage& img) {
  Hash h;
  h.add(&img.width, sizeof img.width);
  h.add(&img.height, sizeof img.height);
  for (const std::string& n : img.names) h.add(n + "\n");
  h.add(img.data.data(), img.data.size() * sizeof(float));
  return h.hex();
}

// The fragment log as a set: sorted by pixel and particle, since the order
// in which a band draws a splat's pixels (spans or triangles) is free.
std::string hash_log(std::vector<SplatFragment> log) {
  std::sort(log.begin(), log.end(), [](const SplatFragment& a, const SplatFragment& b) {
    return std::tie(a.y, a.x, a.system, a.index) < std::tie(b.y, b.x, b.system, b.index);
  });
  Hash h;
  for (const SplatFragment& f : log) {
    const int i[4] = {f.x, f.y, f.system, f.index};
    const float v[2] = {f.ds, f.alpha};
    h.add(i, sizeof i);
    h.add(v, sizeof v);
  }
  return h.hex();
}

// Drops what may differ between runs and checkouts (timings, the path) and
// the run's metadata (its options, recorded since), keeping every measured
// value.
void strip(nlohmann::json& j) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end();) {
      if (it.key().find("seconds") != std::string::npos || it.key() == "scene" || it.key() == "options") it = j.erase(it);
      else strip(*it++);
    }
  } else if (j.is_array()) {
    for (auto& e : j) strip(e);
  }
}

struct GoldenScene {
  const char* name;
  double t0, t1;  // two frames, for popping
};
constexpr GoldenScene kGoldenScenes[] = {
    {"single-sphere", 0.0, 0.0}, {"ground-clip", 0.0, 0.0}, {"duck-smoke", 0.0, 0.0}, {"flythrough", 1.5, 1.52}};

// The option sets every method is rendered with.
struct Variant {
  const char* name;
  void (*apply)(SplatOptions&);
};
const Variant kVariants[] = {
    {"default", [](SplatOptions&) {}},
    {"scale2-nearest", [](SplatOptions& o) { o.particle_scale = 2; o.upsample = Upsample::nearest_depth; }},
    {"scale4-storage", [](SplatOptions& o) { o.particle_scale = 4; o.distance_half = true; o.target_8bit = true; }},
    {"analytic-phase", [](SplatOptions& o) { o.phase_table = false; }},
    {"exact-d-centre", [](SplatOptions& o) { o.exact_d = true; o.exact_centre = true; }},
    {"exact-coverage", [](SplatOptions& o) { o.exact_coverage = true; }},
};

// The methods whose outputs were fixed before the method table existed.
const char* const kGoldenMethods[] = {"planar", "soft", "spherical-article", "spherical", "spherical-exact"};

std::map<std::string, std::string> compute() {
  std::map<std::string, std::string> out;
  for (const GoldenScene& gs : kGoldenScenes) {
    const std::string file = test::source_path(std::string("scenes/") + gs.name + "/" + gs.name + ".gltf");
    const Scene scene = load_gltf(file);
    const int W = 64, H = 48;
    const std::string key = std::string(gs.name) + " ";
    ReferenceOptions ro;
    ro.blend = true;
    out[key + "reference"] = hash_image(render_reference(scene, 0, gs.t0, W, H, ro, nullptr));
    for (const char* mname : kGoldenMethods) {
      const SplatMethod m = splat_method(mname);
      for (const Variant& v : kVariants) {
        SplatOptions o;
        o.method = m;
        v.apply(o);
        std::vector<SplatFragment> log;
        out[key + mname + " " + v.name] = hash_image(render_splat(scene, 0, gs.t0, W, H, o, nullptr, &log));
        if (std::string(v.name) == "default") out[key + mname + " fragments"] = hash_log(log);
      }
    }
    ValidateOptions vo;
    vo.width = 40;
    vo.height = 32;
    vo.times = gs.t0 == gs.t1 ? std::vector<double>{gs.t0} : std::vector<double>{gs.t0, gs.t1};
    vo.metrics = {"pixel", "fragment", "coverage", "budget", "clipping", "popping"};  // the groups of the golden run
    for (const char* mname : kGoldenMethods) vo.methods.push_back(splat_method(mname));
    for (int scale : {1, 2}) {
      vo.base.particle_scale = scale;
      ValidateOutput r = run_validation(scene, vo);
      strip(r.results);
      Hash h;
      h.add(r.results.dump());
      out[key + "validate scale" + std::to_string(scale)] = h.hex();
    }
  }
  return out;
}

TEST(Golden, OutputsAreUnchanged) {
  const std::string path = test::source_path("tests/data/golden.txt");
  const std::map<std::string, std::string> now = compute();
  if (std::getenv("SBV_UPDATE_GOLDEN")) {
    std::ostringstream s;
    s << "# Hashes of sbv's outputs (tests/test_golden.cpp). Rewrite with SBV_UPDATE_GOLDEN=1 only\n"
         "# when a change of output bits is meant, and say which lines changed and why.\n";
    for (const auto& [k, v] : now) s << k << " = " << v << "\n";
    write_file_atomic(path, s.str());
    GTEST_SKIP() << "rewrote " << path;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in) << "missing " << path;
  std::map<std::string, std::string> golden;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const size_t eq = line.find(" = ");
    ASSERT_NE(eq, std::string::npos) << line;
    golden[line.substr(0, eq)] = line.substr(eq + 3);
  }
  for (const auto& [k, v] : golden) {
    auto it = now.find(k);
    if (it == now.end()) ADD_FAILURE() << "no longer computed: " << k;
    else EXPECT_EQ(it->second, v) << "output changed: " << k;
  }
  for (const auto& [k, v] : now)
    if (!golden.count(k)) ADD_FAILURE() << "not in golden.txt: " << k << " (rewrite with SBV_UPDATE_GOLDEN=1)";
}

}  // namespace
}  // namespace sbv
