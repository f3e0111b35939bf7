// The view exactly as sbv renders it, for another renderer to reproduce:
// matrices in the usual conventions, the pixel-centre rule, and the visible
// particles in camera space (`sbv camera`, docs/checking-a-renderer.md).
#pragma once

#include <sbv/util/api.h>

#include <sbv/scene/camera.h>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace sbv {
SBV_API_BEGIN

// Perspective projections of a view (camera looks down -Z, +Y up, glTF),
// column vectors: clip = P * camera. An infinite far plane (glTF without
// zfar) gives the infinite forms.
mat4 projection_gl(const View& v);        // OpenGL: NDC z in [-1, 1], -1 at near
mat4 projection_zo(const View& v);        // zero-to-one (D3D, Vulkan): z in [0, 1], 0 at near
mat4 projection_reversed(const View& v);  // reversed-Z zero-to-one: 1 at near, 0 at far

// `sbv camera --json`: world_to_camera, camera_to_world, the three
// projections (rows of column-vector matrices), yfov, xfov, aspect, near,
// far (null: infinite), size, the pixel-centre rule, and whether the
// camera is sbv's synthesized default.
nlohmann::json camera_json(const Scene& scene, int camera, double t, int width, int height);

// The particles of the view (after culling) in camera space.
nlohmann::json particles_json(const Scene& scene, int camera, double t, int width, int height);

// The same as a binary blob (little-endian): "SBVP", uint32 version 1,
// uint32 count, then per particle 8 float32 (x y z radius tau albedo g
// kelvin) and 2 uint32 (kind: 0 smoke, 1 dust, 2 fire; flat particle id).
std::string particles_blob(const Scene& scene, int camera, double t, int width, int height);

SBV_API_END
}  // namespace sbv
