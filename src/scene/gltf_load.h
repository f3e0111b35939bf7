// Loads a glTF 2.0 file (.gltf or .glb) into sbv's scene model.
#pragma once

#include "scene/scene.h"

#include <string>

namespace sbv {

// Limits that bound what a file can make sbv allocate.
struct LoadLimits {
  size_t max_elements = size_t(1) << 27;  // per accessor (134M elements)
  int max_nodes = 1 << 20;
};

// Loads `path`. Meshes become triangle lists, POINTS primitives with a
// _RADIUS attribute become particle systems (README: "Particle schema"),
// everything left out is listed in Scene::ignored. If the scene has no
// camera, sbv's default camera is added (camera.h). Throws sbv::Error with
// the file and the JSON pointer of the offending value.
Scene load_gltf(const std::string& path, const LoadLimits& limits = {});

}  // namespace sbv
