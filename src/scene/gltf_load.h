// Loads a glTF 2.0 file (.gltf or .glb) into sbv's scene model.
#pragma once

#include <sbv/util/api.h>

#include <sbv/scene/scene.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace sbv {
SBV_API_BEGIN

// Limits that bound what a file can make sbv read, allocate and recurse
// into (docs/bad-input.md). Every limit is checked before the work it
// bounds, and exceeding one is a located sbv::Error.
struct LoadLimits {
  uint64_t max_file_bytes = uint64_t(1) << 31;  // the scene file and each file it refers to (2 GiB)
  int max_json_depth = 128;                     // nesting of JSON objects and arrays
  size_t max_elements = size_t(1) << 26;        // per accessor (67M elements)
  size_t max_zero_filled = size_t(1) << 20;     // an accessor without a bufferView: zeros, so at most 1M elements,
                                                // or 16 per sparse element if that is more
  int max_nodes = 1 << 17;                      // 131072 nodes
  size_t max_instances = size_t(1) << 20;       // mesh and particle instances placed by nodes
  bool allow_outside_uris = false;              // buffer/image URIs may leave the scene's folder
  uint64_t max_image_bytes = uint64_t(1) << 29; // one image decoded (its header's size, 512 MiB: 11585^2 RGBA8)
};

// Loads `path`. Meshes become triangle lists, POINTS primitives with the
// SBV_particles extension (or the deprecated extras form, with a
// Scene::warnings entry) become particle systems (docs/scenes.md,
// "Particle schema"), everything left out is listed in Scene::ignored. If the scene has no
// camera, sbv's default camera is added (camera.h). Throws sbv::Error with
// the file and the JSON pointer of the offending value.
Scene load_gltf(const std::string& path, const LoadLimits& limits = {});

// The same for a file's bytes already in memory (the fuzzer's entry point):
// `name` stands for the file in messages, URIs resolve in `dir`.
Scene load_gltf_memory(const std::string& name, const std::string& dir, const std::vector<unsigned char>& bytes,
                       const LoadLimits& limits = {});

struct SceneFile;
Scene load_gltf_memory(const SceneFile& file, const LoadLimits& limits);

SBV_API_END
}  // namespace sbv
