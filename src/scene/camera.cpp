#include <sbv/scene/camera.h>

#include <sbv/scene/animation.h>
#include <sbv/util/error.h>

#include <algorithm>
#include <cstdlib>

namespace sbv {

View make_view(const Scene& scene, int camera, double t, int width, int height) {
  if (camera < 0 || camera >= int(scene.cameras.size()))
    throw Error({scene.path, "/cameras"}, "camera index " + std::to_string(camera) + " does not exist (" +
                                              std::to_string(scene.cameras.size()) + " cameras)");
  const Camera& cam = scene.cameras[camera];
  if (cam.type != CameraType::perspective)
    throw Error({scene.path, "/cameras/" + std::to_string(camera)},
                "camera '" + cam.name + "' is orthographic; sbv renders perspective cameras only");
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
    throw Error({"", "size"}, "image size must be between 1x1 and 16384x16384, got " +
                                    std::to_string(width) + "x" + std::to_string(height));
  View v;
  v.width = width;
  v.height = height;
  dvec3 eye(vec3(cam.world_from_default[3]));
  mat4 m = cam.world_from_default;
  if (cam.node >= 0) {
    const Pose pose = scene_pose(scene, t);
    m = pose.world[size_t(cam.node)];
    eye = pose.world_dd[size_t(cam.node)].t;
  }
  // Cameras are rigid: drop any scale (or shear) the node hierarchy
  // applies, and make the axes orthonormal in double (Gram-Schmidt from the
  // view direction), so that the rigid inverse below is the inverse to
  // rounding. A quaternion written with 7 digits is otherwise off by ~1e-7,
  // and camera-space particles would disagree with world-space rays.
  {
    vec3 z(m[2]), y(m[1]), x(m[0]);
    z = glm::normalize(z);
    y = glm::normalize(y - glm::dot(y, z) * z);
    x = glm::normalize(x - glm::dot(x, z) * z - glm::dot(x, y) * y);
    auto finite = [](const vec3& a) { return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z); };
    if (finite(x) && finite(y) && finite(z)) {
      m[0] = vec4(x, 0.0);
      m[1] = vec4(y, 0.0);
      m[2] = vec4(z, 0.0);
    } else {
      throw Error({scene.path, cam.node >= 0 ? "/nodes/" + std::to_string(cam.node) : "/cameras/" + std::to_string(camera)},
                  "the camera's node transform is singular at t = " + std::to_string(t) + " (a scale of 0)");
    }
  }
  v.world_from_camera = m;
  v.eye = eye;
  // Rigid inverse: R^T and -R^T t, exact for large translations.
  const mat3 rt = glm::transpose(mat3(m));
  v.camera_from_world = mat4(rt);
  v.camera_from_world[3] = vec4(-(rt * vec3(m[3])), 1.0);
  v.yfov = cam.yfov;
  v.tan_half_y = std::tan(0.5 * cam.yfov);
  v.tan_half_x = v.tan_half_y * double(width) / double(height);
  v.znear = cam.znear;
  v.zfar = cam.zfar;
  return v;
}

int find_camera(const Scene& scene, const std::string& spec) {
  if (scene.cameras.empty()) throw Error({scene.path, "/cameras"}, "the scene has no camera");
  if (spec.empty()) return 0;
  for (size_t i = 0; i < scene.cameras.size(); ++i)
    if (scene.cameras[i].name == spec) return int(i);
  char* end = nullptr;
  const long idx = std::strtol(spec.c_str(), &end, 10);
  if (end && *end == '\0' && end != spec.c_str()) {
    if (idx >= 0 && idx < long(scene.cameras.size())) return int(idx);
  }
  std::string names;
  for (size_t i = 0; i < scene.cameras.size(); ++i)
    names += (i ? ", " : "") + std::to_string(i) + " '" + scene.cameras[i].name + "'";
  throw Error({scene.path, "/cameras"}, "no camera '" + spec + "'; the scene has: " + names);
}

void add_default_camera(Scene& scene) {
  if (!scene.cameras.empty()) return;  // only for scenes without a camera
  Camera cam;
  cam.name = "sbv-default";
  cam.yfov = pi / 4;
  cam.aspect = 1.0;
  Bounds3 b = world_bounds(scene, 0.0);
  vec3 centre(0.0), half(1.0);
  if (!empty(b)) {
    centre = 0.5 * (b.min + b.max);
    half = 0.5 * (b.max - b.min);
  }
  double radius = glm::length(half);
  if (!(radius > 0)) radius = 1.0;
  // The bounding sphere subtends yfov/2 at this distance.
  const double dist = radius / std::sin(0.5 * cam.yfov);
  cam.znear = 1e-3 * dist;
  cam.zfar = inf;
  cam.world_from_default = glm::translate(mat4(1.0), centre + vec3(0.0, 0.0, dist));
  cam.node = -1;
  scene.cameras.push_back(cam);
  scene.default_camera = true;
}

void default_image_size(const Camera& cam, int height, int* w, int* h) {
  const double aspect = cam.aspect > 0 ? cam.aspect : 1.0;
  *h = height;
  *w = std::max(1, int(std::lround(height * aspect)));
}

}  // namespace sbv

namespace sbv {

std::vector<ViewParticle> view_particles(const Scene& scene, const Pose& pose, const View& view, ParticleCull* cull,
                                         Placement placement) {
  std::vector<ViewParticle> out;
  view_particles(scene, pose, view, cull, out, placement);
  return out;
}

void view_particles(const Scene& scene, const Pose& pose, const View& view, ParticleCull* cull, std::vector<ViewParticle>& out,
                    Placement placement) {
  const std::vector<mat4>& world = pose.world;
  out.clear();
  out.reserve(particle_count(scene));
  ParticleCull c;
  // Side planes of the frustum through the eye, outward unit normals.
  const vec3 planes[4] = {glm::normalize(vec3(1.0, 0.0, view.tan_half_x)), glm::normalize(vec3(-1.0, 0.0, view.tan_half_x)),
                          glm::normalize(vec3(0.0, 1.0, view.tan_half_y)), glm::normalize(vec3(0.0, -1.0, view.tan_half_y))};
  for (size_t s = 0; s < scene.particles.size(); ++s) {
    const ParticleSystem& ps = scene.particles[s];
    const DAffine& world_dd = pose.world_dd[size_t(ps.node)];
    const mat4 world_then_camera = view.camera_from_world * world[ps.node];
    const bool eye_relative = placement == Placement::eye_relative;
    const double rs = radius_scale(world[ps.node]);
    // A singular transform (scale 0) flattens the spheres: radius 0 and an
    // infinite density per unit length. Such a particle has no volume for a
    // ray to cross; neither side draws it, and `info` reports the node.
    if (!(rs > 0.0) || !std::isfinite(rs)) {
      c.degenerate += ps.positions.size();
      continue;
    }
    const std::vector<double>& weights = pose.weights[size_t(ps.node)];
    for (size_t i = 0; i < ps.positions.size(); ++i) {
      const MorphedParticle mp = morphed_particle(ps, weights, i);
      ViewParticle vp;
      vp.p = eye_relative ? camera_point(view, world_dd, mp.position) : transform_point(world_then_camera, mp.position);
      vp.r = mp.radius * rs;
      if (!(vp.r > 0.0)) { ++c.degenerate; continue; }
      if (-vp.p.z + vp.r <= view.znear) { ++c.near; continue; }
      bool outside = false;
      for (const vec3& n : planes) outside |= glm::dot(n, vp.p) >= vp.r;
      if (outside) { ++c.frustum; continue; }
      vp.tau = mp.density / rs;  // density per unit length scales inversely
      vp.albedo = mp.albedo;
      vp.g = ps.g;
      vp.kelvin = mp.temperature;
      vp.kind = ps.kind;
      vp.distance = glm::length(vp.p);
      vp.system = int(s);
      if (ps.detail.texture >= 0) {
        vp.detail = &ps.detail;
        vp.detail_at = ps.detail_at[i];
      }
      vp.index = int(i);
      out.push_back(vp);
    }
  }
  if (cull) *cull = c;
}

PixelRect sphere_raster_bounds(const View& v, const vec3& p, double r) {
  const double depth = -p.z;
  if (depth - r <= 1e-9 * (depth + r)) return {0, 0, v.width, v.height, false};
  // In the (x, depth) plane the sphere is a disc; the tangent lines from the
  // eye bound x / depth. Same for y. A tangent's slope s solves
  // (q - s depth)^2 = r^2 (1 + s^2): A s^2 - 2 B s + C = 0 with A = depth^2 -
  // r^2 > 0 (the eye is outside, in front), B = q depth, C = q^2 - r^2:
  // s = (B +- D) / A, D = r sqrt(A + q^2). The root with D added to |B|
  // first, the other as C / (B +- D) (the roots' product is C / A), so
  // neither cancels; no trigonometry.
  const double A = (depth - r) * (depth + r);
  auto range = [&](double q, double* lo, double* hi) {
    const double B = q * depth, D = r * std::sqrt(A + q * q), C = (q - r) * (q + r);
    const double big = B >= 0.0 ? B + D : B - D;  // |B| + D
    if (big == 0.0) {  // q = 0 and r = 0: a point on the axis
      *lo = *hi = 0.0;
      return;
    }
    const double s1 = big / A, s2 = C / big;
    *lo = std::min(s1, s2);
    *hi = std::max(s1, s2);
  };
  double xl, xh, yl, yh;
  range(p.x, &xl, &xh);
  range(p.y, &yl, &yh);
  // Slopes -> raster; one extra pixel on each side for rounding.
  const double fx0 = (xl / v.tan_half_x + 1.0) * 0.5 * v.width, fx1 = (xh / v.tan_half_x + 1.0) * 0.5 * v.width;
  const double fy0 = (1.0 - yh / v.tan_half_y) * 0.5 * v.height, fy1 = (1.0 - yl / v.tan_half_y) * 0.5 * v.height;
  PixelRect b;
  b.x0 = int(std::clamp(std::floor(fx0) - 1.0, 0.0, double(v.width)));
  b.x1 = int(std::clamp(std::ceil(fx1) + 1.0, 0.0, double(v.width)));
  b.y0 = int(std::clamp(std::floor(fy0) - 1.0, 0.0, double(v.height)));
  b.y1 = int(std::clamp(std::ceil(fy1) + 1.0, 0.0, double(v.height)));
  return b;
}

}  // namespace sbv
