// Node transforms at a time t, with glTF animations applied.
#pragma once

#include <sbv/util/api.h>

#include <sbv/math/dd.h>
#include <sbv/scene/scene.h>

#include <vector>

namespace sbv {
SBV_API_BEGIN

// The node's local transform from its TRS (or matrix), no animation.
mat4 local_transform(const Node& node);
// The same in double-double (math/dd.h).
DAffine local_daffine(const Node& node);

// Samples one channel at time t (seconds) into out[0..ch.width).
// Before the first key: the first value; after the last: the last value.
// Rotations are slerped (LINEAR) or normalised (CUBICSPLINE).
void sample_channel(const AnimChannel& ch, double t, double* out);

// The scene at one time, every animation applied: each node's world
// transform and the morph weights of its mesh.
struct Pose {
  std::vector<DAffine> world_dd;             // world_from_node, per node, composed in double-double
  std::vector<mat4> world;                   // the same rounded to double
  std::vector<std::vector<double>> weights;  // per node (Node::weights when not animated)
};
Pose scene_pose(const Scene& scene, double t);

// world_from_node for every node at time t (scene_pose(scene, t).world).
std::vector<mat4> world_from_nodes(const Scene& scene, double t);

// Particle `i` of `ps` morphed by `weights` (the node's, in Pose::weights),
// each attribute held to its range (ParticleMorphTarget). Without targets,
// or with every weight 0, the stored values.
struct MorphedParticle {
  vec3 position;
  double radius, density, albedo, temperature;
};
MorphedParticle morphed_particle(const ParticleSystem& ps, const std::vector<double>& weights, size_t i);

// True if an animation moves the node or one of its ancestors.
bool node_is_animated(const Scene& scene, int node);

// World-space bounds of all mesh instances and (morphed) particles at time t.
Bounds3 world_bounds(const Scene& scene, double t);

// Uniform scale factor that a transform applies to particle radii:
// cbrt(|det|) of its linear part (exact for uniform scale).
double radius_scale(const mat4& world_from_object);

SBV_API_END
}  // namespace sbv
