// Writes sbv's bundled scenes (scenes/README.md says what each is for).
//   sbv_make_scenes OUT_DIR DUCK_GLTF
// writes OUT_DIR/<name>/<name>.gltf for every scene; the committed files
// under scenes/ are this program's output (a test regenerates and compares).
#include "gltf_builder.h"
#include "png.h"
#include <sbv/util/atomic_file.h>
#include <sbv/util/error.h>

#include <nlohmann/json.hpp>

#include <cmath>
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
  Builder::Particles ps{{vec3(0.0)}, {1.0}, {1.0}, {0.2}, {}, {}, {}};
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

// The detail texture: `frames` frames of size x size texels of smoke- and
// flame-like noise, tileable in space and looping in time: fractal value
// noise on a lattice periodic in x, y and t (four octaves, the time period
// the frame count), turned into billows by its absolute deviation.
std::vector<uint8_t> detail_atlas(int size, int frames) {
  const int P = 8;  // lattice cells per tile at the first octave
  auto hash = [](uint32_t x, uint32_t y, uint32_t z, uint32_t o) {
    uint32_t h = x * 0x8da6b343u ^ y * 0xd8163841u ^ z * 0xcb1ab31fu ^ o * 0x165667b1u;
    h ^= h >> 13;
    h *= 0x5bd1e995u;
    h ^= h >> 15;
    return double(h & 0xffffffu) / double(0x1000000);
  };
  auto smooth = [](double t) { return t * t * (3.0 - 2.0 * t); };
  // Value noise at (x, y, t) with periods px, py (cells) and pt (cells).
  auto noise = [&](double x, double y, double t, int px, int pt, uint32_t octave) {
    const double fx = std::floor(x), fy = std::floor(y), ft = std::floor(t);
    const double ax = smooth(x - fx), ay = smooth(y - fy), at = smooth(t - ft);
    auto lattice = [&](int i, int j, int k) {
      return hash(uint32_t(((i % px) + px) % px), uint32_t(((j % px) + px) % px), uint32_t(((k % pt) + pt) % pt), octave);
    };
    const int i = int(fx), j = int(fy), k = int(ft);
    double v[2];
    for (int dk = 0; dk < 2; ++dk) {
      const double a = lattice(i, j, k + dk), b = lattice(i + 1, j, k + dk), c = lattice(i, j + 1, k + dk), d = lattice(i + 1, j + 1, k + dk);
      v[dk] = (a + (b - a) * ax) + ((c + (d - c) * ax) - (a + (b - a) * ax)) * ay;
    }
    return v[0] + (v[1] - v[0]) * at;
  };
  std::vector<uint8_t> out(size_t(size) * size_t(size) * size_t(frames));
  const int W = size * frames;
  for (int f = 0; f < frames; ++f)
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        double sum = 0, norm = 0, amp = 1;
        for (int o = 0; o < 4; ++o) {
          const int cells = P << o;
          // Time: each octave loops over the frames, the finer ones faster.
          const double t = double(f) / double(frames) * double(2 << o);
          const double n = noise((x + 0.5) / size * cells, (y + 0.5) / size * cells, t, cells, 2 << o, uint32_t(o));
          sum += amp * std::abs(2.0 * n - 1.0);
          norm += amp;
          amp *= 0.5;
        }
        const double v = std::clamp(1.6 * sum / norm, 0.0, 1.0);
        out[size_t(y) * size_t(W) + size_t(f * size + x)] = uint8_t(std::lround(255.0 * v));
      }
  return out;
}

// A box's four side faces (a column): centre c, half-sizes h.
void add_column(Builder& b, const std::string& name, vec3 c, vec3 h, int material) {
  const int faces[4] = {b.add_quad(name + "-east", c + vec3(h.x, 0, 0), vec3(0, 0, -h.z), vec3(0, h.y, 0), material),
                        b.add_quad(name + "-west", c - vec3(h.x, 0, 0), vec3(0, 0, h.z), vec3(0, h.y, 0), material),
                        b.add_quad(name + "-north", c - vec3(0, 0, h.z), vec3(-h.x, 0, 0), vec3(0, h.y, 0), material),
                        b.add_quad(name + "-south", c + vec3(0, 0, h.z), vec3(h.x, 0, 0), vec3(0, h.y, 0), material)};
  for (int k = 0; k < 4; ++k) b.add_node({{"name", name + "-" + std::to_string(k)}, {"mesh", faces[k]}});
}

// The article's explosion: fire at the core, smoke around it, dust low over
// the ground, each with the detail texture; a column cuts into it
// (clipping), the camera moves in through it (popping), the systems'
// nodes scale up over 4 s (the explosion expands and its particles grow; a
// node's scale leaves optical depth unchanged), and the fire cools into
// soot (morph targets).
struct SceneFiles {
  std::string gltf;
  std::vector<std::pair<std::string, std::string>> extra;  // file name, bytes
};
SceneFiles explosion() {
  Builder b(sbv::scenes::new_doc());
  const int grey = b.add_material("ground", vec3(0.3, 0.28, 0.25));
  const int stone = b.add_material("column", vec3(0.6, 0.58, 0.55));
  const int ground = b.add_quad("ground", vec3(0, 0, 0), vec3(0, 0, -12), vec3(-12, 0, 0), grey);
  b.add_node({{"name", "ground"}, {"mesh", ground}});
  add_column(b, "column", vec3(0.9, 2.0, -0.2), vec3(0.3, 2.0, 0.3), stone);
  // The detail atlas: 8 frames of 64 x 64, played at 4 frames a second.
  const int size = 64, frames = 8;
  b.doc["images"] = {{{"uri", "explosion-detail.png"}, {"name", "detail"}}};
  auto detail = [&](double scale, double amplitude, double t1) {
    json d = {{"image", 0}, {"frames", frames}, {"fps", 4.0}, {"scale", scale}, {"amplitude", amplitude}};
    if (t1 != 0.0) d["T1"] = t1;
    return d;
  };
  Rng rng{0xe7910de5ull};
  auto particles = [&](int n, double spread, double lift, double r0, double r1, double tau, double albedo, double t0) {
    Builder::Particles ps;
    for (int i = 0; i < n; ++i) {
      // Uniform in a ball of radius `spread`, flattened by half in y, at
      // height `lift` (never below the ground: sunk particles are cut by it).
      vec3 d;
      do d = vec3(rng.range(-1, 1), rng.range(-1, 1), rng.range(-1, 1));
      while (glm::dot(d, d) > 1.0);
      ps.p.push_back(vec3(spread * d.x, std::max(0.05, lift + 0.5 * spread * d.y), spread * d.z));
      ps.r.push_back(rng.range(r0, r1));
      ps.tau.push_back(tau);
      ps.albedo.push_back(albedo);
      if (t0 > 0) ps.temperature.push_back(rng.range(t0, t0 + 200.0));
      ps.detail_at.push_back(vec3(rng.uniform(), rng.uniform(), rng.range(0.0, 2.0)));
    }
    return ps;
  };
  auto node = [&](const char* name, const char* kind, const Builder::Particles& ps, double t1, double scale,
                  const std::vector<Builder::ParticleTarget>& targets = {}) {
    const int m = b.add_particles(name, kind, 0.0, ps, detail(scale, 0.6, t1), targets);
    return b.add_node({{"name", name}, {"mesh", m}});
  };
  // The article's settings: smoke a 0.2, tau 0.25; dust a 0.95, tau 0.03;
  // fire a black body (a 0) from 1100-1300 K, perturbed by up to 700 K:
  // the orange-to-yellow range.
  const Builder::Particles dust_ps = particles(90, 2.6, 0.3, 0.5, 0.9, 0.03, 0.95, 0);
  const Builder::Particles smoke_ps = particles(110, 1.8, 1.4, 0.45, 0.8, 0.25, 0.2, 0);
  const Builder::Particles fire_ps = particles(50, 0.8, 1.0, 0.25, 0.5, 1.5, 0.0, 1100.0);
  // Fire cools and turns to smoke (one morph target each, weight 0 -> 1
  // over 4 s, slowly at first): the flames lose 500 K and two thirds of
  // their density, and soot (smoke at the same places, with no density at
  // first) thickens, grows and rises.
  std::vector<Builder::ParticleTarget> cool(1), sooty(1);
  Builder::Particles soot_ps = fire_ps;
  soot_ps.temperature.clear();
  for (size_t i = 0; i < fire_ps.p.size(); ++i) {
    cool[0].temperature.push_back(-500.0);
    cool[0].tau.push_back(-1.0);
    soot_ps.tau[i] = 0.0;
    soot_ps.albedo[i] = 0.1;
    sooty[0].tau.push_back(0.3);
    sooty[0].r.push_back(0.25);
    sooty[0].p.push_back(vec3(0.0, 0.6, 0.0));
  }
  const int dust = node("dust", "dust", dust_ps, 0, 0.3);
  const int smoke = node("smoke", "smoke", smoke_ps, 0, 0.25);
  const int fire = node("fire", "fire", fire_ps, 700.0, 0.2, cool);
  const int soot = node("soot", "smoke", soot_ps, 0, 0.25, sooty);
  // Expansion: every system's node scales from 0.7 to 1.3 over 4 s,
  // quickly at first (LINEAR between keys).
  const std::vector<float> times = {0.0f, 1.0f, 2.0f, 4.0f};
  const std::vector<float> scales = {0.7f, 0.7f, 0.7f, 1.0f, 1.0f, 1.0f, 1.15f, 1.15f, 1.15f, 1.3f, 1.3f, 1.3f};
  const int tin = b.add_floats(times, 1, 0), sout = b.add_floats(scales, 3, 0);
  json channels = json::array();
  json samplers = {{{"input", tin}, {"output", sout}, {"interpolation", "LINEAR"}}};
  for (int n : {dust, smoke, fire, soot}) channels.push_back({{"sampler", 0}, {"target", {{"node", n}, {"path", "scale"}}}});
  // The cooling's weight, shared by fire and soot.
  const int wout = b.add_floats({0.0f, 0.1f, 0.4f, 1.0f}, 1, 0);
  samplers.push_back({{"input", tin}, {"output", wout}, {"interpolation", "LINEAR"}});
  for (int n : {fire, soot}) channels.push_back({{"sampler", 1}, {"target", {{"node", n}, {"path", "weights"}}}});
  // The camera: from outside, in through the smoke, past the core.
  const int cam = b.add_camera("camera", 0.8, 1.0, 0.05, 0.0);
  const vec3 eye(-1.0, 1.6, 7.0);
  const int cnode = b.add_node({{"name", "camera"}, {"translation", {eye.x, eye.y, eye.z}}, {"rotation", look_at(eye, vec3(0.3, 1.1, 0))},
                                {"camera", cam}});
  const std::vector<float> cpos = {-1.0f, 1.6f, 7.0f, -0.9f, 1.55f, 5.5f, -0.7f, 1.5f, 4.2f, -0.5f, 1.45f, 3.0f};
  const int cout = b.add_floats(cpos, 3, 0);
  samplers.push_back({{"input", tin}, {"output", cout}, {"interpolation", "LINEAR"}});
  channels.push_back({{"sampler", 2}, {"target", {{"node", cnode}, {"path", "translation"}}}});
  b.doc["animations"].push_back({{"name", "explode"}, {"samplers", samplers}, {"channels", channels}});
  b.add_sun(vec3(-0.3, -1.0, -0.4), 1.0);
  return {b.finish(), {{"explosion-detail.png", sbv::scenes::png_grey8(size * frames, size, detail_atlas(size, frames))}}};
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
    const SceneFiles ex = explosion();
    sbv::make_dirs(out + "/explosion");
    sbv::write_file_atomic(out + "/explosion/explosion.gltf", ex.gltf);
    for (const auto& [file, bytes] : ex.extra) sbv::write_file_atomic(out + "/explosion/" + file, bytes);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sbv_make_scenes: %s\n", e.what());
    return 2;
  }
  return 0;
}
