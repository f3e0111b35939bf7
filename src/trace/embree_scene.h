// Embree 3, wrapped: a move-only device whose error callback records and
// whose callers check and throw; a triangle BVH placed relative to the eye
// (every mesh instance, each hit decided in double); a sphere BVH of a
// view's particles in camera space that enumerates every sphere a ray meets.
// Embree's headers stay in the .cpp.
#pragma once

#include <sbv/scene/animation.h>
#include <sbv/scene/camera.h>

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

// Nearest opaque hit, decided and computed in double.
struct NearestSurface {
  double t = inf;          // Euclidean distance along the unit ray
  int instance = -1;       // index into Scene::instances
  int triangle = -1;
  double b1 = 0, b2 = 0;   // barycentrics of vertices 1 and 2
  vec3 normal{0.0};        // world space, interpolated if the mesh has normals, else geometric
  double t_bound = 0.0;    // forward error bound on t (docs/design.md, "Error bounds")
};

// How a candidate triangle is decided. watertight is sbv's: Woop, Benthin
// and Wald's watertight test (JCGT 2013) in double on the eye-relative
// double vertices. float_moller is the fault the stress suite plants
// (Moller-Trumbore in float, as a float tracer decides), to prove its
// triangle rows can fail.
enum class TriangleTest { watertight, float_moller };

// All mesh instances at one pose, placed relative to the eye (`eye`, world
// space) in double-double and rounded once to double, in world
// orientation: a scene far from the world origin keeps its precision near
// the eye (docs/design.md, "Placement relative to the eye"). Embree is the
// broad phase only: each triangle is a user primitive whose float box is
// rounded outward past the float ray's own rounding, traversed in Embree's
// robust mode, so no triangle a double ray meets is skipped; each
// candidate is then decided by `test` in double, ties by (instance,
// triangle). Throws sbv::Error naming the mesh if a placed vertex is not
// finite or too large (|x| > kMaxTraceCoordinate).
class TriangleBvh {
 public:
  TriangleBvh(const EmbreeDevice& device, const Scene& scene, const Pose& pose, const dvec3& eye,
              TriangleTest test = TriangleTest::watertight);
  TriangleBvh(const TriangleBvh&) = delete;
  TriangleBvh& operator=(const TriangleBvh&) = delete;

  // Nearest hit of the ray t d (d unit, world orientation, eye at 0) with
  // tnear < t <= tfar.
  bool intersect(const vec3& d, double tnear, double tfar, NearestSurface* hit) const;
  bool intersect(const vec3& d, double tnear, NearestSurface* hit) const { return intersect(d, tnear, inf, hit); }
  size_t triangles() const { return triangles_; }

  // One instance's placed triangles (public for Embree's callbacks).
  struct Placed {
    const Mesh* mesh = nullptr;
    std::vector<vec3> v;     // eye-relative vertices, double
    std::vector<vec3> lo;    // what rounding them to double left off (double-double v + lo)
    mat3 normal_from_object{1.0};
  };

 private:
  std::vector<Placed> placed_;             // per instance
  EmbreeSceneHandle rtc_scene_;            // released even when the constructor throws
  size_t triangles_ = 0;
  TriangleTest test_;
};

// Largest coordinate, relative to the eye, that the triangle BVH accepts:
// Embree's float traversal asserts on rays and boxes beyond ~1.8e18.
constexpr double kMaxTraceCoordinate = 1e17;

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
