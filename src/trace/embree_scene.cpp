#include "trace/embree_scene.h"

#include "shade/shade.h"

#include "util/error.h"

#include <embree3/rtcore.h>

#include <cmath>

#include <algorithm>
#include <mutex>
#include <new>
#include <string>

namespace sbv {

struct EmbreeDevice::State {
  RTCDevice device = nullptr;
  mutable std::mutex mutex;
  std::string first_error;  // recorded by the callback, thrown by check()
  bool out_of_memory = false;
};

namespace {
// Embree's error codes in words (rtcore_device.h).
const char* embree_error_words(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE: return "no error";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "this CPU is not supported (Embree 3 needs SSE2)";
    case RTC_ERROR_CANCELLED: return "cancelled";
    default: return "unknown error";
  }
}

void record_error(void* user, RTCError code, const char* msg) {
  auto* s = static_cast<EmbreeDevice::State*>(user);
  std::lock_guard<std::mutex> lock(s->mutex);
  if (s->first_error.empty())
    s->first_error = std::string("Embree: ") + embree_error_words(code) + (msg && *msg ? std::string(" (") + msg + ")" : "");
  if (code == RTC_ERROR_OUT_OF_MEMORY) s->out_of_memory = true;
}
}  // namespace

EmbreeDevice::EmbreeDevice() : state_(std::make_unique<State>()) {
  state_->device = rtcNewDevice(nullptr);
  if (!state_->device) {
    // Out of memory (an address-space limit too small for Embree's thread
    // pools) is what `new` would have thrown; anything else is the input's
    // or the machine's, said in words.
    const RTCError code = rtcGetDeviceError(nullptr);
    if (code == RTC_ERROR_OUT_OF_MEMORY) throw std::bad_alloc();
    throw Error({"", "embree"}, std::string("cannot create an Embree device: ") + embree_error_words(code));
  }
  rtcSetDeviceErrorFunction(state_->device, record_error, state_.get());
}

EmbreeDevice::~EmbreeDevice() {
  if (state_ && state_->device) rtcReleaseDevice(state_->device);
}
EmbreeDevice::EmbreeDevice(EmbreeDevice&&) noexcept = default;
EmbreeDevice& EmbreeDevice::operator=(EmbreeDevice&&) noexcept = default;

void* EmbreeDevice::handle() const { return state_->device; }

void EmbreeDevice::check(const char* step) const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  if (state_->out_of_memory) throw std::bad_alloc();
  if (!state_->first_error.empty()) throw Error({"", std::string("embree/") + step}, state_->first_error);
}

void release_embree_scene(void* scene) {
  if (scene) rtcReleaseScene(static_cast<RTCScene>(scene));
}

namespace {
// Holds a geometry until it is attached (and released) or an error unwinds.
struct GeometryRef {
  RTCGeometry g = nullptr;
  ~GeometryRef() {
    if (g) rtcReleaseGeometry(g);
  }
};
}  // namespace

// ---- triangles ----------------------------------------------------------

TriangleBvh::TriangleBvh(const EmbreeDevice& device, const Scene& scene, const std::vector<mat4>& world, const vec3& origin)
    : scene_(scene), rtc_scene_(nullptr, release_embree_scene) {
  RTCDevice dev = static_cast<RTCDevice>(device.handle());
  RTCScene rs = rtcNewScene(dev);
  rtc_scene_.reset(rs);
  rtcSetSceneBuildQuality(rs, RTC_BUILD_QUALITY_HIGH);
  eye_from_object_.reserve(scene.instances.size());
  normal_from_object_.reserve(scene.instances.size());
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const MeshInstance& inst = scene.instances[i];
    const Mesh& mesh = scene.meshes[inst.mesh];
    const mat4& m = world[inst.node];
    // Translation applied last, in double: world point first, then -origin.
    eye_from_object_.push_back(m);
    eye_from_object_.back()[3] = vec4(vec3(m[3]) - origin, 1.0);
    normal_from_object_.push_back(normal_matrix(m));
    GeometryRef geom{rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE)};
    RTCGeometry g = geom.g;
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                          std::max<size_t>(1, mesh.positions.size())));
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                               triangle_count(mesh)));
    device.check("geometry buffers");
    for (size_t k = 0; k < mesh.positions.size(); ++k) {
      const vec3 p = transform_point(eye_from_object_.back(), vec3(mesh.positions[k]));
      if (!(std::abs(p.x) <= kMaxTraceCoordinate && std::abs(p.y) <= kMaxTraceCoordinate && std::abs(p.z) <= kMaxTraceCoordinate)) {
        throw Error({scene.path, "/meshes/" + std::to_string(mesh.gltf_mesh) + "/primitives/" + std::to_string(mesh.gltf_primitive)},
                    "vertex " + std::to_string(k) + " placed by node " + std::to_string(inst.node) +
                        " lies beyond 1e15 of the eye (or is not finite); the triangle tracer cannot represent it");
      }
      v[3 * k] = float(p.x); v[3 * k + 1] = float(p.y); v[3 * k + 2] = float(p.z);
    }
    std::copy(mesh.indices.begin(), mesh.indices.end(), idx);
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(rs, g, unsigned(i));  // geomID = instance index (the scene keeps a reference)
    triangles_ += triangle_count(mesh);
  }
  rtcCommitScene(rs);
  device.check("triangle BVH build");
}

bool TriangleBvh::intersect(const vec3& d, double tnear, SurfaceHit* hit) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = rh.ray.org_y = rh.ray.org_z = 0.0f;
  rh.ray.dir_x = float(d.x); rh.ray.dir_y = float(d.y); rh.ray.dir_z = float(d.z);
  // Start a little before tnear (float rounding); the double re-test below
  // decides.
  rh.ray.tnear = float(std::max(0.0, tnear * (1.0 - 1e-6)));
  rh.ray.tfar = std::numeric_limits<float>::infinity();
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.ray.time = 0.0f;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(static_cast<RTCScene>(rtc_scene_.get()), &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  // Recompute in double: the distance to the hit triangle's plane from the
  // eye-placed (double) vertices, and the barycentrics. The instance's
  // transform is its node's world matrix.
  const int inst = int(rh.hit.geomID), tri = int(rh.hit.primID);
  const Mesh& mesh = scene_.meshes[scene_.instances[inst].mesh];
  const mat4& m = eye_from_object_[size_t(inst)];
  const uint32_t i0 = mesh.indices[3 * tri], i1 = mesh.indices[3 * tri + 1], i2 = mesh.indices[3 * tri + 2];
  const vec3 p0 = transform_point(m, vec3(mesh.positions[i0]));
  const vec3 e1 = transform_point(m, vec3(mesh.positions[i1])) - p0;
  const vec3 e2 = transform_point(m, vec3(mesh.positions[i2])) - p0;
  const TriangleHit th = ray_triangle(-p0, d, e1, e2);
  double t = double(rh.ray.tfar), b1 = rh.hit.u, b2 = rh.hit.v;
  if (th.det != 0.0) {
    t = th.t;
    b1 = th.b1;
    b2 = th.b2;
  }
  if (!(t > tnear)) return false;  // Embree's float hit was just in front of the near plane
  hit->t = t;
  hit->instance = inst;
  hit->triangle = tri;
  hit->b1 = b1;
  hit->b2 = b2;
  hit->normal = surface_normal(mesh, &mesh.indices[3 * size_t(tri)], b1, b2, normal_from_object_[size_t(inst)],
                               [&] { return glm::cross(e1, e2); });
  return true;
}

// ---- spheres ------------------------------------------------------------

namespace {

// Intersection context carrying the candidate list into the filter.
struct CollectContext {
  RTCIntersectContext ctx;  // first member: Embree passes &ctx back
  SphereBvh::Query* q;
};

// Records every sphere once and rejects the hit, so that traversal goes on
// and reports all of them. Never allocates (ids holds one entry per sphere)
// and never throws: it runs inside Embree.
void collect_all(const RTCFilterFunctionNArguments* args) {
  const auto* cc = reinterpret_cast<const CollectContext*>(args->context);
  SphereBvh::Query& q = *cc->q;
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const unsigned id = RTCHitN_primID(args->hit, args->N, i);
    if (q.stamp[id] != q.epoch) {
      q.stamp[id] = q.epoch;
      q.ids.push_back(id);
    }
    args->valid[i] = 0;
  }
}

}  // namespace

SphereBvh::SphereBvh(const EmbreeDevice& device, const std::vector<ViewParticle>& particles)
    : rtc_scene_(nullptr, release_embree_scene), count_(particles.size()) {
  RTCDevice dev = static_cast<RTCDevice>(device.handle());
  RTCScene rs = rtcNewScene(dev);
  rtc_scene_.reset(rs);
  if (!particles.empty()) {
    GeometryRef geom{rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_SPHERE_POINT)};
    RTCGeometry g = geom.g;
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float),
                                                          particles.size()));
    device.check("sphere buffer");
    for (size_t i = 0; i < particles.size(); ++i) {
      const ViewParticle& p = particles[i];
      // Inflate past Embree's float error: centre rounding (~6e-8 |P|),
      // direction rounding (~6e-8 rad over the distance) and its own test.
      const double len = glm::length(p.p);
      const double r = p.r * (1.0 + 1e-5) + 1e-6 * (len + p.r);
      v[4 * i] = float(p.p.x); v[4 * i + 1] = float(p.p.y); v[4 * i + 2] = float(p.p.z);
      v[4 * i + 3] = float(r);
      if (len <= r) around_eye_.push_back(unsigned(i));
    }
    rtcSetGeometryIntersectFilterFunction(g, collect_all);
    rtcCommitGeometry(g);
    rtcAttachGeometry(rs, g);  // the scene keeps a reference; geom releases ours
  }
  rtcCommitScene(rs);
  device.check("sphere BVH build");
}

SphereBvh::Query SphereBvh::query() const {
  Query q;
  q.ids.reserve(count_);
  q.stamp.assign(count_, 0);
  return q;
}

void SphereBvh::candidates(const vec3& v, double tmax, Query* q) const {
  q->ids.clear();
  if (count_ == 0) return;
  if (++q->epoch == 0) {  // wrapped: forget all stamps
    std::fill(q->stamp.begin(), q->stamp.end(), 0u);
    q->epoch = 1;
  }
  // From inside a sphere Embree reports only the exit, possibly past tmax.
  for (unsigned id : around_eye_) {
    q->stamp[id] = q->epoch;
    q->ids.push_back(id);
  }
  CollectContext cc;
  rtcInitIntersectContext(&cc.ctx);
  cc.q = q;
  RTCRayHit rh;
  rh.ray.org_x = rh.ray.org_y = rh.ray.org_z = 0.0f;
  rh.ray.dir_x = float(v.x); rh.ray.dir_y = float(v.y); rh.ray.dir_z = float(v.z);
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = std::isfinite(tmax) ? float(tmax * (1.0 + 1e-6)) + 1e-6f : std::numeric_limits<float>::infinity();
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.ray.time = 0.0f;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(static_cast<RTCScene>(rtc_scene_.get()), &cc.ctx, &rh);
}

}  // namespace sbv
