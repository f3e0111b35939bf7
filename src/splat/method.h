// Splatting methods as a table. A method is one pure fragment function
// (FragmentIn -> FragmentOut, in src/splat/methods/, one file each) and one
// row of kSplatMethods (methods.cpp): its name, where its quad goes, its
// coverage rule, whether it clips a ray interval, the error-budget stages it
// has no approximation for, its source and its help text. The CLI, --help,
// the validator's budget, the tests and the benchmarks read the table;
// `sbv methods` prints it (and docs/commands.md's method table is checked
// against that print).
#pragma once

#include <sbv/util/api.h>

#include <sbv/math/math.h>

#include <cstdint>
#include <string>
#include <vector>

namespace sbv {
SBV_API_BEGIN

// What a fragment reads. The pixel ray is (sx, sy, -1) / sec in camera
// space (sec = |(sx, sy, 1)|): a point of it at view depth z is at distance
// z sec, and its quad point at view depth z has xy = z (sx, sy).
struct FragmentIn {
  float sx = 0, sy = 0, sec = 1;
  vec3f p{0.0f};          // particle centre, camera space
  float r = 1, inv_r = 1;  // radius and 1 / r
  float tau = 0;          // extinction per unit length at the centre
  float Ds = 0;           // distance along the ray to the opaque surface (+inf: none)
  float znear = 0;        // near plane, view depth
  float fade = 0;         // the fade distance of the fading methods (--fade)
  bool exact_d = false;       // budget switch: d from the true pixel ray
  bool exact_centre = false;  // budget switch: interval centred at the closest point
};

// What a fragment writes. `discard`: outside the method's footprint, no
// fragment (a quad pixel the disc does not cover). Otherwise the fragment
// exists with the ray length it used, its opacity (may be negative: the
// article's formula) and the optical depth it adds to the tau channel.
struct FragmentOut {
  bool discard = false;
  float ds = 0, alpha = 0, depth = 0;
};

using FragmentFn = FragmentOut (*)(const FragmentIn&);

// Where a method's camera-facing quad (half-size r, parallel to the image
// plane) is placed and rasterised.
enum class QuadPlacement {
  centre,      // through the particle centre
  far,         // at the sphere's farthest view depth (the article's offset)
  silhouette,  // a screen rectangle covering the sphere's perspective silhouette
};
const char* to_string(QuadPlacement q);

// An error-budget stage the method has no approximation for, and why
// (the budget reports it with this note instead of rendering it).
struct AbsentStage {
  const char* stage = nullptr;  // a label of kBudgetStages (metrics/budget.h)
  const char* note = nullptr;
};

struct BandContext;  // splat/passes.h
struct BandResult;
// The band loop instantiated on one fragment function (passes.h): rows
// [y0, y1) of the target, drawing the splats `ids` (indices into the
// sorted splats that may cover those rows, in order).
using BandShader = void (*)(const BandContext&, int y0, int y1, const std::vector<uint32_t>& ids, BandResult&);

struct SplatMethodInfo {
  const char* name;
  QuadPlacement quad;
  bool has_interval;         // clips a ray interval against near plane and surface (else the full chord and a depth test)
  const char* coverage;      // which pixels get fragments
  const char* help;          // one line for --help and docs/commands.md
  const char* source;        // where the formula comes from
  const char* expected;      // what it is expected to get wrong
  const char* intrinsic;     // its own approximation beyond the shared stages (the budget's "intrinsic approximation"), or nullptr
  AbsentStage absent[4];     // budget stages it does not have (unused entries: nullptr)
  FragmentFn fragment;
  BandShader shade_band;
  // The same fragment function in GLSL for the OpenGL backend (src/gl/):
  // FragmentOut method_fragment(FragmentIn f), written against the
  // prelude kGlslFragmentPrelude below (the budget switches left out).
  const char* glsl;

  // The note of budget stage `stage` if this method lacks it, else nullptr.
  const char* absent_note(const std::string& stage) const;
};

// A method is a row of the table.
using SplatMethod = const SplatMethodInfo*;

// Every method, in table order.
const std::vector<SplatMethodInfo>& splat_methods();
// The row named `name`, or nullptr.
SplatMethod find_splat_method(const std::string& name);
// The row named `name`; throws sbv::Error (at --method) naming the known
// methods otherwise.
SplatMethod splat_method(const std::string& name);
// "planar, soft, ..." in table order.
std::string splat_method_names();
// The rows named in `names`, in that order; throws sbv::Error at --methods
// for a name that is none.
std::vector<SplatMethod> splat_methods_named(const std::vector<std::string>& names);
inline const char* to_string(SplatMethod m) { return m->name; }

// The article's fragment geometry, shared by the method files.
namespace fragment {

// d^2 of the quad point at view depth zq from the centre, in the quad's
// plane (the article's |P.xy - Q.xy|^2).
inline float quad_d2(const FragmentIn& f, float zq) {
  const float dx = zq * f.sx - f.p.x, dy = zq * f.sy - f.p.y;
  return dx * dx + dy * dy;
}

// The true pixel ray's closest point to the centre: parameter tc and
// squared distance d2.
struct RayCentre {
  float tc, d2;
};
inline RayCentre true_ray(const FragmentIn& f) {
  const float inv_sec = 1.0f / f.sec;
  const vec3f v(f.sx * inv_sec, f.sy * inv_sec, -inv_sec);
  const float tc = glm::dot(f.p, v);
  const vec3f l = f.p - tc * v;
  return {tc, glm::dot(l, l)};
}

// Optical depth of the article's density tau (1 - d/r) over a length ds.
inline float article_depth(const FragmentIn& f, float d, float ds) { return f.tau * (1.0f - d * f.inv_r) * ds; }

// Opacity as a shader computes it: exp, not expm1 (shader_exp: the same
// bits on every machine and in every SIMD lane).
inline float opacity(float depth) { return 1.0f - shader_exp(-depth); }

// The optical depth of a faded opacity, for the tau channel.
inline float depth_of(float alpha) { return -shader_log1p(-std::min(alpha, 0.999999f)); }

// The full chord at the disc point of a quad through the centre, with the
// depth test on its quad point: planar, soft, depth-fade. Branch-free, so
// a run of it vectorises: outside the disc d and ds are those at d = r.
struct FullChord {
  bool inside = false;   // the disc covers the pixel
  bool visible = false;  // inside, and the quad point is in front of the surface
  float d = 0, ds = 0;   // distance from the centre, full chord 2 sqrt(r^2 - d^2)
  float zq = 0, ql = 0;  // the quad point's view depth and distance
};
inline FullChord full_chord(const FragmentIn& f) {
  FullChord c;
  c.zq = -f.p.z;
  const float d2 = f.exact_d ? true_ray(f).d2 : quad_d2(f, c.zq);
  const float r2 = f.r * f.r;
  c.ql = c.zq * f.sec;
  c.inside = d2 < r2;
  c.visible = c.inside && !(c.ql > f.Ds);
  const float d2c = std::min(d2, r2);
  c.d = std::sqrt(d2c);
  c.ds = 2.0f * std::sqrt(r2 - d2c);
  return c;
}

}  // namespace fragment

// The GLSL twins of FragmentIn, FragmentOut and the helpers of namespace
// fragment, which every method's GLSL uses (shader exp and log: the GPU's
// own precision, part of what the OpenGL backend's cross-check measures).
inline constexpr const char* kGlslFragmentPrelude = R"glsl(
struct FragmentIn { float sx, sy, sec; vec3 p; float r, inv_r, tau, Ds, znear, fade; };
struct FragmentOut { bool discard_it; float ds, alpha, depth; };
float quad_d2(FragmentIn f, float zq) {
  float dx = zq * f.sx - f.p.x, dy = zq * f.sy - f.p.y;
  return dx * dx + dy * dy;
}
struct RayCentre { float tc, d2; };
RayCentre true_ray(FragmentIn f) {
  float inv_sec = 1.0 / f.sec;
  vec3 v = vec3(f.sx * inv_sec, f.sy * inv_sec, -inv_sec);
  float tc = dot(f.p, v);
  vec3 l = f.p - tc * v;
  return RayCentre(tc, dot(l, l));
}
float article_depth(FragmentIn f, float d, float ds) { return f.tau * (1.0 - d * f.inv_r) * ds; }
float opacity(float depth) { return 1.0 - exp(-depth); }
float depth_of(float alpha) { return -log(1.0 - min(alpha, 0.999999)); }
struct FullChord { bool inside, visible; float d, ds, zq, ql; };
FullChord full_chord(FragmentIn f) {
  FullChord c;
  c.zq = -f.p.z;
  float d2 = quad_d2(f, c.zq);
  float r2 = f.r * f.r;
  c.ql = c.zq * f.sec;
  c.inside = d2 < r2;
  c.visible = c.inside && !(c.ql > f.Ds);
  float d2c = min(d2, r2);
  c.d = sqrt(d2c);
  c.ds = 2.0 * sqrt(r2 - d2c);
  return c;
}
)glsl";

SBV_API_END
}  // namespace sbv
