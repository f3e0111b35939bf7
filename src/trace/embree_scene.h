// Embree 3, wrapped: a move-only device whose error callback records and
// whose callers check and throw; a triangle BVH placed relative to the eye
// (every mesh instance, distances recomputed in double); a sphere BVH of a
// view's particles in camera space that enumerates every sphere a ray meets.
// Embree's headers stay in the .cpp.
#pragma once

#include "scene/camera.h"

#include <cstdint>
#include <memory>
#include <vector>

namespace sbv {

// An Embree device. Throws sbv::Error if Embree reports an error.
class EmbreeDevice {
 public:
  EmbreeDevice();
  ~EmbreeDevice();
  EmbreeDevice(EmbreeDevice&&) noexcept;
  EmbreeDevice& operator=(EmbreeDevice&&) noexcept;
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;

  void* handle() const;                 // RTCDevice
  void check(const char* step) const;   // throws if an error was recorded

  struct State;

 private:
  std::unique_ptr<State> state_;
};

// An RTCScene that releases itself: a constructor that throws half-way
// (a failed check, a refused vertex) leaks nothing.
void release_embree_scene(void* scene);
using EmbreeSceneHandle = std::unique_ptr<void, void (*)(void*)>;

// Nearest opaque hit, recomputed in double.
struct SurfaceHit {
  double t = inf;          // Euclidean distance along the unit ray
  int instance = -1;       // index into Scene::instances
  int triangle = -1;
  double b1 = 0, b2 = 0;   // barycentrics of vertices 1 and 2
  vec3 normal{0.0};        // world space, interpolated if the mesh has normals, else geometric
};

// All mesh instances at time t, in world orientation but translated so that
// `origin` (the eye) is at 0: vertices are placed in double and only then
// rounded to float for Embree, so a scene far from the world origin keeps
// its precision near the eye (DESIGN §4). Each instance's transform is its
// node's world matrix, world[instance.node].
// Throws sbv::Error naming the mesh if a placed vertex is not finite or too
// large for Embree's float traversal (|x| > kMaxTraceCoordinate).
class TriangleBvh {
 public:
  TriangleBvh(const EmbreeDevice& device, const Scene& scene, const std::vector<mat4>& world, const vec3& origin);
  TriangleBvh(const TriangleBvh&) = delete;
  TriangleBvh& operator=(const TriangleBvh&) = delete;

  // Nearest hit of the ray origin + t d (d unit, world orientation) with
  // t > tnear; t and the barycentrics recomputed in double.
  bool intersect(const vec3& d, double tnear, SurfaceHit* hit) const;
  size_t triangles() const { return triangles_; }

 private:
  const Scene& scene_;
  std::vector<mat4> eye_from_object_;      // per instance: world[node] then -origin
  std::vector<mat3> normal_from_object_;   // per instance
  EmbreeSceneHandle rtc_scene_;            // released even when the constructor throws
  size_t triangles_ = 0;
};

// Largest coordinate, relative to the eye, that the triangle BVH accepts:
// Embree's float traversal asserts on rays and boxes beyond ~1.8e18.
constexpr double kMaxTraceCoordinate = 1e15;

// A view's particles (camera space) for enumerating every sphere on a ray.
// Embree's spheres are inflated slightly so that its float test never
// misses a sphere that the exact double test hits; callers confirm each
// candidate with ray_sphere_chord().
class SphereBvh {
 public:
  SphereBvh(const EmbreeDevice& device, const std::vector<ViewParticle>& particles);
  SphereBvh(const SphereBvh&) = delete;
  SphereBvh& operator=(const SphereBvh&) = delete;

  // Per-thread state of sphere queries: the candidates of the last ray, and
  // a stamp per particle that removes duplicates (Embree reports a sphere's
  // entry and exit) without sorting. Make one per thread with query().
  struct Query {
    std::vector<unsigned> ids;     // candidates of the last ray, in Embree's order
    std::vector<uint32_t> stamp;   // stamp[id] == epoch: already in ids
    uint32_t epoch = 0;
  };
  Query query() const;

  // Fills q->ids with every particle whose inflated sphere the ray t v
  // (origin at the eye, camera space) meets for t in [0, tmax], once each,
  // in no particular order. Spheres that contain the eye are always listed:
  // Embree reports only their exit, which may lie beyond tmax.
  // Never allocates.
  void candidates(const vec3& v, double tmax, Query* q) const;
  size_t size() const { return count_; }

 private:
  EmbreeSceneHandle rtc_scene_;
  size_t count_ = 0;
  std::vector<unsigned> around_eye_;  // inflated sphere contains the eye
};

}  // namespace sbv
