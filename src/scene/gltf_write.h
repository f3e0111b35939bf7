// Writing glTF 2.0 scenes with SBV_particles: the one writer behind the
// scene generator, the tests' malformed variants, `sbv import` and the
// Python module's sbv.SceneBuilder (docs/your-own-scene.md).
//
// A GltfBuilder appends accessors, meshes, nodes, cameras, lights and
// animations to a JSON document; all binary data goes into one buffer,
// written as a data: URI (.gltf, one self-contained file) or as the BIN
// chunk (.glb). A builder may start from an existing scene: its buffers and
// images are read (through the loader's checks) into that one buffer, so
// the output does not depend on files beside the input.
#pragma once

#include <sbv/util/api.h>

#include <sbv/math/math.h>
#include <sbv/scene/gltf_load.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace sbv {
SBV_API_BEGIN

class GltfBuilder {
 public:
  using json = nlohmann::json;

  // Per-particle values of one system (docs/scenes.md, "Particle schema"): p, r and
  // tau are required; each other list is empty or has one value per
  // particle. `color` (linear RGB in [0, 1]) is written as glTF's COLOR_0,
  // which viewers show and sbv does not read (its media scatter grey).
  struct Particles {
    std::vector<vec3> p;
    std::vector<double> r, tau, albedo, temperature;
    std::vector<vec3> detail_at;  // _SBV_DETAIL: u, v offset, start time (with `detail`)
    std::vector<vec3> color;      // COLOR_0
  };

  // A morph target of a particle primitive: per-particle deltas, each list
  // empty where the target leaves that attribute alone.
  struct ParticleTarget {
    std::vector<vec3> p;
    std::vector<double> r, tau, albedo, temperature;
  };

  json doc;
  std::string bin;
  int buffer = 0;

  explicit GltfBuilder(json base = json::object());

  // Starts from the scene in `path` (.gltf or .glb), checked as the loader
  // checks it (preflight, limits): every buffer and every image that a URI
  // names is read into this builder's one buffer. Throws sbv::Error.
  static GltfBuilder from_file(const std::string& path, const LoadLimits& limits = {});

  int add_view(const void* data, size_t bytes, int target);
  // Float accessor of `ncomp` components; min/max written (POSITION needs them).
  int add_floats(const std::vector<float>& v, int ncomp, int target = 34962);
  int add_indices(const std::vector<uint32_t>& idx);
  // Appends a node; a root of scene 0 unless `root` is false.
  int add_node(json node, bool root = true);
  int add_material(const std::string& name, vec3 rgb);
  // An axis-aligned quad (two triangles), normal n, centred at c,
  // spanning +-hu along u and +-hv along v. Counter-clockwise seen from n.
  int add_quad(const std::string& name, vec3 c, vec3 u, vec3 v, int material);
  // A triangle mesh: positions (x, y, z per vertex), indices (three per
  // triangle, or empty for a non-indexed list), normals (empty or one per
  // vertex), a material index or -1.
  int add_mesh(const std::string& name, const std::vector<float>& positions, const std::vector<uint32_t>& indices,
               const std::vector<float>& normals, int material);
  // A POINTS primitive with the SBV_particles extension; `detail`: its
  // extension's detail object, or null. Throws sbv::Error (file "particles
  // NAME") where a list has the wrong length or a value its range.
  int add_particles(const std::string& name, const std::string& kind, double g, const Particles& ps, const json& detail = nullptr,
                    const std::vector<ParticleTarget>& targets = {});
  int add_camera(const std::string& name, double yfov, double aspect, double znear, double zfar);
  // A KHR_lights_punctual light ("directional", "point" or "spot") and its
  // node, which the caller places (a light shines along the node's -Z).
  int add_light(const std::string& name, const std::string& type, vec3 color, double intensity, double range = 0.0,
                double inner_cone = 0.0, double outer_cone = 0.7853981633974483);
  // A directional light with its node, shining along `travel`.
  void add_sun(vec3 travel, double intensity);
  // One animation channel of `node`: path "translation" (VEC3), "rotation"
  // (VEC4 quaternion x, y, z, w), "scale" (VEC3) or "weights" (one value
  // per morph target per key); values hold every key's components.
  void add_channel(const std::string& animation, int node, const std::string& path, const std::vector<float>& times,
                   const std::vector<float>& values, const std::string& interpolation = "LINEAR");
  // Lists `name` in extensionsUsed (once; never in extensionsRequired, so
  // other viewers still load the file).
  void use_extension(const std::string& name);

  // The document as .gltf text, the buffer as a data: URI.
  std::string finish();
  // The document as a GLB container (JSON and BIN chunks).
  std::string finish_glb();
  // Writes the scene atomically: .glb as GLB, anything else as .gltf.
  void write(const std::string& path);
};

// Refuses what the loader would refuse (docs/scenes.md, "Particle schema"): an
// unknown kind, g outside (-1, 1), a non-finite position, radius <= 0,
// density < 0, albedo outside [0, 1], temperature <= 0 or missing for
// fire. The error names the system ("particles NAME"), the attribute and
// the particle.
void check_particles(const std::string& name, const std::string& kind, double g, const GltfBuilder::Particles& ps);

// Particle keyframes as morph targets: frames[k] holds every particle's
// values at times[k] (same count, same lists present); frame 0 is the base
// and frame k > 0 target k − 1, and the returned weights (one key per
// frame, one weight per target) make LINEAR interpolation of the weights
// exactly the linear interpolation of each particle between its frames.
struct ParticleKeyframes {
  GltfBuilder::Particles base;
  std::vector<GltfBuilder::ParticleTarget> targets;
  std::vector<float> times, weights;
};
ParticleKeyframes particle_keyframes(const std::vector<GltfBuilder::Particles>& frames, const std::vector<double>& times);

// Rotation (glTF x, y, z, w) that turns a camera at `eye` to look at
// `target`, `up` towards the image's top.
nlohmann::json look_at_rotation(vec3 eye, vec3 target, vec3 up = vec3(0, 1, 0));
// The shortest rotation taking unit `from` onto unit `to` (GLM's
// glm::rotation, kept out of the headers for its experimental flag).
quat rotation_onto(vec3 from, vec3 to);

SBV_API_END
}  // namespace sbv
