// The particle schema's two spellings (docs/scenes.md, "Particle schema"): the
// SBV_particles extension every bundled scene is written in, and the
// older extras form, still read with a warning. On every model under
// scenes/ the extras form loads into the same particles as the extension.
#include <sbv/scene/gltf_load.h>
#include <sbv/scene/scene_info.h>
#include "test_util.h"
#include <sbv/util/atomic_file.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <string>

namespace sbv {
namespace {

using nlohmann::json;

// The file rewritten in the deprecated extras form: every particle
// primitive (test::particles_to_extras_form), the extension no longer
// listed.
json to_extras_form(json d, int* converted) {
  for (json& mesh : d["meshes"])
    for (json& prim : mesh["primitives"]) *converted += test::particles_to_extras_form(prim) ? 1 : 0;
  if (d.contains("extensionsUsed")) {
    json used = json::array();
    for (const json& e : d["extensionsUsed"])
      if (e != "SBV_particles") used.push_back(e);
    d["extensionsUsed"] = used;
  }
  return d;
}

void expect_same_particles(const Scene& a, const Scene& b, const std::string& where) {
  ASSERT_EQ(a.particles.size(), b.particles.size()) << where;
  EXPECT_EQ(a.details.size(), b.details.size()) << where;
  for (size_t i = 0; i < a.particles.size(); ++i) {
    const ParticleSystem &p = a.particles[i], &q = b.particles[i];
    const std::string w = where + " system " + std::to_string(i);
    EXPECT_EQ(p.kind, q.kind) << w;
    EXPECT_EQ(p.g, q.g) << w;
    EXPECT_EQ(p.node, q.node) << w;
    EXPECT_EQ(p.positions, q.positions) << w;
    EXPECT_EQ(p.radius, q.radius) << w;
    EXPECT_EQ(p.density, q.density) << w;
    EXPECT_EQ(p.albedo, q.albedo) << w;
    EXPECT_EQ(p.temperature, q.temperature) << w;
    EXPECT_EQ(p.detail.texture, q.detail.texture) << w;
    EXPECT_EQ(p.detail.scale, q.detail.scale) << w;
    EXPECT_EQ(p.detail.amplitude, q.detail.amplitude) << w;
    EXPECT_EQ(p.detail.t1, q.detail.t1) << w;
    EXPECT_EQ(p.detail_at, q.detail_at) << w;
    ASSERT_EQ(p.targets.size(), q.targets.size()) << w;
    for (size_t k = 0; k < p.targets.size(); ++k) {
      EXPECT_EQ(p.targets[k].position, q.targets[k].position) << w;
      EXPECT_EQ(p.targets[k].radius, q.targets[k].radius) << w;
      EXPECT_EQ(p.targets[k].density, q.targets[k].density) << w;
      EXPECT_EQ(p.targets[k].albedo, q.targets[k].albedo) << w;
      EXPECT_EQ(p.targets[k].temperature, q.targets[k].temperature) << w;
    }
  }
}

TEST(ParticleSchema, ExtrasFormLoadsTheSameParticlesWithAWarning) {
  int scenes_with_particles = 0, with_targets = 0, with_detail = 0;
  for (const std::string& path : test::every_model()) {
    if (std::filesystem::path(path).extension() != ".gltf") continue;  // GLBs: the real models, no particles
    const Scene ext = load_gltf(path);
    EXPECT_TRUE(ext.warnings.empty()) << path << ": " << (ext.warnings.empty() ? "" : ext.warnings[0]);
    int converted = 0;
    const json legacy = to_extras_form(json::parse(read_file(path)), &converted);
    if (converted == 0) {
      EXPECT_TRUE(ext.particles.empty()) << path;
      continue;
    }
    ++scenes_with_particles;
    const std::string text = legacy.dump();
    const Scene old = load_gltf_memory(path, std::filesystem::path(path).parent_path().string(),
                                       std::vector<unsigned char>(text.begin(), text.end()));
    expect_same_particles(ext, old, path);
    // One warning per converted primitive, naming it and the extension.
    EXPECT_EQ(old.warnings.size(), size_t(converted)) << path;
    for (const std::string& w : old.warnings) {
      EXPECT_NE(w.find("/meshes/"), std::string::npos) << w;
      EXPECT_NE(w.find("SBV_particles"), std::string::npos) << w;
    }
    EXPECT_EQ(scene_info(old)["warnings"].size(), old.warnings.size()) << path;
    EXPECT_NE(scene_info_text(scene_info(old)).find("warning     /meshes/"), std::string::npos) << path;
    // info names morph attributes as each file does: _SBV_ in the
    // extension, _ in the older form (the same systems, so the same order).
    const json a = scene_info(ext)["particle_systems"], b = scene_info(old)["particle_systems"];
    for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
      if (!a[i].contains("morph")) continue;
      for (const auto& n : a[i]["morph"]["attributes"])
        EXPECT_TRUE(n == "POSITION" || n.get<std::string>().rfind("_SBV_", 0) == 0) << path << ": " << n;
      for (const auto& n : b[i]["morph"]["attributes"])
        EXPECT_TRUE(n == "POSITION" || n.get<std::string>().rfind("_SBV_", 0) != 0) << path << ": " << n;
      EXPECT_EQ(a[i]["morph"]["attributes"].size(), b[i]["morph"]["attributes"].size()) << path;
    }
    for (const ParticleSystem& ps : ext.particles) {
      with_targets += !ps.targets.empty();
      with_detail += ps.detail.texture >= 0;
    }
  }
  // The general case: every bundled scene with particles, morph targets
  // and detail textures among them.
  EXPECT_GE(scenes_with_particles, 5);
  EXPECT_GE(with_targets, 1);
  EXPECT_GE(with_detail, 1);
}

TEST(ParticleSchema, TheExtensionIsUsedNotRequiredAndNoPrimitiveUsesExtras) {
  for (const std::string& path : test::every_model()) {
    if (std::filesystem::path(path).extension() != ".gltf" || path.find("/scenes/real/") != std::string::npos) continue;
    const json d = json::parse(read_file(path));
    bool particles = false;
    for (const json& mesh : d["meshes"])
      for (const json& prim : mesh["primitives"]) {
        EXPECT_FALSE(prim.contains("extras") && prim["extras"].contains("kind")) << path;
        particles |= prim.contains("extensions") && prim["extensions"].contains("SBV_particles");
      }
    if (!particles) continue;
    const json used = d.value("extensionsUsed", json::array());
    EXPECT_NE(std::find(used.begin(), used.end(), "SBV_particles"), used.end()) << path;
    const json required = d.value("extensionsRequired", json::array());
    EXPECT_EQ(std::find(required.begin(), required.end(), "SBV_particles"), required.end()) << path;
  }
}

}  // namespace
}  // namespace sbv
