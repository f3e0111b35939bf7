// Embree 3, wrapped: a move-only device whose error callback records and
// whose callers check and throw; a triangle BVH in world space (every mesh
// instance, distances recomputed in double); a sphere BVH of a view's
// particles in camera space that enumerates every sphere a ray meets.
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

// Nearest opaque hit, recomputed in double.
struct SurfaceHit {
  double t = inf;          // Euclidean distance along the unit ray
  int instance = -1;       // index into Scene::instances
  int triangle = -1;
  double b1 = 0, b2 = 0;   // barycentrics of vertices 1 and 2
  vec3 normal{0.0};        // world space, interpolated if the mesh has normals, else geometric
};

// All mesh instances at time t in world space.
class TriangleBvh {
 public:
  TriangleBvh(const EmbreeDevice& device, const Scene& scene, const std::vector<mat4>& world);
  ~TriangleBvh();
  TriangleBvh(const TriangleBvh&) = delete;
  TriangleBvh& operator=(const TriangleBvh&) = delete;

  // Nearest hit of the ray o + t d (d unit, world space), t > 0.
  bool intersect(const vec3& o, const vec3& d, SurfaceHit* hit) const;
  size_t triangles() const { return triangles_; }

 private:
  const Scene& scene_;
  std::vector<mat4> world_;
  std::vector<mat3> normal_from_object_;
  void* rtc_scene_ = nullptr;
  size_t triangles_ = 0;
};

// A view's particles (camera space) for enumerating every sphere on a ray.
// Embree's spheres are inflated slightly so that its float test never
// misses a sphere that the exact double test hits; callers confirm each
// candidate with ray_sphere_chord().
class SphereBvh {
 public:
  SphereBvh(const EmbreeDevice& device, const std::vector<ViewParticle>& particles);
  ~SphereBvh();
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
  // in no particular order. Never allocates.
  void candidates(const vec3& v, double tmax, Query* q) const;
  size_t size() const { return count_; }

 private:
  void* rtc_scene_ = nullptr;
  size_t count_ = 0;
};

}  // namespace sbv
