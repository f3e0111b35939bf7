// Particles from the files point data already comes in: PLY point clouds
// (ASCII or binary, as 3D Gaussian splatting tools write them) and CSV
// with a header (`sbv import`, docs/your-own-scene.md). Each column a
// file may have is one row of point_columns(); the readers, `sbv import
// --help` and the docs read that table.
#pragma once

#include <sbv/util/api.h>

#include <sbv/scene/gltf_load.h>
#include <sbv/scene/gltf_write.h>

#include <string>
#include <vector>

namespace sbv {
SBV_API_BEGIN

// One recognised column: its name(s) in the file and what it becomes.
struct PointColumn {
  const char* names;    // as the file spells them, comma-separated
  const char* becomes;  // the SBV_particles attribute it sets
  const char* mapping;  // how a value turns into it
};
const std::vector<PointColumn>& point_columns();

// What the file lacks: a value for every particle (0 / negative: none).
struct PointDefaults {
  std::string kind = "smoke";
  double radius = 0.0;       // without a radius or scale column
  double density = -1.0;     // without a density or opacity column
  double albedo = -1.0;      // without an albedo column (else luminance of the colour, else the kind's default)
  double temperature = 0.0;  // fire without a temperature column
  double sigmas = 3.0;       // Gaussian splats: radius = sigmas x sigma
};

struct ImportedPoints {
  GltfBuilder::Particles particles;
  std::string format;                  // "ply (binary_little_endian)", "csv", ...
  bool gaussian = false;               // 3D Gaussian splatting layout (scale_0..2, logit opacity)
  std::vector<std::string> used;       // "radius <- scale_0, scale_1, scale_2", ...
  std::vector<std::string> ignored;    // columns read past
};

// Reads `path` (.ply or .csv, by its extension): a regular file of at most
// limits.max_file_bytes, at most limits.max_elements points. A bad header
// or row is an sbv::Error at the file and "line N" (ASCII) or "vertex N"
// (binary PLY).
ImportedPoints read_points(const std::string& path, const PointDefaults& defaults, const LoadLimits& limits = {});

SBV_API_END
}  // namespace sbv
