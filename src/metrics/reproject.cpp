// Exact reprojection (reproject.h; docs/design.md, "Popping, measured exactly"),
// in three stages per pixel: its contributors now with their blend
// weights, each one's place then, and the mean of their raster points.
#include <sbv/metrics/reproject.h>

#include <sbv/scene/animation.h>
#include <sbv/scene/camera.h>
#include <sbv/trace/embree_scene.h>
#include <sbv/util/parallel.h>

#include <algorithm>
#include <cmath>

namespace sbv {
namespace {

// One frame's pose and what its rays need.
struct Frame {
  View view;
  Pose pose;
  std::unique_ptr<TriangleBvh> tris;  // null: no meshes
};

Frame make_frame(const EmbreeDevice& device, const Scene& scene, int camera, double t, int width, int height) {
  Frame f{make_view(scene, camera, t, width, height), scene_pose(scene, t), nullptr};
  if (!scene.instances.empty()) f.tris = std::make_unique<TriangleBvh>(device, scene, f.pose, f.view.eye);
  return f;
}

// What a pixel shows, one part of it: a point moving with a particle or a
// surface, or the background's direction, and its blend weight.
struct Contributor {
  enum Kind { particle, surface, background } kind;
  double weight = 0;
  vec3 at{0.0};  // eye-relative world point now (background: the unit direction)
  int id = -1;   // particle: flat id; surface: instance
  vec3 object{0.0};  // surface: the point in its mesh's object space
  int triangle = -1;
};

// Stage 1: the contributors of the ray `dir` (world orientation, unit):
// the particles of its exact pairs front to back by their clipped chords'
// midpoints, each weighted alpha times the transmittance before it, then
// the surface or the background with what is left.
void contributors(const Scene& scene, const Frame& now, const vec3& dir, double t_near, const ExactPair* p, const ExactPair* end,
                  std::vector<Contributor>& out, std::vector<std::pair<double, const ExactPair*>>& order) {
  out.clear();
  order.clear();
  NearestSurface hit;
  const bool surface = now.tris && now.tris->intersect(dir, t_near, &hit);
  const double far = surface ? hit.t : inf;
  for (; p != end; ++p) {
    if (!(p->ds > 0) || !(p->alpha > 0)) continue;
    const double a = std::max(p->t0, t_near), b = std::min(p->t1, far);
    order.emplace_back(0.5 * (a + b), p);
  }
  std::sort(order.begin(), order.end(), [](const auto& l, const auto& r) {
    return l.first < r.first || (l.first == r.first && l.second->particle < r.second->particle);
  });
  double transmittance = 1.0;
  for (const auto& [mid, pair] : order) {
    Contributor c{Contributor::particle, transmittance * pair->alpha, dir * mid, pair->particle};
    out.push_back(c);
    transmittance *= 1.0 - pair->alpha;
  }
  if (surface) {
    const MeshInstance& inst = scene.instances[size_t(hit.instance)];
    const Mesh& mesh = scene.meshes[size_t(inst.mesh)];
    const uint32_t* tri = &mesh.indices[3 * size_t(hit.triangle)];
    const vec3 object = (1.0 - hit.b1 - hit.b2) * vec3(mesh.positions[tri[0]]) + hit.b1 * vec3(mesh.positions[tri[1]]) +
                        hit.b2 * vec3(mesh.positions[tri[2]]);
    Contributor c{Contributor::surface, transmittance, dir * hit.t, hit.instance};
    c.object = object;
    c.triangle = hit.triangle;
    out.push_back(c);
  } else {
    out.push_back({Contributor::background, transmittance, dir, -1});
  }
}

// Where particle `id` is at a pose: its centre (eye-relative, world
// orientation), its node's linear part and its radius in object units.
struct Placed {
  vec3 centre{0.0};
  mat3 linear{1.0};
  double radius = 0;
};
Placed place_particle(const Scene& scene, const Pose& pose, const dvec3& eye, int id) {
  const auto [s, i] = particle_of_flat_id(scene, id);
  const ParticleSystem& ps = scene.particles[size_t(s)];
  const MorphedParticle mp = morphed_particle(ps, pose.weights[size_t(ps.node)], size_t(i));
  return {eye_relative_point(pose.world_dd[size_t(ps.node)], mp.position, eye), mat3(pose.world[size_t(ps.node)]), mp.radius};
}

// Stage 2: a contributor's raster point then, or false where it was hidden
// (behind a surface, before the near plane, outside the view).
bool raster_then(const Scene& scene, const Frame& now, const Frame& then, const Contributor& c,
                 vec2* out) {
  vec3 at_then;  // eye-relative (then's eye), world orientation
  switch (c.kind) {
    case Contributor::background: {
      const vec3 v = mat3(then.view.camera_from_world) * c.at;
      if (!(v.z < 0)) return false;
      *out = camera_to_raster(then.view, v);
      return out->x >= 0 && out->x <= then.view.width && out->y >= 0 && out->y <= then.view.height;
    }
    case Contributor::particle: {
      const Placed a = place_particle(scene, now.pose, now.view.eye, c.id);
      const Placed b = place_particle(scene, then.pose, then.view.eye, c.id);
      // Gone then (morphed to radius 0, a node scaled to 0): hidden.
      if (!(b.radius > 0) || !(std::abs(glm::determinant(b.linear)) > 0)) return false;
      // The point's offset from the centre in object units, carried along.
      const vec3 local = glm::inverse(a.linear) * (c.at - a.centre) / a.radius;
      at_then = b.centre + b.linear * (local * b.radius);
      break;
    }
    case Contributor::surface: {
      const MeshInstance& inst = scene.instances[size_t(c.id)];
      at_then = eye_relative_point(then.pose.world_dd[size_t(inst.node)], c.object, then.view.eye);
      break;
    }
  }
  const vec3 v = mat3(then.view.camera_from_world) * at_then;
  if (!(-v.z > then.view.znear)) return false;
  *out = camera_to_raster(then.view, v);
  if (!(out->x >= 0 && out->x <= then.view.width && out->y >= 0 && out->y <= then.view.height)) return false;
  if (!then.tris) return true;
  // Hidden if a surface lies nearer on the eye's ray to it than it does
  // (its own triangle, met at its own distance, does not hide it).
  const double dist = glm::length(at_then);
  const vec3 dir = at_then / dist;
  NearestSurface hit;
  if (!then.tris->intersect(dir, then.view.znear / -(v.z / dist), dist * (1 + 1e-9), &hit)) return true;
  if (c.kind == Contributor::surface && hit.instance == c.id && hit.triangle == c.triangle) return true;
  return hit.t >= dist * (1 - 1e-6);
}

}  // namespace

Reprojection reproject(const Scene& scene, int camera, double now_t, double then_t, int width, int height,
                       const std::vector<ExactPair>& pairs_now) {
  EmbreeDevice device;
  const Frame now = make_frame(device, scene, camera, now_t, width, height);
  const Frame then = make_frame(device, scene, camera, then_t, width, height);
  const PairIndex index = index_pairs(now.view, pairs_now);

  Reprojection r;
  r.width = width, r.height = height;
  r.from.assign(size_t(width) * size_t(height), vec2f(0.0f));
  r.valid.assign(size_t(width) * size_t(height), 0);
  parallel_rows(height, 8, [&](int y0, int y1) {
    std::vector<Contributor> cs;
    std::vector<std::pair<double, const ExactPair*>> order;
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < width; ++x) {
        const size_t i = size_t(y) * size_t(width) + size_t(x);
        const vec3 v = camera_ray_direction(now.view, x + 0.5, y + 0.5);
        const vec3 dir = mat3(now.view.world_from_camera) * v;
        contributors(scene, now, dir, now.view.znear / -v.z, pairs_now.data() + index.start[i], pairs_now.data() + index.start[i + 1], cs, order);
        // Stage 3: the weighted mean of the visible contributors' raster
        // points; masked if one that counts was hidden.
        vec2 sum(0.0);
        double weight = 0;
        bool ok = true;
        for (const Contributor& c : cs) {
          if (!(c.weight > 0)) continue;
          vec2 q;
          if (raster_then(scene, now, then, c, &q)) {
            sum += c.weight * q;
            weight += c.weight;
          } else if (c.weight >= kReprojectWeight) {
            ok = false;
            break;
          }
        }
        if (ok && weight > 0) {
          r.from[i] = vec2f(sum / weight);
          r.valid[i] = 1;
        }
      }
  });
  r.valid_pixels = size_t(std::count(r.valid.begin(), r.valid.end(), uint8_t(1)));
  return r;
}

Plane<vec3f> warp(const Plane<vec3f>& then_img, const Reprojection& r, const Plane<vec3f>& now_img) {
  Plane<vec3f> out = now_img;
  const int w = then_img.width, h = then_img.height;
  for (size_t i = 0; i < out.data.size(); ++i) {
    if (!r.valid[i]) continue;
    const double fx = std::clamp(double(r.from[i].x) - 0.5, 0.0, double(w - 1));
    const double fy = std::clamp(double(r.from[i].y) - 0.5, 0.0, double(h - 1));
    const int x0 = int(fx), y0 = int(fy);
    const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
    const float ax = float(fx - x0), ay = float(fy - y0);
    out.data[i] = (1 - ay) * ((1 - ax) * then_img(x0, y0) + ax * then_img(x1, y0)) + ay * ((1 - ax) * then_img(x0, y1) + ax * then_img(x1, y1));
  }
  return out;
}

Plane<float> warped_ldr_flip(const Plane<vec3f>& then_img, const Reprojection& r, const Plane<vec3f>& now_img, const FlipSide& now_side,
                             double ppd) {
  Plane<float> f = ldr_flip(flip_side(warp(then_img, r, now_img), ppd), now_side);
  for (size_t i = 0; i < f.data.size(); ++i)
    if (!r.valid[i]) f.data[i] = 0;
  return f;
}

int warp_border(int width, int height) { return std::min(20, std::min(width, height) / 16); }

double masked_mean(const Plane<float>& v, const Reprojection& r) {
  const int b = warp_border(r.width, r.height);
  double s = 0;
  size_t n = 0;
  for (int y = b; y < r.height - b; ++y)
    for (int x = b; x < r.width - b; ++x) {
      const size_t i = size_t(y) * size_t(r.width) + size_t(x);
      if (!r.valid[i]) continue;
      s += v.data[i];
      ++n;
    }
  return n ? s / double(n) : 0.0;
}

}  // namespace sbv
