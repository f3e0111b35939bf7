// The one shading module: the splatting renderer and the exact reference
// both call these functions, so a difference between them measures
// geometry, not two shaders. Radiance is linear and scene-referred.
#pragma once

#include <sbv/scene/scene.h>

#include <algorithm>
#include <vector>

namespace sbv {

// Cornette-Shanks phase function (docs/design.md, "Shading"), normalised over the
// sphere: p = 3/(8 pi) (1-g^2)/(2+g^2) (1+c^2)/(1+g^2-2gc)^1.5, with c the
// cosine between the light's travel direction and the scattered direction.
// g > 0 scatters forward (peak at c = 1).
inline double phase_cornette_shanks(double c, double g) {
  const double g2 = g * g;
  const double denom = 1.0 + g2 - 2.0 * g * c;
  return 3.0 / (8.0 * pi) * (1.0 - g2) / (2.0 + g2) * (1.0 + c * c) / (denom * std::sqrt(denom));
}

// The phase function tabulated over cos(theta) in [-1, 1] for one g, read
// with linear interpolation: the article's phase texture (a "tables" stage
// of the error budget; the reference evaluates the function itself).
struct PhaseTable {
  double g = 0.0;
  std::vector<float> v;  // v[i] = p(-1 + 2 i / (n - 1))
  float lookup(float c) const {
    const float x = (std::clamp(c, -1.0f, 1.0f) + 1.0f) * 0.5f * float(v.size() - 1);
    const size_t i = std::min(size_t(x), v.size() - 2);
    const float f = x - float(i);
    return v[i] + (v[i + 1] - v[i]) * f;
  }
};
PhaseTable make_phase_table(double g, int n = 256);

// Planck spectral radiance B(lambda, T) in W sr^-1 m^-3, SI constants,
// expm1 for cold temperatures (docs/design.md, "Shading").
double planck(double lambda_m, double kelvin);

// Black-body tristimulus XYZ: Planck summed against the tabulated CIE 1931
// 2-degree colour-matching functions (shade/cie1931.h, 5 nm, 360..830 nm),
// scaled so that Y = 1 at 1800 K (a bright flame; only relative scale
// matters). Zero at T <= 0.
vec3 blackbody_xyz(double kelvin);

// Black-body colour as linear sRGB: XYZ -> linear sRGB with the D65 white
// point (IEC 61966-2-1 matrix), no chromatic adaptation (a 6500 K black
// body is close to, not exactly, white). Below about 2000 K the blue
// component comes out negative (outside the sRGB gamut); it is clamped to 0
// per component, as an emission texture would store it.
vec3 blackbody_rgb(double kelvin);

// The lighting that both renderers shade with, derived once per scene and
// view. Light direction is the direction light travels, world space.
struct Lighting {
  vec3 light_dir{0.0, -1.0, 0.0};
  vec3 light_radiance{1.0, 1.0, 1.0};  // colour x intensity
  vec3 ambient{0.2, 0.2, 0.2};         // isotropic ambient radiance
  double emission_scale = 1.0;         // multiplies blackbody_rgb
};

// The scene's first placed directional light at time t, or the documented
// default (travelling along normalize(-0.3, -1, -0.2), radiance 1).
Lighting scene_lighting(const Scene& scene, double t);

// Opaque surface radiance towards the eye: base x (ambient + Lambert).
// `n` is the world normal (any orientation; it is turned to face the
// viewer along `view_dir`, the unit direction from the eye to the point).
vec3 shade_surface(const Lighting& light, const vec3& base_color, vec3 n, const vec3& view_dir);

// Sampled base colour (linear) of a material at texture coordinates uv0 /
// uv1 (bilinear, sRGB decoded, KHR_texture_transform applied).
vec3 material_base_color(const Scene& scene, int material, const vec2& uv0, const vec2& uv1);

// A surface point given by barycentrics (b1, b2) of triangle `tri` (three
// vertex indices) of `mesh`, as both renderers shade it: the material's
// base colour at the interpolated texture coordinates.
inline vec3 surface_base_color(const Scene& scene, const Mesh& mesh, const uint32_t* tri, double b1, double b2) {
  const double b0 = 1.0 - b1 - b2;
  auto uv = [&](const std::vector<vec2f>& tc) {
    return tc.empty() ? vec2(0.0) : b0 * vec2(tc[tri[0]]) + b1 * vec2(tc[tri[1]]) + b2 * vec2(tc[tri[2]]);
  };
  return material_base_color(scene, mesh.material, uv(mesh.texcoords0), uv(mesh.texcoords1));
}

// Its shading normal (world orientation, not normalised): the interpolated
// vertex normal times `normal_from_object` (normal_matrix of the node), or,
// for a mesh without normals, geometric(): the cross product of two edges,
// which only the caller knows in its own space.
template <class Geometric>
vec3 surface_normal(const Mesh& mesh, const uint32_t* tri, double b1, double b2, const mat3& normal_from_object, Geometric&& geometric) {
  if (mesh.normals.empty()) return geometric();
  const double b0 = 1.0 - b1 - b2;
  return normal_from_object * (b0 * vec3(mesh.normals[tri[0]]) + b1 * vec3(mesh.normals[tri[1]]) + b2 * vec3(mesh.normals[tri[2]]));
}

// Emitted radiance Le of a particle: the black body at `kelvin` for fire
// (scaled by light.emission_scale), zero for smoke and dust. Evaluate once
// per particle and view, not per ray.
vec3 particle_emission(const Lighting& light, ParticleKind kind, double kelvin);

// Particle source term S = a (L_light p(cos) + ambient) + (1 - a) Le, the
// radiance an extinction event sends towards the eye; `view_dir` is the
// unit direction from the eye along the ray (world space).
vec3 particle_source(const Lighting& light, double albedo, double g, const vec3& emission, const vec3& view_dir);

// The same with the phase value p(cos) already evaluated (it depends only
// on the ray and g, so a ray through many particles evaluates it once per g).
inline vec3 particle_source_from_phase(const Lighting& light, double albedo, double phase, const vec3& emission) {
  return albedo * (light.light_radiance * phase + light.ambient) + (1.0 - albedo) * emission;
}

// cos(theta) of the phase function for a ray along `view_dir`: between the
// light's travel direction and the scattered direction (towards the eye).
inline double phase_cosine(const Lighting& light, const vec3& view_dir) { return -glm::dot(light.light_dir, view_dir); }

}  // namespace sbv
