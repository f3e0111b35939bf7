// sbv's plain-data scene model: structs of vectors that refer to each other
// by int index (-1 = none). Loaded from glTF 2.0 by load_gltf(); evaluated
// at a time t by the functions in animation.h and camera.h.
#pragma once

#include <sbv/util/api.h>

#include <sbv/math/math.h>

#include <cstdint>
#include <string>
#include <vector>

namespace sbv {
SBV_API_BEGIN

// An 8-bit RGBA image as stored in the file (base colour: sRGB-encoded).
struct Texture {
  std::string name;
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgba;  // width*height*4, row 0 = top (glTF uv v=0)
  bool repeat_s = true;       // REPEAT (true) or CLAMP_TO_EDGE (false)
  bool repeat_t = true;
  bool nearest = false;       // magnification filter NEAREST
};

// KHR_texture_transform: uv' = T(offset) * R(rotation) * S(scale) * uv.
struct TextureTransform {
  vec2 offset{0.0, 0.0};
  double rotation = 0.0;  // radians
  vec2 scale{1.0, 1.0};
};

// Opaque surface material: only what sbv shades with.
struct Material {
  std::string name;
  vec4 base_color{1.0, 1.0, 1.0, 1.0};  // linear
  int base_color_texture = -1;          // index into Scene::textures
  int texcoord = 0;                     // which TEXCOORD_n the texture uses
  TextureTransform uv_transform;
  bool double_sided = false;
};

// One glTF primitive turned into an indexed triangle list, object space.
struct Mesh {
  std::string name;
  int gltf_mesh = -1;       // /meshes/<gltf_mesh>/primitives/<gltf_primitive>
  int gltf_primitive = -1;
  std::vector<vec3f> positions;
  std::vector<vec3f> normals;    // empty if the file has none
  std::vector<vec2f> texcoords0; // empty if absent
  std::vector<vec2f> texcoords1;
  std::vector<uint32_t> indices; // 3 per triangle, counter-clockwise front
  int material = -1;
};

// A mesh placed by a node; its transform is the node's world transform.
struct MeshInstance {
  int mesh = -1;
  int node = -1;
};

enum class ParticleKind { smoke, dust, fire };

// An animated greyscale detail texture (docs/scenes.md, "Particle schema"): `frames`
// frames of width x height texels side by side in one glTF image (a frame
// atlas), played at `fps` and looping; values in [0, 1].
struct DetailTexture {
  int image = -1;  // the glTF image
  int width = 0, height = 0, frames = 0;
  double fps = 0.0;
  std::vector<float> texels;  // row-major atlas, (frames * width) x height
  float at(int frame, int x, int y) const { return texels[size_t(y) * size_t(frames * width) + size_t(frame * width + x)]; }
};

// How a particle system reads its detail texture (shade/detail.h).
struct ParticleDetail {
  int texture = -1;        // index into Scene::details; -1: no detail
  double scale = 0.25;     // the side of a particle's square of the texture, in tiles
  double amplitude = 0.5;  // density x (1 + amplitude (2 detail - 1))
  double t1 = 0.0;         // fire: temperature = _TEMPERATURE + t1 detail
};

// One morph target of a particle system (the POINTS primitive's `targets`):
// per-particle displacements of its attributes, each empty where the target
// does not move that attribute. At morph weights w the attribute is the base
// plus the sum of w_k times target k's delta (glTF's morph rule), then held
// to its range: radius and density >= 0, albedo in [0, 1], temperature >= 0.
struct ParticleMorphTarget {
  std::vector<vec3> position;
  std::vector<double> radius, density, albedo, temperature;
};

// A set of spherical particles from one POINTS primitive, object space.
struct ParticleSystem {
  std::string name;
  ParticleKind kind = ParticleKind::smoke;
  double g = 0.0;        // phase asymmetry (Cornette-Shanks), g > 0 forward
  int node = -1;         // transform follows this node
  int gltf_mesh = -1;
  int gltf_primitive = -1;
  std::vector<vec3> positions;
  std::vector<double> radius;       // > 0, object units
  std::vector<double> density;      // tau >= 0, per object unit
  std::vector<double> albedo;       // in [0, 1]
  std::vector<double> temperature;  // kelvin; empty unless given
  ParticleDetail detail;
  std::vector<vec3> detail_at;      // with a detail texture: per particle u, v offset (tiles) and start time (s)
  std::vector<ParticleMorphTarget> targets;  // morph targets; their weights are the node's (Node::weights, animated)
  std::string attribute_prefix = "_SBV_";    // how the file names the attributes: "_SBV_", or "_" in the older form
};

enum class CameraType { perspective, orthographic };

// A glTF camera. Only perspective cameras can be rendered.
struct Camera {
  std::string name;
  CameraType type = CameraType::perspective;
  double yfov = 0.0;    // radians (perspective)
  double aspect = 0.0;  // width/height; 0 = not given
  double znear = 0.0;
  double zfar = inf;    // inf = infinite projection
  int node = -1;        // -1: the default camera, placed by world_from_default
  mat4 world_from_default{1.0};
};

enum class LightType { directional, point, spot };

// KHR_lights_punctual light. Directional lights shine along the node's -Z.
struct Light {
  std::string name;
  LightType type = LightType::directional;
  vec3 color{1.0, 1.0, 1.0};
  double intensity = 1.0;
  double range = inf;
  int node = -1;
};

// Scene-graph node: local transform as TRS or as a matrix.
struct Node {
  std::string name;
  int parent = -1;
  std::vector<int> children;
  vec3 translation{0.0};
  quat rotation{1.0, 0.0, 0.0, 0.0};  // glm: (w, x, y, z)
  vec3 scale{1.0};
  bool has_matrix = false;
  mat4 matrix{1.0};
  int mesh = -1;    // glTF mesh index
  int camera = -1;  // index into Scene::cameras
  int light = -1;   // index into Scene::lights
  std::vector<double> weights;  // morph-target weights of its mesh: node.weights, else mesh.weights, else 0s
};

enum class AnimPath { translation, rotation, scale, weights };
enum class AnimInterp { linear, step, cubic_spline };

// One animation channel: keyframe times (seconds) and flat values
// (`width` per key: 3, 4 for a rotation, the number of morph targets for
// weights; 3x that for CUBICSPLINE: in-tangent, value, out-tangent).
struct AnimChannel {
  int node = -1;
  AnimPath path = AnimPath::translation;
  int width = 3;
  AnimInterp interp = AnimInterp::linear;
  std::vector<double> times;
  std::vector<double> values;
};

struct Animation {
  std::string name;
  std::vector<AnimChannel> channels;
  double start = 0.0;  // first key time over all channels
  double end = 0.0;    // last key time
};

// The whole scene as loaded.
struct Scene {
  std::string path;               // the file it came from
  std::vector<Node> nodes;
  std::vector<int> roots;         // nodes of the displayed glTF scene
  std::vector<Mesh> meshes;
  std::vector<MeshInstance> instances;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<ParticleSystem> particles;
  std::vector<DetailTexture> details;  // particle detail textures (ParticleSystem::detail)
  std::vector<Camera> cameras;
  std::vector<Light> lights;
  std::vector<Animation> animations;
  std::vector<std::string> ignored;  // what the loader left out, by name
  std::vector<std::string> warnings; // what it read but will stop reading (deprecated forms), by name
  bool default_camera = false;       // true if cameras[0] was made by sbv
};

// Number of triangles of one mesh.
inline size_t triangle_count(const Mesh& m) { return m.indices.size() / 3; }

// Total particles over all systems.
size_t particle_count(const Scene& scene);

const char* to_string(ParticleKind k);
const char* to_string(LightType t);
const char* to_string(CameraType t);

SBV_API_END
}  // namespace sbv
