#include <sbv/trace/stress.h>

#include <sbv/scene/gltf_load.h>
#include <sbv/util/base64.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>

namespace sbv {

namespace {

// ---- the rows' scenes ----------------------------------------------------

// One node of a chain: translation, rotation (glm's w, x, y, z, any
// length: the file holds it as written) and scale.
struct NodeSpec {
  vec3 t{0.0};
  quat q{1.0, 0.0, 0.0, 0.0};
  vec3 s{1.0};
};

// A row's scene: a chain of nodes from a root to the content (particles,
// and triangles in a child of it under the identity), and another to the
// camera. Positions, radii and densities are float in the file; they are
// kept here as the floats' exact values.
struct Spec {
  std::vector<NodeSpec> content{NodeSpec{}}, camera{NodeSpec{}};
  std::vector<vec3> particles;
  std::vector<double> radii;
  double density = 1.0;
  std::vector<vec3> triangles;  // three vertices each, object space of the content leaf
  double yfov = 0.5, znear = 0.1, zfar = 0.0;  // zfar 0: none (infinite)
  int side = 17;
};

double f32(double x) { return double(float(x)); }
vec3 f32(const vec3& v) { return vec3(f32(v.x), f32(v.y), f32(v.z)); }

// The spec as a glTF file (17-digit numbers round-trip every double).
std::string to_gltf(const Spec& s) {
  using nlohmann::json;
  json doc = {{"asset", {{"version", "2.0"}, {"generator", "sbv stress"}}}, {"scene", 0}};
  std::string bin;
  json views = json::array(), accessors = json::array();
  auto add_floats = [&](const std::vector<float>& v, int ncomp, int target) {
    static const char* types[] = {"", "SCALAR", "VEC2", "VEC3"};
    std::vector<double> mn(size_t(ncomp), 1e300), mx(size_t(ncomp), -1e300);
    for (size_t i = 0; i < v.size(); ++i) {
      mn[i % size_t(ncomp)] = std::min(mn[i % size_t(ncomp)], double(v[i]));
      mx[i % size_t(ncomp)] = std::max(mx[i % size_t(ncomp)], double(v[i]));
    }
    views.push_back({{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", v.size() * 4}, {"target", target}});
    bin.append(reinterpret_cast<const char*>(v.data()), v.size() * 4);
    accessors.push_back({{"bufferView", views.size() - 1}, {"componentType", 5126}, {"count", v.size() / size_t(ncomp)},
                         {"type", types[ncomp]}, {"min", mn}, {"max", mx}});
    return int(accessors.size()) - 1;
  };
  json meshes = json::array(), nodes = json::array();
  auto node_json = [](const NodeSpec& n) {
    return json{{"translation", {n.t.x, n.t.y, n.t.z}}, {"rotation", {n.q.x, n.q.y, n.q.z, n.q.w}}, {"scale", {n.s.x, n.s.y, n.s.z}}};
  };
  // Content chain, then its triangle child, then the camera chain.
  const int nc = int(s.content.size());
  for (int i = 0; i < nc; ++i) {
    json n = node_json(s.content[size_t(i)]);
    n["name"] = "content" + std::to_string(i);
    if (i + 1 < nc) n["children"] = {i + 1};
    nodes.push_back(n);
  }
  if (!s.particles.empty()) {
    std::vector<float> pos, rad, den;
    for (size_t i = 0; i < s.particles.size(); ++i) {
      pos.insert(pos.end(), {float(s.particles[i].x), float(s.particles[i].y), float(s.particles[i].z)});
      rad.push_back(float(s.radii[i]));
      den.push_back(float(s.density));
    }
    const json attrs = {{"POSITION", add_floats(pos, 3, 34962)}, {"_SBV_RADIUS", add_floats(rad, 1, 34962)},
                        {"_SBV_DENSITY", add_floats(den, 1, 34962)}};
    meshes.push_back({{"name", "particles"},
                      {"primitives", {{{"attributes", attrs}, {"mode", 0}, {"extensions", {{"SBV_particles", {{"kind", "smoke"}, {"g", 0.0}}}}}}}}});
    nodes[size_t(nc - 1)]["mesh"] = int(meshes.size()) - 1;
    doc["extensionsUsed"] = {"SBV_particles"};
  }
  if (!s.triangles.empty()) {
    std::vector<float> pos;
    for (const vec3& v : s.triangles) pos.insert(pos.end(), {float(v.x), float(v.y), float(v.z)});
    meshes.push_back({{"name", "triangles"}, {"primitives", {{{"attributes", {{"POSITION", add_floats(pos, 3, 34962)}}}}}}});
    nodes.push_back({{"name", "triangles"}, {"mesh", int(meshes.size()) - 1}});
    nodes[size_t(nc - 1)]["children"] = {int(nodes.size()) - 1};
  }
  const int cam0 = int(nodes.size());
  for (size_t i = 0; i < s.camera.size(); ++i) {
    json n = node_json(s.camera[i]);
    n["name"] = "camera" + std::to_string(i);
    if (i + 1 < s.camera.size()) n["children"] = {cam0 + int(i) + 1};
    else n["camera"] = 0;
    nodes.push_back(n);
  }
  json persp = {{"yfov", s.yfov}, {"aspectRatio", 1.0}, {"znear", s.znear}};
  if (s.zfar > 0.0) persp["zfar"] = s.zfar;
  doc["cameras"] = {{{"name", "stress"}, {"type", "perspective"}, {"perspective", persp}}};
  doc["nodes"] = nodes;
  doc["scenes"] = {{{"nodes", {0, cam0}}}};
  if (!meshes.empty()) doc["meshes"] = meshes;
  if (!accessors.empty()) {
    doc["accessors"] = accessors;
    doc["bufferViews"] = views;
    doc["buffers"] = {{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + base64(bin)}}};
  }
  return doc.dump(1) + "\n";
}

struct Rendered {
  ChannelImage img;
  int tau, distance, A, T;
};

// The row's file, loaded and rendered by the whole pipeline.
Rendered render(const Spec& s, Fault fault) {
  const std::string text = to_gltf(s);
  const std::vector<unsigned char> bytes(text.begin(), text.end());
  const Scene scene = load_gltf_memory("<stress>.gltf", ".", bytes);
  ReferenceOptions ro;
  ro.density = density_model("constant");
  ro.blend = false;
  ro.fault = fault;
  Rendered r;
  r.img = render_reference(scene, 0, 0.0, s.side, s.side, ro, nullptr);
  r.tau = r.img.channel("tau");
  r.distance = r.img.channel("distance");
  r.A = r.img.channel("A");
  r.T = r.img.channel("transmittance");
  return r;
}

// ---- independent expected values in binary128 ------------------------------
// Written from the glTF conventions (docs/design.md, "Conventions"),
// sharing no code with
// the pipeline: the spec's numbers in, 113-bit arithmetic throughout.

using Q = __float128;
struct Q3 {
  Q x = 0, y = 0, z = 0;
};
Q3 operator+(const Q3& a, const Q3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Q3 operator-(const Q3& a, const Q3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Q3 operator*(Q s, const Q3& a) { return {s * a.x, s * a.y, s * a.z}; }
Q dot(const Q3& a, const Q3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Q3 cross(const Q3& a, const Q3& b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
Q qabs(Q a) { return a < 0 ? -a : a; }
Q qsqrt(Q a) {
  if (!(a > 0)) return 0;
  Q y = std::sqrt(double(a));
  for (int i = 0; i < 3; ++i) y = (y + a / y) / 2;  // Newton: 53 -> 106 -> 212 bits
  return y;
}
Q3 normalize(const Q3& a) { return (1 / qsqrt(dot(a, a))) * a; }
Q3 q3(const vec3& v) { return {v.x, v.y, v.z}; }
// sin and cos by their series (|x| <= 2), exact to binary128.
void qsincos(Q x, Q* s, Q* c) {
  Q term = x, sum = x;
  for (int n = 1; n < 40; ++n) {
    term *= -x * x / (Q(2 * n) * Q(2 * n + 1));
    sum += term;
  }
  *s = sum;
  term = 1;
  sum = 1;
  for (int n = 1; n < 40; ++n) {
    term *= -x * x / (Q(2 * n - 1) * Q(2 * n));
    sum += term;
  }
  *c = sum;
}
// exp(-x) - 1 for x >= 0: the series below 1/2, else exp by halving.
Q qexpm1_neg(Q x) {
  if (x <= Q(0.5)) {
    Q term = -x, sum = -x;
    for (int n = 2; n < 60; ++n) {
      term *= -x / Q(n);
      sum += term;
    }
    return sum;
  }
  int halvings = 0;
  while (x > Q(0.5)) {
    x /= 2;
    ++halvings;
  }
  Q e = qexpm1_neg(x) + 1;
  for (int i = 0; i < halvings; ++i) e *= e;
  return e - 1;
}

// Affine maps: l[row][column], t.
struct QAff {
  Q l[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  Q3 t;
  Q3 apply_linear(const Q3& p) const {
    return {l[0][0] * p.x + l[0][1] * p.y + l[0][2] * p.z, l[1][0] * p.x + l[1][1] * p.y + l[1][2] * p.z,
            l[2][0] * p.x + l[2][1] * p.y + l[2][2] * p.z};
  }
  Q3 apply(const Q3& p) const { return apply_linear(p) + t; }
};
// glTF's T R S, R the rotation of the unit quaternion q / |q|.
QAff node_affine(const NodeSpec& n) {
  const Q x = n.q.x, y = n.q.y, z = n.q.z, w = n.q.w;
  const Q k = 2 / (x * x + y * y + z * z + w * w);
  const Q R[3][3] = {{1 - k * (y * y + z * z), k * (x * y - w * z), k * (x * z + w * y)},
                     {k * (x * y + w * z), 1 - k * (x * x + z * z), k * (y * z - w * x)},
                     {k * (x * z - w * y), k * (y * z + w * x), 1 - k * (x * x + y * y)}};
  const Q s[3] = {n.s.x, n.s.y, n.s.z};
  QAff a;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.l[r][c] = R[r][c] * s[c];
  a.t = q3(n.t);
  return a;
}
QAff chain_affine(const std::vector<NodeSpec>& chain) {
  QAff w;
  for (const NodeSpec& n : chain) {
    const QAff m = node_affine(n);
    QAff c;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) c.l[r][k] = w.l[r][0] * m.l[0][k] + w.l[r][1] * m.l[1][k] + w.l[r][2] * m.l[2][k];
    c.t = w.apply(m.t);
    w = c;
  }
  return w;
}

// The scene in camera space (the camera's frame orthonormalised, its scale
// dropped, as glTF cameras are rigid) and its pixel rays.
struct Expected {
  Spec spec;
  Q3 cx, cy, cz, eye;  // camera frame in world space
  std::vector<Q3> particles;
  std::vector<Q> radii;
  Q density = 0;
  std::vector<Q3> tris;
  Q tan_half;
  explicit Expected(const Spec& s) : spec(s) {
    const QAff cam = chain_affine(s.camera);
    Q3 X{cam.l[0][0], cam.l[1][0], cam.l[2][0]}, Y{cam.l[0][1], cam.l[1][1], cam.l[2][1]}, Z{cam.l[0][2], cam.l[1][2], cam.l[2][2]};
    cz = normalize(Z);
    cy = normalize(Y - dot(Y, cz) * cz);
    cx = normalize(X - dot(X, cz) * cz - dot(X, cy) * cy);
    eye = cam.t;
    const QAff obj = chain_affine(s.content);
    const Q radius_scale = std::cbrt(double(qabs(  // uniform scales in the rows: exact to double
        obj.l[0][0] * (obj.l[1][1] * obj.l[2][2] - obj.l[1][2] * obj.l[2][1]) -
        obj.l[0][1] * (obj.l[1][0] * obj.l[2][2] - obj.l[1][2] * obj.l[2][0]) +
        obj.l[0][2] * (obj.l[1][0] * obj.l[2][1] - obj.l[1][1] * obj.l[2][0]))));
    // The file holds positions, radii and densities as float.
    for (size_t i = 0; i < s.particles.size(); ++i) {
      particles.push_back(to_camera(obj.apply(q3(f32(s.particles[i])))));
      radii.push_back(Q(f32(s.radii[i])) * radius_scale);
    }
    // Density is per unit length of the particle's own space (docs/scenes.md,
    // "Particle schema"): a scale of k makes the sphere k times larger and
    // k times thinner, its optical depth unchanged.
    density = Q(f32(s.density)) / radius_scale;
    for (const vec3& v : s.triangles) tris.push_back(to_camera(obj.apply(q3(f32(v)))));
    Q sn, cs;
    qsincos(Q(s.yfov) / 2, &sn, &cs);
    tan_half = sn / cs;
  }
  Q3 to_camera(const Q3& p) const {
    const Q3 d = p - eye;
    return {dot(cx, d), dot(cy, d), dot(cz, d)};
  }
  Q3 ray(int x, int y) const {
    const Q w = spec.side, h = spec.side;
    return normalize(Q3{(2 * (Q(x) + Q(0.5)) / w - 1) * tan_half * (w / h), (1 - 2 * (Q(y) + Q(0.5)) / h) * tan_half, -1});
  }
  // Nearest triangle hit in (tnear, tfar]; *margin: the smallest barycentric
  // of every triangle whose plane the ray crosses in range (how near an edge
  // decision is).
  Q surface(const Q3& v, Q tnear, Q tfar, Q* margin) const {
    Q best = -1;
    *margin = 1;
    for (size_t k = 0; k + 2 < tris.size(); k += 3) {
      const Q3 e1 = tris[k + 1] - tris[k], e2 = tris[k + 2] - tris[k];
      const Q3 p = cross(v, e2);
      const Q det = dot(e1, p);
      if (det == 0) continue;
      const Q3 sv = Q3{} - tris[k], qv = cross(sv, e1);
      const Q b1 = dot(sv, p) / det, b2 = dot(v, qv) / det, t = dot(e2, qv) / det;
      if (!(t > tnear && t <= tfar)) continue;
      const Q b0 = 1 - b1 - b2;
      const Q m = std::min({qabs(b0), qabs(b1), qabs(b2)});
      *margin = std::min(*margin, m);
      if (b0 >= 0 && b1 >= 0 && b2 >= 0 && (best < 0 || t < best)) best = t;
    }
    return best;  // -1: none
  }
  // Constant-density optical depth over [tnear, tend]; *tangency: the
  // smallest 1 - d/r of the spheres the ray passes.
  Q tau(const Q3& v, Q tnear, Q tend, Q* tangency) const {
    Q sum = 0;
    *tangency = 1;
    for (size_t i = 0; i < particles.size(); ++i) {
      const Q3& P = particles[i];
      const Q tc = dot(P, v);
      const Q3 l = P - tc * v;
      const Q d = qsqrt(dot(l, l)), r = radii[i];
      *tangency = std::min(*tangency, qabs(1 - d / r));
      if (d >= r) continue;
      const Q w = qsqrt((r - d) * (r + d));
      const Q a = std::max(tc - w, tnear), b = std::min(tc + w, tend);
      if (b > a) sum += density * (b - a);
    }
    return sum;
  }
};

Q ray_tnear(const Spec& s, const Q3& v) { return Q(s.znear) / -v.z; }
Q ray_tfar(const Spec& s, const Q3& v) { return s.zfar > 0 ? Q(s.zfar) / -v.z : Q(1e300); }

double rel(double got, Q want) { return double(qabs(Q(got) - want) / qabs(want)); }

// tau per pixel: relative error where the answer is well posed (no sphere
// within 1e-4 of tangency, no surface edge within 1e-9); a particle hit
// that should be a miss, or the reverse, counts 1.
StressResult score_tau(const Spec& s, Fault fault) {
  const Rendered r = render(s, fault);
  const Expected e(s);
  StressResult out;
  for (int y = 0; y < s.side; ++y)
    for (int x = 0; x < s.side; ++x) {
      const Q3 v = e.ray(x, y);
      const Q tn = ray_tnear(s, v), tf = ray_tfar(s, v);
      Q margin = 1, tangency = 1;
      const Q hit = e.surface(v, tn, tf, &margin);
      const Q want = e.tau(v, tn, hit > 0 ? hit : tf, &tangency);
      if (tangency < Q(1e-4) || margin < Q(1e-9)) continue;
      const double got = r.img.at(x, y, r.tau);
      out.worst = std::max(out.worst, want > 0 ? rel(got, want) : (got == 0.0 ? 0.0 : 1.0));
      ++out.samples;
    }
  if (out.samples == 0) out.worst = 1.0;
  return out;
}

// Distance per pixel: relative error; a hit that should be a miss, or the
// reverse, counts 1. Pixels within 1e-9 of an edge decision are skipped.
StressResult score_distance(const Spec& s, Fault fault) {
  const Rendered r = render(s, fault);
  const Expected e(s);
  StressResult out;
  for (int y = 0; y < s.side; ++y)
    for (int x = 0; x < s.side; ++x) {
      const Q3 v = e.ray(x, y);
      Q margin = 1;
      const Q want = e.surface(v, ray_tnear(s, v), ray_tfar(s, v), &margin);
      if (margin < Q(1e-9)) continue;
      const double got = r.img.at(x, y, r.distance);
      const bool got_hit = std::isfinite(got);
      out.worst = std::max(out.worst, want > 0 ? (got_hit ? rel(got, want) : 1.0) : (got_hit ? 1.0 : 0.0));
      ++out.samples;
    }
  if (out.samples == 0) out.worst = 1.0;
  return out;
}

// ---- the rows ------------------------------------------------------------

// Unit quaternion (w, x, y, z) of `angle` about `axis`, rounded to double.
quat rotation(double angle, vec3 axis) { return glm::angleAxis(angle, glm::normalize(axis)); }

// Particles under two rotated ancestors `o` from the origin, seen by a
// camera under a rotated chain of its own that shares their numbers; the
// particles' node scales them (and the camera's distance) by `unit`, so
// that a small scene at 1e5 is as hard as a unit one at 1e5 / unit.
Spec nested_particles(double o, double unit = 1.0) {
  Spec s;
  const NodeSpec a{o * vec3(0.61, -0.37, 0.83), rotation(0.7, vec3(1, 2, 3)), vec3(1.0)};
  const NodeSpec b{o * vec3(-0.29, 0.74, 0.45), rotation(-1.3, vec3(-2, 1, 0.5)), vec3(1.0)};
  s.content = {a, b, NodeSpec{unit * vec3(0.3, 0.2, -0.4), rotation(0.4, vec3(0, 1, 1)), vec3(1.5 * unit)}};
  s.camera = {a, b, NodeSpec{unit * vec3(0.2, -0.1, 6.0), rotation(0.05, vec3(1, -1, 0)), vec3(1.0)}};
  s.znear = 0.1 * unit;
  s.particles = {f32(vec3(0.0, 0.0, 0.0)), f32(vec3(0.7, -0.4, 0.3)), f32(vec3(-0.6, 0.5, -0.2)), f32(vec3(0.1, 0.8, 0.6))};
  s.radii = {0.9, 0.55, 0.7, 0.45};
  s.density = 0.8;
  return s;
}

// The eye 0.5 from the centre of a particle of radius 3, 1e12 out.
Spec eye_inside() {
  Spec s = nested_particles(1e12);
  s.content.back().s = vec3(1.0);
  s.camera.back().t = vec3(0.3, 0.2, -0.4) + vec3(0.2, -0.3, 0.3);
  s.particles = {f32(vec3(0.0))};
  s.radii = {3.0};
  s.yfov = 1.2;
  return s;
}

// A triangle reaching `half` each way, tilted, `o` out, the eye 1 above its
// plane, pitched down.
Spec far_triangle(double o, double half) {
  Spec s;
  const NodeSpec a{o * vec3(0.61, -0.37, 0.83), rotation(0.3, vec3(1, 0.2, -0.5)), vec3(1.0)};
  s.content = {a};
  s.triangles = {f32(vec3(-half, 0.0, -half)), f32(vec3(half, 0.0, -0.5 * half)), f32(vec3(0.2 * half, 0.0, half))};
  s.camera = {a, NodeSpec{vec3(0.25, 1.0, -0.3), rotation(-0.5, vec3(1, 0, 0)), vec3(1.0)}};
  s.yfov = 1.0;
  return s;
}

// yfov 1e-5 at 64 x 64: the edge of a triangle 120 across at distance 100
// crosses the view (5e-4 high) slanted by 3 pixels, so that it passes
// pixel centres at every sub-pixel offset: float barycentrics there are
// off by ~6e-8 x 100 = 0.4 pixels.
Spec narrow_edge() {
  Spec s;
  s.side = 64;
  s.yfov = 1e-5;
  const double h = 100.0 * std::tan(0.5e-5);  // the view's half-height at distance 100
  const double k = 3.0 / 64.0;                // x per y: 3 pixels over the view's height
  s.triangles = {f32(vec3(0.1 * h - 60.0 * k, -60.0, -100.0)), f32(vec3(0.1 * h + 60.0 * k, 60.0, -100.0)), f32(vec3(-100.0, 60.0, -100.0))};
  // Camera and triangle under one rotated node: the same view, with every
  // world coordinate of the test of order 100.
  const NodeSpec turn{vec3(0.0), rotation(0.7, vec3(1, 2, 3)), vec3(1.0)};
  s.content = {turn};
  s.camera = {turn};
  return s;
}

// The centre pixel's ray (exactly -z at an odd size) passing 1 - gap of the
// radius from the centre of a sphere 10 away, gap 1e-4 down to 1e-12: the
// node translation (a double) carries the offset.
Spec grazing_spec(double gap) {
  Spec s;
  s.content = {NodeSpec{vec3(0.0, 1.0 - gap, -10.0), quat(1, 0, 0, 0), vec3(1.0)}};
  s.particles = {vec3(0.0)};
  s.radii = {1.0};
  s.yfov = 0.01;
  return s;
}
// The expected optical depth of the centre pixel (its ray exactly -z at an
// odd size).
Q centre_tau(const Spec& s) {
  const Expected e(s);
  const int c = s.side / 2;
  Q tangency = 1;
  const Q3 v = e.ray(c, c);
  return e.tau(v, ray_tnear(s, v), ray_tfar(s, v), &tangency);
}

StressResult grazing(Fault fault) {
  StressResult out;
  for (double gap : {1e-4, 1e-6, 1e-8, 1e-10, 1e-12}) {
    const Spec s = grazing_spec(gap);
    const Rendered r = render(s, fault);
    const int c = s.side / 2;
    out.worst = std::max(out.worst, rel(r.img.at(c, c, r.tau), centre_tau(s)));
    ++out.samples;
  }
  return out;
}

// r = 1e-6 at distance 10, filling a view of yfov 2.4e-7.
Spec tiny_radius() {
  Spec s;
  s.content = {NodeSpec{vec3(0.0, 0.0, -10.0), quat(1, 0, 0, 0), vec3(1.0)}};
  s.particles = {vec3(0.0)};
  s.radii = {f32(1e-6)};
  s.density = f32(1e5);
  s.yfov = 2.4e-7;
  return s;
}

// zfar 3: a quad at depth 8 must not show, and a particle across the far
// plane is cut there.
Spec far_plane() {
  Spec s;
  s.content = {NodeSpec{vec3(0.0, 0.0, -3.0), quat(1, 0, 0, 0), vec3(1.0)}};
  s.particles = {vec3(0.0)};
  s.radii = {1.0};
  s.triangles = {vec3(-9, -9, -5), vec3(9, -9, -5), vec3(0, 9, -5)};
  s.yfov = 0.6;
  s.zfar = 3.0;
  return s;
}

// One particle on the axis, tau l from 1e-16 to 1e4: A = -expm1(-tau l)
// and T = exp(-tau l) at the centre pixel against binary128, relative (T
// only where the true value is a normal float).
Spec tau_spec(double tau) {
  Spec s;
  s.content = {NodeSpec{vec3(0.0, 0.0, -5.0), quat(1, 0, 0, 0), vec3(1.0)}};
  s.particles = {vec3(0.0)};
  s.radii = {1.0};
  s.density = f32(tau);
  return s;
}
StressResult tau_range(Fault fault) {
  StressResult out;
  for (double tau : {1e-16, 1e-12, 1e-8, 1e-4, 1.0, 10.0, 40.0, 1e4}) {
    const Spec s = tau_spec(tau);
    const Rendered r = render(s, fault);
    const int c = s.side / 2;
    const Q depth = centre_tau(s);
    const Q A = -qexpm1_neg(depth), T = 1 - A;
    out.worst = std::max(out.worst, rel(r.img.at(c, c, r.A), A));
    if (T > Q(1.17549435e-38)) out.worst = std::max(out.worst, rel(r.img.at(c, c, r.T), T));
    out.samples += 2;
  }
  return out;
}

// Float channels round to 2^-24 = 5.96e-8 relative; the reference computes
// in double (1e-12 at worst on these rows), so a row within 6e-8 is exact
// to the channel's rounding.
constexpr double kChannel = 6e-8;

}  // namespace

const StressCase kStressCases[] = {
    {"nested 1e5, small", "tau vs binary128: a scene 1e-5 across under rotated nested nodes, 1e5 out", kChannel,
     Fault::world_then_camera, [](Fault f) { return score_tau(nested_particles(1e5, 1e-5), f); },
     [] { return to_gltf(nested_particles(1e5, 1e-5)); }},
    {"nested particles 1e9", "tau vs binary128: rotated nested nodes and camera 1e9 out", kChannel, Fault::world_then_camera,
     [](Fault f) { return score_tau(nested_particles(1e9), f); }, [] { return to_gltf(nested_particles(1e9)); }},
    {"nested particles 1e12", "tau vs binary128, 1e12 out", kChannel, Fault::world_then_camera,
     [](Fault f) { return score_tau(nested_particles(1e12), f); }, [] { return to_gltf(nested_particles(1e12)); }},
    {"nested particles 1e15", "tau vs binary128, 1e15 out", kChannel, Fault::world_then_camera,
     [](Fault f) { return score_tau(nested_particles(1e15), f); }, [] { return to_gltf(nested_particles(1e15)); }},
    {"eye inside at 1e12", "tau vs binary128, eye 0.5 from the centre of r = 3, nested, 1e12 out", kChannel,
     Fault::world_then_camera, [](Fault f) { return score_tau(eye_inside(), f); }, [] { return to_gltf(eye_inside()); }},
    {"far triangle 1e9", "distance vs binary128: tilted triangle +-1e9 wide, 1e9 out, eye 1 above", kChannel,
     Fault::float_triangles, [](Fault f) { return score_distance(far_triangle(1e9, 1e9), f); }, [] { return to_gltf(far_triangle(1e9, 1e9)); }},
    {"far triangle 1e12", "distance vs binary128: tilted triangle +-1e12 wide, 1e12 out, eye 1 above", kChannel,
     Fault::float_triangles, [](Fault f) { return score_distance(far_triangle(1e12, 1e12), f); },
     [] { return to_gltf(far_triangle(1e12, 1e12)); }},
    {"narrow-field edge", "distance and hit vs binary128: yfov 1e-5, 64x64, an edge between pixel centres", kChannel,
     Fault::float_triangles, [](Fault f) { return score_distance(narrow_edge(), f); }, [] { return to_gltf(narrow_edge()); }},
    {"grazing 1e-4..1e-12", "tau vs binary128, centre ray 1 - gap of r from the centre, gap to 1e-12", kChannel,
     Fault::naive_discriminant, grazing, [] { return to_gltf(grazing_spec(1e-12)); }},
    {"radius 1e-6", "tau vs binary128, r = 1e-6 at distance 10", kChannel, Fault::naive_discriminant,
     [](Fault f) { return score_tau(tiny_radius(), f); }, [] { return to_gltf(tiny_radius()); }},
    {"far plane", "tau and distance vs binary128: zfar 3, a surface at 5, a particle across the plane", kChannel,
     Fault::ignore_zfar,
     [](Fault f) {
       const StressResult a = score_tau(far_plane(), f), b = score_distance(far_plane(), f);
       return StressResult{std::max(a.worst, b.worst), a.samples + b.samples};
     },
     [] { return to_gltf(far_plane()); }},
    {"tau 1e-16..1e4", "A = -expm1(-tau l) and T = exp(-tau l) vs binary128", kChannel, Fault::alpha_one_minus_t, tau_range, [] { return to_gltf(tau_spec(1e-16)); }},
};
const size_t kStressCaseCount = sizeof(kStressCases) / sizeof(kStressCases[0]);

}  // namespace sbv
