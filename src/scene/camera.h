// A camera evaluated at a time t and an image size: the view that both the
// splatting renderer and the exact reference use. Conventions
// (docs/design.md, "Conventions"):
// glTF camera space (eye at the origin, looking down -Z, +Y up); pixel
// (i, j) has its centre at (i + 0.5, j + 0.5), row 0 on top.
#pragma once

#include <sbv/util/api.h>

#include <sbv/scene/animation.h>
#include <sbv/scene/scene.h>

#include <string>

namespace sbv {
SBV_API_BEGIN

struct View {
  int width = 0;
  int height = 0;
  mat4 world_from_camera{1.0};  // rigid (scale removed)
  mat4 camera_from_world{1.0};
  dvec3 eye;                    // the eye in world space, double-double (the camera node's composed translation)
  double yfov = 0.0;            // radians
  double tan_half_x = 0.0;      // tan(xfov/2) = aspect * tan(yfov/2)
  double tan_half_y = 0.0;
  double znear = 0.0;           // near plane at view depth z_v = -p.z = znear
  double zfar = inf;
};

// The view of scene.cameras[camera] at time t for a width x height image.
// The image aspect sets the horizontal field of view (yfov is kept).
// Throws sbv::Error for an orthographic camera or a bad index or size.
View make_view(const Scene& scene, int camera, double t, int width, int height);

// Placement relative to the eye (docs/design.md, "Placement relative to
// the eye"): the point p of an object
// whose world transform is `w`, in world orientation with the eye at the
// origin, L p + (t - eye) in double-double, rounded once. A scene 1e15 from
// the world origin keeps double precision near the eye.
inline dvec3 eye_relative_dpoint(const DAffine& w, const vec3& p, const dvec3& eye) { return linear_apply(w, p) + (w.t - eye); }
inline vec3 eye_relative_point(const DAffine& w, const vec3& p, const dvec3& eye) { return eye_relative_dpoint(w, p, eye).value(); }
// The same in camera space: the camera's rotation applied to that.
inline vec3 camera_point(const View& v, const DAffine& w, const vec3& p) {
  return mat3(v.camera_from_world) * eye_relative_point(w, p, v.eye);
}
// Unit direction, camera space, of the ray through raster point (x, y)
// (pixel centres at half-integers).
inline vec3 camera_ray_direction(const View& v, double x, double y) {
  const double sx = (2.0 * x / v.width - 1.0) * v.tan_half_x;
  const double sy = (1.0 - 2.0 * y / v.height) * v.tan_half_y;
  return glm::normalize(vec3(sx, sy, -1.0));
}

// Raster point of a camera-space point with p.z < 0 (inverse of the above).
inline vec2 camera_to_raster(const View& v, const vec3& p) {
  const double sx = p.x / (-p.z), sy = p.y / (-p.z);
  return vec2((sx / v.tan_half_x + 1.0) * 0.5 * v.width, (1.0 - sy / v.tan_half_y) * 0.5 * v.height);
}

// Finds a camera by name or by decimal index; "" picks camera 0.
// Throws sbv::Error listing the cameras there are.
int find_camera(const Scene& scene, const std::string& name_or_index);

// Gives a scene without a camera sbv's default one (docs/commands.md): yfov 45 degrees,
// aspect 1, on the +Z side of the world bounds at t=0, looking down -Z at
// their centre, far enough that the bounding sphere fits the view;
// znear = 1e-3 of the distance, zfar infinite.
void add_default_camera(Scene& scene);

// Image size for a camera when none is asked for: `height` rows and
// round(height * aspect) columns (aspect 1 if the camera gives none).
void default_image_size(const Camera& cam, int height, int* width_out, int* height_out);

SBV_API_END
}  // namespace sbv

namespace sbv {
SBV_API_BEGIN

// A particle placed in camera space for one view (all systems flattened).
struct ViewParticle {
  vec3 p{0.0};         // centre, camera space
  double r = 0.0;      // radius, scene units
  double tau = 0.0;    // density per unit length
  double albedo = 0.0;
  double g = 0.0;
  double kelvin = 0.0;
  ParticleKind kind = ParticleKind::smoke;
  double distance = 0.0;  // |p|: eye to centre (the article's sort key)
  int system = -1;     // index into Scene::particles
  int index = -1;      // particle within the system
  const ParticleDetail* detail = nullptr;  // its system's detail texture reading; nullptr: none
  vec3 detail_at{0.0};                     // its texture offset (u, v) and start time
};

// Why a particle was left out of a view before any ray or fragment.
// How particles reach camera space. eye_relative is sbv's; world_then_camera
// (camera_from_world x world_from_node in double, each translation rounded
// at its own magnitude) is the fault the stress suite plants to prove that
// its rows can fail (src/trace/stress.cpp).
enum class Placement { eye_relative, world_then_camera };

struct ParticleCull {
  size_t near = 0;     // wholly in front of the near plane
  size_t frustum = 0;  // wholly outside a side plane of the view frustum
  size_t degenerate = 0;  // no volume, not drawn: placed by a singular node transform (a scale of 0), or morphed to radius 0
};

// Every particle of the scene posed by `pose` (its transforms and morph
// weights at one time) in the view's camera space, minus those that cannot
// touch any pixel ray (counted in `cull`). The test is conservative: a kept
// particle may still miss every ray.
std::vector<ViewParticle> view_particles(const Scene& scene, const Pose& pose, const View& view, ParticleCull* cull,
                                         Placement placement = Placement::eye_relative);
// The same into `out` (cleared first), reusing its storage.
void view_particles(const Scene& scene, const Pose& pose, const View& view, ParticleCull* cull,
                    std::vector<ViewParticle>& out, Placement placement = Placement::eye_relative);

// Pixels [x0, x1) x [y0, y1) of the image.
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool bounded = true;  // false: the whole image (a sphere crossing the eye plane)
};

// Conservative raster bounds of a camera-space sphere's projection, clamped
// to the image; the whole image, not bounded, if the sphere crosses the eye
// plane.
PixelRect sphere_raster_bounds(const View& view, const vec3& p, double r);

SBV_API_END
}  // namespace sbv
