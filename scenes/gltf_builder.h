// The scene generator's and the tests' helpers around the library's glTF
// writer (the tests build malformed variants of valid files).
#pragma once

#include <sbv/math/math.h>
#include <sbv/scene/gltf_write.h>
#include <sbv/util/base64.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace sbv::scenes {

using nlohmann::json;
using sbv::vec3;

// Deterministic generator (xorshift64*), identical on every platform.
struct Rng {
  uint64_t s;
  double uniform() {  // [0, 1)
    s ^= s >> 12; s ^= s << 25; s ^= s >> 27;
    return double((s * 2685821657736338717ull) >> 11) * (1.0 / 9007199254740992.0);
  }
  double range(double a, double b) { return a + (b - a) * uniform(); }
};

using sbv::base64;

// The writer is the library's (src/scene/gltf_write.h).
using Builder = sbv::GltfBuilder;

// Rotation (glTF x, y, z, w) that turns a camera at `eye` to look at `target`.
inline json look_at(vec3 eye, vec3 target) { return sbv::look_at_rotation(eye, target); }

// An empty document with one (empty) scene.
inline json new_doc() {
  return {{"asset", {{"version", "2.0"}, {"generator", "sbv_make_scenes"}}}, {"scene", 0}, {"scenes", {{{"nodes", json::array()}}}}};
}

}  // namespace sbv::scenes
