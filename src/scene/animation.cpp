#include <sbv/scene/animation.h>

#include <algorithm>

namespace sbv {

DAffine local_daffine(const Node& node) {
  if (node.has_matrix) return to_daffine(node.matrix);
  return trs_daffine(node.translation, node.rotation, node.scale);
}

mat4 local_transform(const Node& node) { return local_daffine(node).value(); }

namespace {
// Cubic Hermite basis, glTF 2.0 spec appendix C.
double hermite(double p0, double m0, double p1, double m1, double s, double td) {
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * td * m0 + (-2 * s3 + 3 * s2) * p1 +
         (s3 - s2) * td * m1;
}
}  // namespace

void sample_channel(const AnimChannel& ch, double t, double* out) {
  const int n = ch.width;
  const bool cubic = ch.interp == AnimInterp::cubic_spline;
  const int stride = cubic ? 3 * n : n;   // values per key
  const int voff = cubic ? n : 0;         // offset of the value within a key
  const size_t keys = ch.times.size();
  auto value = [&](size_t k, int c) { return ch.values[k * stride + voff + c]; };
  if (keys == 0) return;
  if (!(t > ch.times.front()) || keys == 1) {  // NaN too: the first key, never past the end
    for (int c = 0; c < n; ++c) out[c] = value(0, c);
    return;
  }
  if (t >= ch.times.back()) {
    for (int c = 0; c < n; ++c) out[c] = value(keys - 1, c);
    return;
  }
  // Key k with times[k] <= t < times[k+1].
  const size_t k = size_t(std::upper_bound(ch.times.begin(), ch.times.end(), t) - ch.times.begin()) - 1;
  const double t0 = ch.times[k], t1 = ch.times[k + 1];
  const double td = t1 - t0;
  const double s = td > 0 ? (t - t0) / td : 0.0;
  switch (ch.interp) {
    case AnimInterp::step:
      for (int c = 0; c < n; ++c) out[c] = value(k, c);
      return;
    case AnimInterp::linear:
      if (ch.path == AnimPath::rotation) {
        // glTF stores (x, y, z, w); glm::dquat takes (w, x, y, z).
        quat a(value(k, 3), value(k, 0), value(k, 1), value(k, 2));
        quat b(value(k + 1, 3), value(k + 1, 0), value(k + 1, 1), value(k + 1, 2));
        quat q = glm::normalize(glm::slerp(a, b, s));  // slerp takes the short arc
        out[0] = q.x; out[1] = q.y; out[2] = q.z; out[3] = q.w;
      } else {
        for (int c = 0; c < n; ++c) out[c] = value(k, c) * (1 - s) + value(k + 1, c) * s;
      }
      return;
    case AnimInterp::cubic_spline: {
      for (int c = 0; c < n; ++c) {
        const double p0 = value(k, c), p1 = value(k + 1, c);
        const double m0 = ch.values[k * stride + 2 * n + c];    // out-tangent of k
        const double m1 = ch.values[(k + 1) * stride + c];      // in-tangent of k+1
        out[c] = hermite(p0, m0, p1, m1, s, td);
      }
      if (ch.path == AnimPath::rotation) {
        double len = std::sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3]);
        if (len > 0)
          for (int c = 0; c < 4; ++c) out[c] /= len;
      }
      return;
    }
  }
}

Pose scene_pose(const Scene& scene, double t) {
  std::vector<Node> nodes = scene.nodes;  // local copies receive the animated TRS and weights
  for (const auto& anim : scene.animations) {
    for (const auto& ch : anim.channels) {
      if (ch.node < 0 || ch.node >= int(nodes.size())) continue;
      Node& n = nodes[ch.node];
      if (ch.path == AnimPath::weights) {
        if (n.weights.size() == size_t(ch.width)) sample_channel(ch, t, n.weights.data());  // the loader checks the width
        continue;
      }
      double v[4] = {0, 0, 0, 1};
      sample_channel(ch, t, v);
      if (ch.path == AnimPath::translation) n.translation = vec3(v[0], v[1], v[2]);
      if (ch.path == AnimPath::scale) n.scale = vec3(v[0], v[1], v[2]);
      if (ch.path == AnimPath::rotation) n.rotation = quat(v[3], v[0], v[1], v[2]);
    }
  }
  Pose pose;
  pose.weights.resize(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) pose.weights[i] = std::move(nodes[i].weights);
  // Composed in double-double (math/dd.h), then rounded: a child's large
  // translation under a rotated parent keeps its precision, so that
  // eye-relative placement is exact at any magnitude (docs/design.md,
  // "Placement relative to the eye").
  std::vector<DAffine>& world_dd = pose.world_dd;
  world_dd.assign(nodes.size(), DAffine());
  std::vector<char> done(nodes.size(), 0);
  // Parents are resolved first through an explicit stack (no recursion
  // depth limit on deep hierarchies; the loader rejects cycles).
  for (size_t i = 0; i < nodes.size(); ++i) {
    std::vector<int> chain;
    for (int n = int(i); n >= 0 && !done[n]; n = nodes[n].parent) chain.push_back(n);
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      const int n = *it;
      const int p = nodes[n].parent;
      world_dd[n] = p >= 0 ? compose(world_dd[p], local_daffine(nodes[n])) : local_daffine(nodes[n]);
      done[n] = 1;
    }
  }
  pose.world.resize(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) pose.world[i] = world_dd[i].value();
  return pose;
}

std::vector<mat4> world_from_nodes(const Scene& scene, double t) { return scene_pose(scene, t).world; }

MorphedParticle morphed_particle(const ParticleSystem& ps, const std::vector<double>& weights, size_t i) {
  MorphedParticle m{ps.positions[i], ps.radius[i], ps.density[i], ps.albedo[i], ps.temperature.empty() ? 0.0 : ps.temperature[i]};
  const size_t n = std::min(weights.size(), ps.targets.size());
  bool moved = false;
  for (size_t k = 0; k < n; ++k) {
    const double w = weights[k];
    if (w == 0.0) continue;
    const ParticleMorphTarget& d = ps.targets[k];
    moved = true;
    if (!d.position.empty()) m.position += w * d.position[i];
    if (!d.radius.empty()) m.radius += w * d.radius[i];
    if (!d.density.empty()) m.density += w * d.density[i];
    if (!d.albedo.empty()) m.albedo += w * d.albedo[i];
    if (!d.temperature.empty()) m.temperature += w * d.temperature[i];
  }
  if (moved) {
    m.radius = std::max(m.radius, 0.0);
    m.density = std::max(m.density, 0.0);
    m.albedo = std::clamp(m.albedo, 0.0, 1.0);
    m.temperature = std::max(m.temperature, 0.0);
  }
  return m;
}

bool node_is_animated(const Scene& scene, int node) {
  for (int n = node; n >= 0; n = scene.nodes[n].parent)
    for (const auto& anim : scene.animations)
      for (const auto& ch : anim.channels)
        if (ch.node == n) return true;
  return false;
}

double radius_scale(const mat4& m) { return std::cbrt(std::abs(linear_det(m))); }

Bounds3 world_bounds(const Scene& scene, double t) {
  const Pose pose = scene_pose(scene, t);
  const std::vector<mat4>& world = pose.world;
  Bounds3 b;
  for (const auto& inst : scene.instances) {
    const mat4& m = world[inst.node];
    for (const auto& p : scene.meshes[inst.mesh].positions) b = merge(b, transform_point(m, vec3(p)));
  }
  for (const auto& ps : scene.particles) {
    const mat4& m = world[ps.node];
    const double rs = radius_scale(m);
    for (size_t i = 0; i < ps.positions.size(); ++i) {
      const MorphedParticle mp = morphed_particle(ps, pose.weights[size_t(ps.node)], i);
      const vec3 c = transform_point(m, mp.position);
      const vec3 r(mp.radius * rs);
      b = merge(merge(b, c - r), c + r);
    }
  }
  return b;
}

}  // namespace sbv
