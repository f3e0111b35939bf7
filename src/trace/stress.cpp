#include "trace/stress.h"

#include "scene/animation.h"
#include "trace/reference.h"

#include <algorithm>
#include <cfloat>

namespace sbv {

namespace {

using ld = long double;

// Float32 channels round to 2^-24 relative; the reference computes in
// double, so its channels may be off by a few float ulps at most.
constexpr double kChannel = 1e-6;

// A scene with one node holding `p` (object space) under a translation,
// and a camera node with its own translation and rotation; optionally a
// ground quad (y = 0 in object space, +-half) under the same node.
struct StressScene {
  vec3 offset{0.0};             // the particle (and ground) node's translation
  vec3 p{0.0};
  double r = 1.0, tau = 1.0;
  bool particle = true;
  bool ground = false;
  double ground_half = 50.0;
  vec3 eye{0.0, 0.0, 5.0};      // camera node's translation
  quat rot{1.0, 0.0, 0.0, 0.0};
  double yfov = 0.5, znear = 0.1, zfar = inf;
};

Scene build(const StressScene& s) {
  Scene sc;
  sc.path = "<stress>";
  Node n;
  n.name = "content";
  n.translation = s.offset;
  sc.nodes.push_back(n);
  Node c;
  c.name = "camera";
  c.translation = s.eye;
  c.rotation = s.rot;
  c.camera = 0;
  sc.nodes.push_back(c);
  sc.roots = {0, 1};
  Camera cam;
  cam.name = "stress";
  cam.yfov = s.yfov;
  cam.aspect = 1.0;
  cam.znear = s.znear;
  cam.zfar = s.zfar;
  cam.node = 1;
  sc.cameras.push_back(cam);
  if (s.particle) {
    ParticleSystem ps;
    ps.name = "p";
    ps.node = 0;
    ps.positions = {s.p};
    ps.radius = {s.r};
    ps.density = {s.tau};
    ps.albedo = {0.5};
    sc.particles.push_back(ps);
  }
  if (s.ground) {
    Mesh m;
    m.name = "ground";
    const float h = float(s.ground_half);
    m.positions = {vec3f(-h, 0, -h), vec3f(h, 0, -h), vec3f(h, 0, h), vec3f(-h, 0, h)};
    m.indices = {0, 2, 1, 0, 3, 2};
    sc.meshes.push_back(m);
    sc.instances.push_back({0, 0});
  }
  return sc;
}

constexpr int kSide = 17;

ChannelImage render(const Scene& sc, DensityModel model = density_model("constant")) {
  ReferenceOptions ro;
  ro.density = model;
  ro.blend = false;
  return render_reference(sc, 0, 0.0, kSide, kSide, ro, nullptr);
}

// The exact constant-density depth of the pixel ray through (x, y), in long
// double from the scene's own numbers (camera rotation: identity), clipped
// to the near plane and to `surface`.
ld exact_tau(const StressScene& s, const View& view, int x, int y, ld* tangency) {
  const vec3 vd = camera_ray_direction(view, x + 0.5, y + 0.5);
  const ld v[3] = {vd.x, vd.y, vd.z};
  const ld P[3] = {(ld(s.offset.x) + ld(s.p.x)) - ld(s.eye.x), (ld(s.offset.y) + ld(s.p.y)) - ld(s.eye.y),
                   (ld(s.offset.z) + ld(s.p.z)) - ld(s.eye.z)};
  const ld tc = P[0] * v[0] + P[1] * v[1] + P[2] * v[2];
  ld d2 = 0;
  for (int k = 0; k < 3; ++k) d2 += (P[k] - tc * v[k]) * (P[k] - tc * v[k]);
  const ld d = std::sqrt(d2), r = s.r;
  *tangency = std::fabs(1 - d / r);
  if (d >= r) return 0;
  const ld w = std::sqrt((r - d) * (r + d));
  const ld a = std::max(tc - w, ld(s.znear) / -v[2]), b = tc + w;
  return b > a ? ld(s.tau) * (b - a) : 0;
}

// Worst relative tau error of the reference over the pixels whose ray is
// not within 1e-4 of tangency (there the answer hangs on the last bit of
// the ray direction); a ray the reference misses counts as error 1.
StressResult particle_case(const StressScene& s) {
  const Scene sc = build(s);
  const ChannelImage img = render(sc);
  const View view = make_view(sc, 0, 0.0, kSide, kSide);
  StressResult out;
  for (int y = 0; y < kSide; ++y)
    for (int x = 0; x < kSide; ++x) {
      ld tangency = 0;
      const ld want = exact_tau(s, view, x, y, &tangency);
      if (!(want > 0) || tangency < 1e-4L) continue;
      const double got = img.at(x, y, img.channel("tau"));
      out.worst = std::max(out.worst, double(std::fabs(ld(got) - want) / want));
      ++out.samples;
    }
  if (out.samples == 0) out.worst = 1.0;
  return out;
}

StressResult far_particle(double o) {
  StressScene s;
  s.offset = vec3(o, o, -o);
  s.eye = s.offset + vec3(0.0, 0.0, 5.0);
  return particle_case(s);
}

// A ground plane under a node at (o, o, -o), the eye 0.3 above it, pitched
// down: distance against 0.3 / -dir.y in long double.
StressResult far_ground(double o) {
  StressScene s;
  s.particle = false;
  s.ground = true;
  s.offset = vec3(o, o, -o);
  s.eye = s.offset + vec3(0.0, 0.3, 0.0);
  s.rot = glm::angleAxis(-0.3, vec3(1, 0, 0));
  const Scene sc = build(s);
  const ChannelImage img = render(sc);
  const View view = make_view(sc, 0, 0.0, kSide, kSide);
  StressResult out;
  for (int y = 0; y < kSide; ++y)
    for (int x = 0; x < kSide; ++x) {
      const vec3 d = mat3(view.world_from_camera) * camera_ray_direction(view, x + 0.5, y + 0.5);
      if (d.y > -1e-2) continue;
      const ld want = 0.3L / -ld(d.y);
      if (want > 40) continue;  // beyond the quad
      const double got = img.at(x, y, img.channel("distance"));
      out.worst = std::max(out.worst, std::isfinite(got) ? double(std::fabs(ld(got) - want) / want) : 1.0);
      ++out.samples;
    }
  if (out.samples == 0) out.worst = 1.0;
  return out;
}

StressResult tiny_radius() {
  StressScene s;
  s.r = 1e-6;
  s.tau = 1e5;
  s.p = vec3(0.0, 0.0, -5.0);  // 10 from the eye
  s.yfov = 2.4e-7;             // the sphere fills the view
  return particle_case(s);
}

StressResult huge_radius() {
  StressScene s;
  s.r = 1e6;
  s.tau = 1e-6;
  s.p = vec3(0.0, 0.0, -2e6);
  return particle_case(s);
}

StressResult eye_inside() {
  StressScene s;
  s.r = 3.0;
  s.p = vec3(0.2, -0.1, 4.5);  // 0.5 from the eye at z = 5
  s.yfov = 1.2;
  return particle_case(s);
}

StressResult near_tiny() {
  StressScene s;
  s.znear = 1e-6;
  s.r = 1e-6;
  s.p = vec3(0.0, 0.0, 5.0 - 1.5e-6);  // crosses the near plane
  s.yfov = 1.2;
  return particle_case(s);
}

StressResult far_plane_huge() {
  StressScene s;
  s.zfar = 1e30;
  s.r = 1e11;
  s.tau = 1e-11;
  s.p = vec3(0.0, 0.0, -1e12);
  return particle_case(s);
}

// Grazing rays straight through ray_sphere_chord: 1 - d/r from 1e-4 to
// 1e-12 on a sphere 10 radii away; half-chord w against long double. The
// bound is the problem's own conditioning, 8 eps |P| r / w^2.
StressResult grazing() {
  StressResult out;
  double worst_ratio = 0;
  for (double gap : {1e-4, 1e-6, 1e-8, 1e-10, 1e-12}) {
    const double r = 1.0, dist = 10.0;
    const vec3 P(0.0, r * (1.0 - gap), -dist);
    const vec3 v(0.0, 0.0, -1.0);
    const SphereChord ch = ray_sphere_chord(P, r, v);
    if (!ch.hit) {
      out.worst = 1;
      continue;
    }
    const ld d = ld(P.y), w = std::sqrt((ld(r) - d) * (ld(r) + d));
    const double err = double(std::fabs(ld(ch.w) - w) / w);
    const double cond = 8 * DBL_EPSILON * dist * r / double(w * w);
    worst_ratio = std::max(worst_ratio, err / std::max(cond, DBL_EPSILON));
    ++out.samples;
  }
  out.worst = std::max(out.worst, worst_ratio);  // in units of the bound
  return out;
}

// One particle on the axis, constant density, tau l from 1e-16 to 1e4:
// A = -expm1(-tau l) and T = exp(-tau l) against long double, relative
// (T only where the true value is a normal float).
StressResult tau_range() {
  StressResult out;
  for (double tau : {1e-16, 1e-12, 1e-8, 1e-4, 1.0, 10.0, 40.0, 1e4}) {
    StressScene s;
    s.tau = tau;
    const Scene sc = build(s);
    const ChannelImage img = render(sc);
    const int c = kSide / 2;
    const ld depth = ld(tau) * 2;
    const ld A = -std::expm1(-depth), T = std::exp(-depth);
    const double gotA = img.at(c, c, img.channel("A")), gotT = img.at(c, c, img.channel("transmittance"));
    out.worst = std::max(out.worst, double(std::fabs(ld(gotA) - A) / A));
    if (T > FLT_MIN) out.worst = std::max(out.worst, double(std::fabs(ld(gotT) - T) / T));
    else out.worst = std::max(out.worst, gotT == 0.0 ? 0.0 : 1.0);
    out.samples += 2;
  }
  return out;
}

}  // namespace

const StressCase kStressCases[] = {
    {"particle at 1e5", "tau vs long double, scene and eye 1e5 from the origin", kChannel, [] { return far_particle(1e5); }},
    {"particle at 1e7", "tau vs long double, 1e7 from the origin", kChannel, [] { return far_particle(1e7); }},
    {"particle at 1e9", "tau vs long double, 1e9 from the origin", kChannel, [] { return far_particle(1e9); }},
    {"ground at 1e5", "distance vs h / cos, eye 0.3 above a plane 1e5 out", kChannel, [] { return far_ground(1e5); }},
    {"ground at 1e7", "distance vs h / cos, 1e7 out", kChannel, [] { return far_ground(1e7); }},
    {"ground at 1e9", "distance vs h / cos, 1e9 out", kChannel, [] { return far_ground(1e9); }},
    {"radius 1e-6", "tau vs long double, r = 1e-6 at distance 10", kChannel, tiny_radius},
    {"radius 1e6", "tau vs long double, r = 1e6 at distance 2e6", kChannel, huge_radius},
    {"grazing 1e-4..1e-12", "half chord vs long double, in units of 8 eps |P| r / w^2", 1.0, grazing},
    {"eye inside", "tau vs long double, eye 0.5 from the centre of r = 3", kChannel, eye_inside},
    {"near 1e-6", "tau vs long double, znear 1e-6, r = 1e-6 across it", kChannel, near_tiny},
    {"far 1e30", "tau vs long double, zfar 1e30, r = 1e11 at 1e12", kChannel, far_plane_huge},
    {"tau 1e-16..1e4", "A = -expm1(-tau l) and T = exp(-tau l) vs long double", kChannel, tau_range},
};
const size_t kStressCaseCount = sizeof(kStressCases) / sizeof(kStressCases[0]);

}  // namespace sbv
