// Writes sbv's bundled scenes (scenes/README.md says what each is for).
//   sbv_make_scenes OUT_DIR DUCK_GLTF
// writes OUT_DIR/<name>/<name>.gltf for every scene; the committed files
// under scenes/ are this program's output (a test regenerates and compares).
#include "gltf_builder.h"
#include "util/atomic_file.h"
#include "util/error.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

namespace {
using nlohmann::json;
using sbv::vec3;
using sbv::scenes::Builder;
using sbv::scenes::Rng;
using sbv::scenes::look_at;

// One smoke particle of radius 1 at the origin, the camera 5 units away on +Z.
std::string single_sphere() {
  Builder b(sbv::scenes::new_doc());
  Builder::Particles ps{{vec3(0.0)}, {1.0}, {1.0}, {0.2}, {}};
  const int m = b.add_particles("sphere", "smoke", 0.0, ps);
  b.add_node({{"name", "sphere"}, {"mesh", m}});
  const int cam = b.add_camera("camera", 0.5, 1.0, 0.1, 0.0);
  b.add_node({{"name", "camera"}, {"translation", {0.0, 0.0, 5.0}}, {"camera", cam}});
  b.add_sun(vec3(-0.3, -1.0, -0.5), 2.0);
  return b.finish();
}

// Smoke particles half sunk into a ground plane, a row touching a wall.
std::string ground_clip() {
  Builder b(sbv::scenes::new_doc());
  const int grey = b.add_material("ground", vec3(0.6, 0.6, 0.55));
  const int wall_mat = b.add_material("wall", vec3(0.55, 0.45, 0.4));
  const int ground = b.add_quad("ground", vec3(0, 0, 0), vec3(0, 0, -8), vec3(-8, 0, 0), grey);
  const int wall = b.add_quad("wall", vec3(0, 4, -4), vec3(8, 0, 0), vec3(0, 4, 0), wall_mat);
  b.add_node({{"name", "ground"}, {"mesh", ground}});
  b.add_node({{"name", "wall"}, {"mesh", wall}});
  Builder::Particles ps;
  for (int i = 0; i < 5; ++i) {  // centres slightly above the ground: half sunk
    ps.p.push_back(vec3(-3.0 + 1.5 * i, 0.15, 0.0));
    ps.r.push_back(0.8);
    ps.tau.push_back(1.5);
  }
  for (int i = 0; i < 4; ++i) {  // centres 0.3 in front of the wall: cut by it
    ps.p.push_back(vec3(-2.25 + 1.5 * i, 1.6, -3.7));
    ps.r.push_back(0.9);
    ps.tau.push_back(1.2);
  }
  ps.albedo.assign(ps.p.size(), 0.5);
  const int m = b.add_particles("clipped-smoke", "smoke", 0.0, ps);
  b.add_node({{"name", "smoke"}, {"mesh", m}});
  // Far away with a narrow field of view: quads of half-size r then nearly
  // cover each sphere's silhouette, so the seam is clipping, not coverage.
  const int cam = b.add_camera("camera", 0.32, 1.0, 0.5, 0.0);
  const vec3 eye(0.0, 6.0, 17.0);
  b.add_node({{"name", "camera"}, {"translation", {eye.x, eye.y, eye.z}}, {"rotation", look_at(eye, vec3(0, 0.6, -1))}, {"camera", cam}});
  b.add_sun(vec3(-0.4, -1.0, -0.6), 1.2);
  return b.finish();
}

// A camera animated from outside a particle cloud into it and through it.
std::string flythrough() {
  Builder b(sbv::scenes::new_doc());
  const int grey = b.add_material("ground", vec3(0.5, 0.5, 0.5));
  const int ground = b.add_quad("ground", vec3(0, -3, 0), vec3(0, 0, -20), vec3(-20, 0, 0), grey);
  b.add_node({{"name", "ground"}, {"mesh", ground}});
  Rng rng{0x5eed5eedull};
  Builder::Particles ps;
  for (int i = 0; i < 300; ++i) {
    ps.p.push_back(vec3(rng.range(-3, 3), rng.range(-2, 2), rng.range(-6, 6)));
    ps.r.push_back(rng.range(0.4, 1.0));
    ps.tau.push_back(rng.range(0.3, 1.0));
  }
  const int m = b.add_particles("cloud", "dust", 0.3, ps);
  b.add_node({{"name", "cloud"}, {"mesh", m}});
  const int cam = b.add_camera("camera", 0.9, 1.0, 0.05, 0.0);
  const int node = b.add_node({{"name", "camera"}, {"translation", {0.0, 0.0, 14.0}}, {"camera", cam}});
  // Key times and positions: outside, entering, inside, leaving (LINEAR).
  const std::vector<float> times = {0.0f, 2.0f, 4.0f, 6.0f};
  const std::vector<float> pos = {0, 0, 14, 0, 0.2f, 5, 0.3f, -0.1f, -2, 0, 0, -10};
  const int in = b.add_floats(times, 1, 0), out = b.add_floats(pos, 3, 0);
  b.doc["animations"].push_back({{"name", "fly"},
                                 {"samplers", {{{"input", in}, {"output", out}, {"interpolation", "LINEAR"}}}},
                                 {"channels", {{{"sampler", 0}, {"target", {{"node", node}, {"path", "translation"}}}}}}});
  b.add_sun(vec3(0.2, -1.0, -0.3), 2.0);
  return b.finish();
}

// The Khronos Duck (its own files beside the scene) with smoke around and
// through it. `duck` is the Duck.gltf JSON; its buffer and image URIs are kept.
std::string duck_smoke(const json& duck) {
  json base = duck;
  base["asset"]["generator"] = "sbv_make_scenes (Duck: Khronos glTF sample, see LICENSE.md)";
  Builder b(base);
  Rng rng{0xd0c5ull};
  Builder::Particles ps;
  // Duck bounds are about [-0.7, 0.1, -0.6] .. [1.0, 1.6, 0.5] (units of 100).
  for (int i = 0; i < 120; ++i) {
    const double a = rng.range(0, 2 * sbv::pi), rr = rng.range(0.2, 1.3);
    ps.p.push_back(vec3(0.15 + rr * std::cos(a), rng.range(0.1, 1.6), rr * std::sin(a)) * 100.0);
    ps.r.push_back(rng.range(18.0, 35.0));
    ps.tau.push_back(rng.range(0.01, 0.03));  // per object unit: optical depth ~1 across a particle
  }
  const int m = b.add_particles("smoke", "smoke", 0.0, ps);
  // A child of the Duck's root, so the smoke shares its 0.01 scale.
  const int n = b.add_node({{"name", "smoke"}, {"mesh", m}}, false);
  b.doc["nodes"][0]["children"].push_back(n);
  b.add_sun(vec3(-0.5, -1.0, -0.4), 2.5);
  return b.finish();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: sbv_make_scenes OUT_DIR DUCK_GLTF\n");
    return 2;
  }
  try {
    const std::string out = argv[1];
    const json duck = json::parse(sbv::read_file(argv[2]));
    const std::pair<const char*, std::string> scenes[] = {{"single-sphere", single_sphere()},
                                                          {"ground-clip", ground_clip()},
                                                          {"flythrough", flythrough()},
                                                          {"duck-smoke", duck_smoke(duck)}};
    for (const auto& [name, text] : scenes) {
      const std::string dir = out + "/" + name;
      sbv::make_dirs(dir);
      sbv::write_file_atomic(dir + "/" + name + ".gltf", text);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sbv_make_scenes: %s\n", e.what());
    return 2;
  }
  return 0;
}
