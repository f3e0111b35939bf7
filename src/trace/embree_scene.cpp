#include <sbv/trace/embree_scene.h>

#include <sbv/shade/shade.h>
#include <sbv/trace/bounds.h>

#include <sbv/util/error.h>

#include <embree3/rtcore.h>
#include <glm/gtx/component_wise.hpp>

#include <cmath>
#include <limits>

#include <algorithm>
#include <mutex>
#include <new>
#include <string>

namespace sbv {

const char* embree_version() { return "Embree " RTC_VERSION_STRING; }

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

namespace {

using bound::kEps;  // unit roundoff of double (trace/bounds.h)

// The ray of one intersect() call, carried into Embree's callbacks, and the
// nearest hit so far in double.
struct TriangleContext {
  RTCIntersectContext ctx;  // first member: Embree passes &ctx back
  const std::vector<TriangleBvh::Placed>* placed;
  TriangleTest test;
  vec3 d;                   // the double ray (unit, world orientation, eye at 0)
  double tnear, tfar;
  NearestSurface best;      // t = inf: none yet
  double uncertain = inf;   // nearest candidate whose decision lies within rounding of flipping
};

// Nearer of two hits; equal distances by (instance, triangle): traversal
// order never matters.
bool nearer(double t, int inst, int tri, const NearestSurface& b) {
  if (t != b.t) return t < b.t;
  return inst != b.instance ? inst < b.instance : tri < b.triangle;
}

// Woop, Benthin and Wald's watertight ray-triangle test (JCGT 2(1), 2013)
// in double, ray origin 0, with a forward error bound. Returns false on a
// miss; *uncertain is set when rounding could flip the decision (an edge
// function or the distance within its error of the boundary).
struct Watertight {
  double t = 0.0, b1 = 0.0, b2 = 0.0, t_bound = 0.0;
  bool uncertain = false;
};
bool watertight(const vec3& d, const vec3& A, const vec3& B, const vec3& C, double tnear, double tfar, Watertight* out) {
  // Axis of the largest direction component; swap to keep the winding.
  const vec3 ad = glm::abs(d);
  int kz = ad.x > ad.y ? (ad.x > ad.z ? 0 : 2) : (ad.y > ad.z ? 1 : 2);
  int kx = (kz + 1) % 3, ky = (kx + 1) % 3;
  if (d[kz] < 0.0) std::swap(kx, ky);
  const double Sx = d[kx] / d[kz], Sy = d[ky] / d[kz], Sz = 1.0 / d[kz];
  const double Ax = A[kx] - Sx * A[kz], Ay = A[ky] - Sy * A[kz];
  const double Bx = B[kx] - Sx * B[kz], By = B[ky] - Sy * B[kz];
  const double Cx = C[kx] - Sx * C[kz], Cy = C[ky] - Sy * C[kz];
  double U = Cx * By - Cy * Bx, V = Ax * Cy - Ay * Cx, W = Bx * Ay - By * Ax;
  // Exactly on an edge: the products again in long double (the paper's
  // fallback), so that a ray through a shared edge meets one side.
  if (U == 0.0 || V == 0.0 || W == 0.0) {
    using ld = long double;
    U = double(ld(Cx) * ld(By) - ld(Cy) * ld(Bx));
    V = double(ld(Ax) * ld(Cy) - ld(Ay) * ld(Cx));
    W = double(ld(Bx) * ld(Ay) - ld(By) * ld(Ax));
  }
  // Error of the edge functions: each sheared coordinate carries the
  // vertex's placement rounding and the shear's (|S| <= 1), under
  // 4 eps M for M the largest vertex coordinate; each product's rounding
  // adds 2 eps of its terms.
  const double M = std::max({glm::compMax(glm::abs(A)), glm::compMax(glm::abs(B)), glm::compMax(glm::abs(C))});
  const double ec = 4.0 * kEps * M;
  const double eU = ec * (std::abs(Bx) + std::abs(By) + std::abs(Cx) + std::abs(Cy) + 2.0 * ec) + 2.0 * kEps * (std::abs(Cx * By) + std::abs(Cy * Bx));
  const double eV = ec * (std::abs(Ax) + std::abs(Ay) + std::abs(Cx) + std::abs(Cy) + 2.0 * ec) + 2.0 * kEps * (std::abs(Ax * Cy) + std::abs(Ay * Cx));
  const double eW = ec * (std::abs(Ax) + std::abs(Ay) + std::abs(Bx) + std::abs(By) + 2.0 * ec) + 2.0 * kEps * (std::abs(Bx * Ay) + std::abs(By * Ax));
  const bool edge_close = std::abs(U) <= eU || std::abs(V) <= eV || std::abs(W) <= eW;
  const bool inside = !((U < 0.0 || V < 0.0 || W < 0.0) && (U > 0.0 || V > 0.0 || W > 0.0));
  const double det = U + V + W;
  if (det == 0.0) return false;  // the ray lies in the triangle's plane
  const double T = U * (Sz * A[kz]) + V * (Sz * B[kz]) + W * (Sz * C[kz]);
  const double t = T / det;
  // Distance error: the plane moves by the placement and shear rounding
  // (~8 eps M) along its normal, seen at the angle between ray and plane
  // (|det| / (twice the area) is the cosine, in the sheared frame), plus
  // the division's and the direction's rounding.
  const vec3 n = glm::cross(B - A, C - A);
  const double nl = glm::length(n), cosine = nl > 0.0 ? std::abs(glm::dot(n, d)) / nl : 0.0;
  const double t_bound = cosine > 0.0 ? (16.0 * kEps * M + 8.0 * kEps * std::abs(t)) / cosine : inf;
  out->t = t;
  out->b1 = V / det;
  out->b2 = W / det;
  out->t_bound = t_bound;
  const bool in_range = t > tnear && t <= tfar;
  out->uncertain = (edge_close || std::abs(t - tnear) <= t_bound || std::abs(t - tfar) <= t_bound) && (t + t_bound > tnear);
  return inside && in_range;
}

// The fault the stress suite plants: Moller-Trumbore in float on the
// float-rounded vertices and ray, as a float tracer decides.
bool float_moller(const vec3& dd, const vec3& A, const vec3& B, const vec3& C, double tnear, double tfar, Watertight* out) {
  const glm::vec3 d(dd), a(A), e1 = glm::vec3(B) - a, e2 = glm::vec3(C) - a;
  const glm::vec3 p = glm::cross(d, e2);
  const float det = glm::dot(e1, p);
  if (det == 0.0f) return false;
  const glm::vec3 s = -a, q = glm::cross(s, e1);
  const float u = glm::dot(s, p) / det, v = glm::dot(d, q) / det, t = glm::dot(e2, q) / det;
  if (u < 0.0f || v < 0.0f || u + v > 1.0f) return false;
  out->t = t;
  out->b1 = u;
  out->b2 = v;
  out->t_bound = 0.0;
  out->uncertain = false;
  return t > tnear && t <= tfar;
}

// t = n.A / n.d for the plane through the double-double vertices (n from
// their double-double edges), the bound that of the ray's own rounding.
void refine_distance(const TriangleBvh::Placed& pl, const uint32_t* i, const vec3& d, Watertight* w) {
  auto vertex = [&](uint32_t k) {
    const vec3 &h = pl.v[k], &l = pl.lo[k];
    return dvec3(dd(h.x, l.x), dd(h.y, l.y), dd(h.z, l.z));
  };
  const dvec3 A = vertex(i[0]), n = cross(vertex(i[1]) - A, vertex(i[2]) - A);
  const dd den = dot(n, dvec3(d));
  if (den.hi == 0.0) return;
  w->t = (dot(n, A) / den).value();
  const vec3 nv = n.value();
  const double cosine = std::abs(glm::dot(nv, d)) / glm::length(nv);
  w->t_bound = 8.0 * kEps * std::abs(w->t) / cosine;
}

void triangle_bounds(const RTCBoundsFunctionArguments* args) {
  const auto* pl = static_cast<const TriangleBvh::Placed*>(args->geometryUserPtr);
  const uint32_t* i = &pl->mesh->indices[3 * size_t(args->primID)];
  const vec3 &a = pl->v[i[0]], &b = pl->v[i[1]], &c = pl->v[i[2]];
  const vec3 lo = glm::min(a, glm::min(b, c)), hi = glm::max(a, glm::max(b, c));
  // Outward past the float ray's rounding: its direction is off the double
  // ray's by under 1.1e-7 rad, so at the box's distance (<= sqrt(3) M) the
  // two rays part by under 2e-7 M; 1e-6 M covers that and Embree's own.
  const double M = std::max(glm::compMax(glm::abs(lo)), glm::compMax(glm::abs(hi)));
  const double margin = 1e-6 * M + 1e-30;
  RTCBounds* o = args->bounds_o;
  const float inf_f = std::numeric_limits<float>::infinity();
  o->lower_x = std::nextafter(float(lo.x - margin), -inf_f);
  o->lower_y = std::nextafter(float(lo.y - margin), -inf_f);
  o->lower_z = std::nextafter(float(lo.z - margin), -inf_f);
  o->upper_x = std::nextafter(float(hi.x + margin), inf_f);
  o->upper_y = std::nextafter(float(hi.y + margin), inf_f);
  o->upper_z = std::nextafter(float(hi.z + margin), inf_f);
}

// Decides one candidate in double and keeps the nearest; narrows Embree's
// float tfar (rounded up) so that farther boxes are culled. Never throws.
void triangle_intersect(const RTCIntersectFunctionNArguments* args) {
  if (args->N != 1 || args->valid[0] != -1) return;  // rtcIntersect1 only
  auto* tc = reinterpret_cast<TriangleContext*>(args->context);
  const auto* pl = static_cast<const TriangleBvh::Placed*>(args->geometryUserPtr);
  const unsigned tri = args->primID;
  const uint32_t* i = &pl->mesh->indices[3 * size_t(tri)];
  Watertight w;
  const bool hit = tc->test == TriangleTest::watertight
                       ? watertight(tc->d, pl->v[i[0]], pl->v[i[1]], pl->v[i[2]], tc->tnear, tc->tfar, &w)
                       : float_moller(tc->d, pl->v[i[0]], pl->v[i[1]], pl->v[i[2]], tc->tnear, tc->tfar, &w);
  // A triangle far larger than the distance to its hit: the double
  // vertices' rounding (eps M) is too coarse for t; the plane again in
  // double-double from the exact vertices.
  if (hit && tc->test == TriangleTest::watertight && w.t_bound > 1e-12 * std::abs(w.t)) refine_distance(*pl, i, tc->d, &w);
  if (w.uncertain) tc->uncertain = std::min(tc->uncertain, std::max(w.t - w.t_bound, tc->tnear));
  if (!hit || !nearer(w.t, int(args->geomID), int(tri), tc->best)) return;
  tc->best.t = w.t;
  tc->best.instance = int(args->geomID);
  tc->best.triangle = int(tri);
  tc->best.b1 = w.b1;
  tc->best.b2 = w.b2;
  tc->best.t_bound = w.t_bound;
  auto* rh = reinterpret_cast<RTCRayHit*>(args->rayhit);
  const float far = std::nextafter(float(w.t + w.t_bound + 1e-6 * w.t), std::numeric_limits<float>::infinity());
  rh->ray.tfar = std::min(rh->ray.tfar, far);
  rh->hit.geomID = args->geomID;
  rh->hit.primID = tri;
}

}  // namespace

TriangleBvh::TriangleBvh(const EmbreeDevice& device, const Scene& scene, const Pose& pose, const dvec3& eye, TriangleTest test)
    : rtc_scene_(nullptr, release_embree_scene), test_(test) {
  RTCDevice dev = static_cast<RTCDevice>(device.handle());
  RTCScene rs = rtcNewScene(dev);
  rtc_scene_.reset(rs);
  rtcSetSceneFlags(rs, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(rs, RTC_BUILD_QUALITY_HIGH);
  placed_.resize(scene.instances.size());
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const MeshInstance& inst = scene.instances[i];
    const Mesh& mesh = scene.meshes[inst.mesh];
    const DAffine& w = pose.world_dd[size_t(inst.node)];
    Placed& pl = placed_[i];
    pl.mesh = &mesh;
    pl.normal_from_object = normal_matrix(pose.world[size_t(inst.node)]);
    pl.v.resize(mesh.positions.size());
    pl.lo.resize(mesh.positions.size());
    for (size_t k = 0; k < mesh.positions.size(); ++k) {
      const dvec3 pd = eye_relative_dpoint(w, vec3(mesh.positions[k]), eye);
      const vec3 p = pd.value();
      if (!(std::abs(p.x) <= kMaxTraceCoordinate && std::abs(p.y) <= kMaxTraceCoordinate && std::abs(p.z) <= kMaxTraceCoordinate)) {
        throw Error({scene.path, "/meshes/" + std::to_string(mesh.gltf_mesh) + "/primitives/" + std::to_string(mesh.gltf_primitive)},
                    "vertex " + std::to_string(k) + " placed by node " + std::to_string(inst.node) +
                        " lies beyond 1e17 of the eye (or is not finite); the triangle tracer cannot represent it");
      }
      pl.v[k] = p;
      pl.lo[k] = vec3(pd.x.lo, pd.y.lo, pd.z.lo);
    }
    const size_t n = triangle_count(mesh);
    triangles_ += n;
    if (n == 0) continue;
    GeometryRef geom{rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_USER)};
    RTCGeometry g = geom.g;
    rtcSetGeometryUserPrimitiveCount(g, unsigned(n));
    rtcSetGeometryUserData(g, &pl);
    rtcSetGeometryBoundsFunction(g, triangle_bounds, nullptr);
    rtcSetGeometryIntersectFunction(g, triangle_intersect);
    device.check("triangle geometry");
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(rs, g, unsigned(i));  // geomID = instance index (the scene keeps a reference)
  }
  rtcCommitScene(rs);
  device.check("triangle BVH build");
}

bool TriangleBvh::intersect(const vec3& d, double tnear, double tfar, NearestSurface* hit) const {
  TriangleContext tc;
  rtcInitIntersectContext(&tc.ctx);
  tc.placed = &placed_;
  tc.test = test_;
  tc.d = d;
  tc.tnear = tnear;
  tc.tfar = tfar;
  RTCRayHit rh;
  rh.ray.org_x = rh.ray.org_y = rh.ray.org_z = 0.0f;
  rh.ray.dir_x = float(d.x); rh.ray.dir_y = float(d.y); rh.ray.dir_z = float(d.z);
  rh.ray.tnear = 0.0f;  // the near plane is decided in double
  rh.ray.tfar = std::isfinite(tfar) ? std::nextafter(float(tfar * (1.0 + 1e-6)), std::numeric_limits<float>::infinity())
                                    : std::numeric_limits<float>::infinity();
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.ray.time = 0.0f;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(static_cast<RTCScene>(rtc_scene_.get()), &tc.ctx, &rh);
  NearestSurface& b = tc.best;
  if (b.instance < 0) {
    // No hit; a rejected candidate that rounding could have kept leaves the
    // distance uncertain.
    if (std::isfinite(tc.uncertain)) {
      *hit = NearestSurface{};
      hit->t_bound = inf;
    }
    return false;
  }
  if (tc.uncertain <= b.t) b.t_bound = inf;  // a nearer candidate's decision, or this one's, could flip
  const Placed& pl = placed_[size_t(b.instance)];
  const uint32_t* tri = &pl.mesh->indices[3 * size_t(b.triangle)];
  const vec3 e1 = pl.v[tri[1]] - pl.v[tri[0]], e2 = pl.v[tri[2]] - pl.v[tri[0]];
  b.normal = surface_normal(*pl.mesh, tri, b.b1, b.b2, pl.normal_from_object, [&] { return glm::cross(e1, e2); });
  *hit = b;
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
