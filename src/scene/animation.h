// Node transforms at a time t, with glTF animations applied.
#pragma once

#include "scene/scene.h"

#include <vector>

namespace sbv {

// The node's local transform from its TRS (or matrix), no animation.
mat4 local_transform(const Node& node);

// Samples one channel at time t (seconds) into out[0..n), n = 3 or 4.
// Before the first key: the first value; after the last: the last value.
// Rotations are slerped (LINEAR) or normalised (CUBICSPLINE).
void sample_channel(const AnimChannel& ch, double t, double* out);

// world_from_node for every node at time t, all animations applied.
std::vector<mat4> world_from_nodes(const Scene& scene, double t);

// True if an animation moves the node or one of its ancestors.
bool node_is_animated(const Scene& scene, int node);

// World-space bounds of all mesh instances and particles at time t.
Bounds3 world_bounds(const Scene& scene, double t);

// Uniform scale factor that a transform applies to particle radii:
// cbrt(|det|) of its linear part (exact for uniform scale).
double radius_scale(const mat4& world_from_object);

}  // namespace sbv
