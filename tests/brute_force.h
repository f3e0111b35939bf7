// An independent answer for the exact reference: every triangle and every
// particle of a scene tested on every ray in double, no Embree, no BVH, no
// culling. World transforms can come from sbv (world_from_nodes) or from the
// test's own walk of the glTF nodes (json_world), so that a wrong index or a
// wrong composition in sbv cannot hide in both sides at once.
#pragma once

#include <sbv/scene/camera.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <functional>
#include <vector>

namespace sbv::test {

// World matrices of every node of a glTF document, composed by the test
// itself: local = matrix, or T * R * S with the quaternion expanded by hand;
// world = parent world * local, parents found from "children".
inline std::vector<mat4> json_world(const nlohmann::json& doc) {
  const auto& nodes = doc["nodes"];
  const size_t n = nodes.size();
  std::vector<int> parent(n, -1);
  for (size_t i = 0; i < n; ++i)
    if (nodes[i].contains("children"))
      for (const auto& c : nodes[i]["children"]) parent[c.get<size_t>()] = int(i);
  std::vector<mat4> local(n, mat4(1.0)), world(n, mat4(1.0));
  for (size_t i = 0; i < n; ++i) {
    const auto& nd = nodes[i];
    if (nd.contains("matrix")) {
      for (int k = 0; k < 16; ++k) local[i][k / 4][k % 4] = nd["matrix"][size_t(k)].get<double>();
      continue;
    }
    vec3 t(0.0), s(1.0);
    double x = 0, y = 0, z = 0, w = 1;
    if (nd.contains("translation")) t = vec3(nd["translation"][0], nd["translation"][1], nd["translation"][2]);
    if (nd.contains("scale")) s = vec3(nd["scale"][0], nd["scale"][1], nd["scale"][2]);
    if (nd.contains("rotation")) {
      x = nd["rotation"][0]; y = nd["rotation"][1]; z = nd["rotation"][2]; w = nd["rotation"][3];
    }
    // Rotation matrix of the unit quaternion (x, y, z, w), columns.
    const vec3 c0(1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w));
    const vec3 c1(2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w));
    const vec3 c2(2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y));
    local[i][0] = vec4(c0 * s.x, 0.0);
    local[i][1] = vec4(c1 * s.y, 0.0);
    local[i][2] = vec4(c2 * s.z, 0.0);
    local[i][3] = vec4(t, 1.0);
  }
  std::vector<int> done(n, 0);
  std::function<void(size_t)> resolve = [&](size_t i) {
    if (done[i]) return;
    if (parent[i] >= 0) {
      resolve(size_t(parent[i]));
      world[i] = world[size_t(parent[i])] * local[i];
    } else {
      world[i] = local[i];
    }
    done[i] = 1;
  };
  for (size_t i = 0; i < n; ++i) resolve(i);
  return world;
}

// Morph weights of every node of a glTF document, read by the test itself:
// the node's "weights", else its mesh's "weights", else none.
inline std::vector<std::vector<double>> json_weights(const nlohmann::json& doc) {
  std::vector<std::vector<double>> out(doc["nodes"].size());
  for (size_t i = 0; i < out.size(); ++i) {
    const auto& nd = doc["nodes"][i];
    if (nd.contains("weights")) out[i] = nd["weights"].get<std::vector<double>>();
    else if (nd.contains("mesh") && doc["meshes"][nd["mesh"].get<size_t>()].contains("weights"))
      out[i] = doc["meshes"][nd["mesh"].get<size_t>()]["weights"].get<std::vector<double>>();
  }
  return out;
}

struct BruteParticle {
  vec3 c;  // world centre
  double r = 0, tau = 0;
  const ParticleSystem* system = nullptr;  // for its detail texture
  size_t index = 0;
};

// World-space triangles and spheres of a scene.
struct BruteScene {
  std::vector<vec3> tri;  // 3 per triangle
  std::vector<BruteParticle> particles;
  const Scene* scene = nullptr;
};

// Places every mesh instance and particle of `scene` with `world`, indexed
// by each instance's node (sbv's scene model); particles are morphed by
// `weights` (per node, as json_weights gives them): base + sum w_k delta_k,
// radius and density held at 0 or above, a particle of radius 0 left out.
inline BruteScene brute_scene(const Scene& scene, const std::vector<mat4>& world, const std::vector<std::vector<double>>& weights = {}) {
  BruteScene b;
  b.scene = &scene;
  for (const MeshInstance& inst : scene.instances) {
    const Mesh& m = scene.meshes[size_t(inst.mesh)];
    for (uint32_t i : m.indices) b.tri.push_back(transform_point(world[size_t(inst.node)], vec3(m.positions[i])));
  }
  for (const ParticleSystem& ps : scene.particles) {
    const mat4& w = world[size_t(ps.node)];
    const double rs = std::cbrt(std::abs(glm::determinant(mat3(w))));
    if (!(rs > 0)) continue;
    const std::vector<double> none;
    const std::vector<double>& wk = size_t(ps.node) < weights.size() ? weights[size_t(ps.node)] : none;
    for (size_t i = 0; i < ps.positions.size(); ++i) {
      vec3 p = ps.positions[i];
      double r = ps.radius[i], tau = ps.density[i];
      for (size_t k = 0; k < wk.size() && k < ps.targets.size(); ++k) {
        const ParticleMorphTarget& d = ps.targets[k];
        if (!d.position.empty()) p += wk[k] * d.position[i];
        if (!d.radius.empty()) r += wk[k] * d.radius[i];
        if (!d.density.empty()) tau += wk[k] * d.density[i];
      }
      if (!(r > 0)) continue;
      b.particles.push_back({transform_point(w, p), r * rs, std::max(tau, 0.0) / rs, &ps, i});
    }
  }
  return b;
}

struct BruteHit {
  double t = inf;       // nearest triangle beyond the near plane
  double margin = 0.0;  // smallest barycentric of that hit (distance to its triangle's edges)
  double tau = 0.0;     // article-model optical depth of all particles, clipped to [t_near, t]
  double tangency = inf;  // smallest |1 - d/r| over the particles on or near the ray
};

// A particle's detail value on a ray, written out here in world space (the
// docs/scenes.md's definition, not shade/detail.h): the billboard plane through the
// centre with the camera's back axis as normal, the point's offset along
// the camera's right and up axes over r, the texture sampled bilinearly in
// a frame and linearly between frames, repeating.
inline double brute_detail(const Scene& scene, const BruteParticle& p, const vec3& eye, const vec3& d, const mat3& camera_axes, double time) {
  const ParticleDetail& pd = p.system->detail;
  const DetailTexture& tex = scene.details[size_t(pd.texture)];
  const vec3 right = camera_axes[0], up = camera_axes[1], back = camera_axes[2];
  const double s = glm::dot(p.c - eye, back) / glm::dot(d, back);
  const vec3 q = eye + s * d - p.c;
  const vec3 at = p.system->detail_at[p.index];
  const double u = at.x + pd.scale * (1.0 + glm::dot(q, right) / p.r) / 2.0;
  const double v = at.y + pd.scale * (1.0 - glm::dot(q, up) / p.r) / 2.0;
  auto cell = [](double c, int n, int* i0, int* i1) {
    const double f = std::floor(c);
    *i0 = int(((long long)f % n + n) % n);
    *i1 = (*i0 + 1) % n;
    return c - f;
  };
  int x0, x1, y0, y1, f0, f1;
  const double ax = cell(u * tex.width - 0.5, tex.width, &x0, &x1), ay = cell(v * tex.height - 0.5, tex.height, &y0, &y1);
  const double af = cell((at.z + time) * tex.fps, tex.frames, &f0, &f1);
  auto bilinear = [&](int f) {
    return (1 - ay) * ((1 - ax) * tex.at(f, x0, y0) + ax * tex.at(f, x1, y0)) + ay * ((1 - ax) * tex.at(f, x0, y1) + ax * tex.at(f, x1, y1));
  };
  return (1 - af) * bilinear(f0) + af * bilinear(f1);
}

// The ray from `eye` along the unit world direction `d`; the near plane is
// at distance t_near along it. `camera_axes` (world right, up, back) and
// `time` place detail textures (a scene without them does not read them).
inline BruteHit brute_trace(const BruteScene& b, const vec3& eye, const vec3& d, double t_near, const mat3& camera_axes = mat3(1.0),
                            double time = 0.0) {
  BruteHit h;
  for (size_t k = 0; k + 2 < b.tri.size(); k += 3) {
    const vec3 p0 = b.tri[k], e1 = b.tri[k + 1] - p0, e2 = b.tri[k + 2] - p0;
    const vec3 pv = glm::cross(d, e2);
    const double det = glm::dot(e1, pv);
    if (det == 0.0) continue;
    const vec3 s = eye - p0;
    const double u = glm::dot(s, pv) / det;
    const vec3 qv = glm::cross(s, e1);
    const double v = glm::dot(d, qv) / det;
    const double t = glm::dot(e2, qv) / det;
    if (u < 0 || v < 0 || u + v > 1 || !(t > t_near) || !(t < h.t)) continue;
    h.t = t;
    h.margin = std::min({u, v, 1 - u - v});
  }
  for (const BruteParticle& p : b.particles) {
    const vec3 P = p.c - eye;
    const double tc = glm::dot(P, d);
    const double dd = glm::length(P - tc * d);
    h.tangency = std::min(h.tangency, std::abs(1.0 - dd / p.r));
    if (dd >= p.r) continue;
    const double w = std::sqrt(p.r * p.r - dd * dd);
    const double a = std::max(tc - w, t_near), e = std::min(tc + w, h.t);
    const double tau = p.system && p.system->detail.texture >= 0
                           ? p.tau * (1.0 + p.system->detail.amplitude * (2.0 * brute_detail(*b.scene, p, eye, d, camera_axes, time) - 1.0))
                           : p.tau;
    if (e > a) h.tau += tau * (1.0 - dd / p.r) * (e - a);
  }
  return h;
}

}  // namespace sbv::test
