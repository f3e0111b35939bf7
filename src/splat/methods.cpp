// The splatting methods' table: one row per method. To add a method, write
// its fragment function in methods/NAME.h, include it here and add its row;
// nothing else in sbv names methods.
#include <sbv/splat/method.h>

#include <sbv/splat/methods/depth_fade.h>
#include <sbv/splat/methods/planar.h>
#include <sbv/splat/methods/soft.h>
#include <sbv/splat/methods/spherical.h>
#include <sbv/splat/methods/spherical_article.h>
#include <sbv/splat/methods/spherical_exact.h>
#include <sbv/splat/methods/unreal.h>
#include <sbv/splat/passes.h>
#include <sbv/util/error.h>
#include <sbv/util/table.h>

namespace sbv {

namespace {

const char* const kFullChordNote = "planar methods use the full chord: no interval";

// A function-local static: rows exist before any SplatOptions is made.
const std::vector<SplatMethodInfo>& table() {
  static const std::vector<SplatMethodInfo> kSplatMethods = {
    {"planar", QuadPlacement::centre, false, "the quad's disc of radius r",
     "classic camera-facing billboard: full chord 2 sqrt(r^2 - d^2), depth-tested quad",
     "article, Fig. 5.1.3 (the artifact it fixes)",
     "a seam where the quad cuts a surface (clipping) and a jump when the quad crosses the near plane (popping): it has no interval",
     "the full chord with a depth test instead of the clipped ray interval",
     {{"interval centre", kFullChordNote}}, planar_fragment, shade_band<planar_fragment>, kPlanarGlsl},
    {"soft", QuadPlacement::centre, false, "the quad's disc of radius r",
     "planar times the distance fade saturate((Ds - |Q|) / fade)",
     "soft particles (Lorach, NVIDIA 2007)",
     "fades the seam away, and with it opacity near every surface; still pops at the near plane",
     "the full chord with a depth test, faded on the distance to the surface",
     {{"interval centre", kFullChordNote}}, soft_fragment, shade_band<soft_fragment>, kSoftGlsl},
    {"spherical-article", QuadPlacement::far, true, "the far quad's disc",
     "the article's shader as printed: far quad, Q on it, Delta s unclamped",
     "article, \"Spherical Billboards\" shader code",
     "d measured on the far quad, Fmin's slip and negative Delta s where a surface is in front",
     "Q on the far quad, the printed Fmin and an unclamped Delta s",
     {}, spherical_article_fragment, shade_band<spherical_article_fragment>, kSphericalArticleGlsl},
    {"spherical", QuadPlacement::far, true, "the far quad's disc",
     "spherical billboard, fixed: Q at the centre's depth, near plane f sec, Delta s >= 0",
     "article with the corrections of docs/design.md, \"The article's model, corrected\"",
     "d in the quad plane instead of to the ray, the interval centred at |Q|, quad-edge coverage",
     nullptr,
     {{"intrinsic approximation", "none beyond the ray-centre distance and interval-centre stages"}},
     spherical_fragment, shade_band<spherical_fragment>, kSphericalGlsl},
    {"spherical-exact", QuadPlacement::silhouette, true, "the sphere's perspective silhouette",
     "exact per-ray d and interval in float, quad covering the silhouette",
     "the reference's geometry in float (docs/design.md, \"Optical depth along a chord\")",
     "only float rounding, the distance map and the target's storage and resolution",
     nullptr,
     {{"ray-centre distance", "exact already: d from the pixel ray"},
      {"interval centre", "exact already: the closest point t_c"},
      {"coverage", "exact already: quads cover the silhouette"},
      {"intrinsic approximation", "exact already: its fragment is the exact one"}},
     spherical_exact_fragment, shade_band<spherical_exact_fragment>, kSphericalExactGlsl},
    {"unreal", QuadPlacement::centre, true, "the quad's disc of radius r",
     "Unreal Engine's spherical-particle opacity: chord along view depth clipped by scene depth, alpha = 1 - 2^(-tau (1 - d/r) Delta s), "
     "times a fade over one radius before the near plane",
     "Unreal Engine, material function SphericalParticleOpacity (cites this article)",
     "base 2 instead of e (opacity of ln 2 times the depth), the interval along view depth instead of the ray (grows off-axis), "
     "quad-plane d, and a fade instead of a near clip",
     "base-2 opacity over a view-depth chord, faded over one radius before the near plane",
     {{"interval centre", "the chord is along view depth, centred at the quad's depth: no ray interval to centre"},
      {"near clip", "no near-plane clamp: its own fade saturate((w - r - near) / r) instead, part of its formula"}},
     unreal_fragment, shade_band<unreal_fragment>, kUnrealGlsl},
    {"depth-fade", QuadPlacement::centre, false, "the quad's disc of radius r",
     "planar times smoothstep((scene z - fragment z) / fade) on view depth",
     "Godot's proximity fade (BaseMaterial3D) and most engines' soft particles",
     "as soft, with a fade that does not grow towards the image edges; still pops at the near plane",
     "the full chord with a depth test, faded on view depth",
     {{"interval centre", "full chord with a depth fade: no interval"}}, depth_fade_fragment, shade_band<depth_fade_fragment>, kDepthFadeGlsl},
  };
  return kSplatMethods;
}

}  // namespace

const char* to_string(QuadPlacement q) {
  switch (q) {
    case QuadPlacement::centre: return "centre";
    case QuadPlacement::far: return "far";
    case QuadPlacement::silhouette: return "silhouette";
  }
  return "?";
}

const char* SplatMethodInfo::absent_note(const std::string& stage) const {
  for (const AbsentStage& a : absent)
    if (a.stage && stage == a.stage) return a.note;
  return nullptr;
}

const std::vector<SplatMethodInfo>& splat_methods() { return table(); }

SplatMethod find_splat_method(const std::string& name) { return find_row(table(), name); }

std::string splat_method_names() { return row_names(table()); }

std::vector<SplatMethod> splat_methods_named(const std::vector<std::string>& names) {
  std::vector<SplatMethod> out;
  for (const std::string& m : names) {
    const SplatMethod sm = find_splat_method(m);
    if (!sm) throw Error({"", "methods"}, "unknown method \"" + m + "\"; expected " + splat_method_names());
    out.push_back(sm);
  }
  return out;
}

SplatMethod splat_method(const std::string& name) {
  if (SplatMethod m = find_splat_method(name)) return m;
  throw Error({"", "method"}, "expected " + splat_method_names() + "; got \"" + name + "\"");
}

}  // namespace sbv
