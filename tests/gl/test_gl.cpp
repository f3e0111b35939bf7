// The OpenGL backend (src/gl/) against the CPU renderer: the same pipeline
// on a real GL implementation (llvmpipe in CI). At interior pixels, where
// neither image has a quad edge, a mesh silhouette or a near-plane cut in
// the 3x3 neighbourhood, the two must agree to float rounding and the GPU's
// exp/log; edge pixels may differ (two rasterisers, the same pixel-centre
// rule), and only they may differ in coverage. Prints the agreement figures
// the README quotes.
#include <sbv/gl/gl_renderer.h>

#include <sbv/scene/gltf_load.h>
#include <sbv/splat/splat.h>
#include "test_util.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

namespace sbv {
namespace {

GlRenderer& gl() {
  static GlRenderer r;
  return r;
}

struct Agreement {
  size_t pixels = 0, compared = 0;
  size_t coverage_mismatch = 0, interior_coverage_mismatch = 0;
  double alpha = 0, tau = 0, rgb = 0, distance = 0;  // maxima where compared: |dA| (A in [0, 1]), relative tau, RGB and distance
  size_t distance_inf_mismatch = 0;                  // surface against none, where compared
  double alpha_per_blend = 0, rgb_per_blend = 0;     // the same divided by the pixel's contributing fragments (>= 1)
};

// Per pixel: a discontinuity of coverage (fragments, hits) or of the
// distance map (> 1 %, or surface against none) within `radius` pixels
// (the target scale: one texel covers s x s pixels).
std::vector<char> edges(const ChannelImage& im, int radius, bool coverage) {
  const int F = im.channel("fragments"), H = im.channel("hits"), D = im.channel("distance");
  std::vector<char> e(size_t(im.width) * size_t(im.height), 0);
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      const float f = im.at(x, y, F), h = im.at(x, y, H), d = im.at(x, y, D);
      bool edge = false;
      for (int dy = -radius; dy <= radius && !edge; ++dy)
        for (int dx = -radius; dx <= radius && !edge; ++dx) {
          const int xx = std::clamp(x + dx, 0, im.width - 1), yy = std::clamp(y + dy, 0, im.height - 1);
          const float dn = im.at(xx, yy, D);
          edge = (coverage && (im.at(xx, yy, F) != f || im.at(xx, yy, H) != h)) || std::isinf(dn) != std::isinf(d) ||
                 (std::isfinite(d) && std::fabs(dn - d) > 0.01f * d);
        }
      e[size_t(y) * size_t(im.width) + size_t(x)] = edge;
    }
  return e;
}

// The two images at every pixel whose coverage is the same in both (the
// same quads drew it) and that is not at a surface's edge: there the values
// must agree. A pixel whose coverage differs must lie at a coverage edge.
// half_distance: a float16 distance map rounds GL's and the CPU's float
// distance apart by one half step where they straddle a rounding point;
// those pixels see another surface distance (a spherical fragment's clip
// moves by that step) and are compared on distance only.
Agreement compare(const ChannelImage& cpu, const ChannelImage& glim, int scale, bool half_distance = false) {
  EXPECT_EQ(cpu.width, glim.width);
  EXPECT_EQ(cpu.height, glim.height);
  EXPECT_EQ(cpu.names, glim.names);
  Agreement a;
  const std::vector<char> cov_c = edges(cpu, scale, true), cov_g = edges(glim, scale, true);
  const std::vector<char> surf_c = edges(cpu, scale, false), surf_g = edges(glim, scale, false);
  const int A = cpu.channel("A"), T = cpu.channel("tau"), D = cpu.channel("distance"), F = cpu.channel("fragments"), Hh = cpu.channel("hits");
  auto rel = [](double c, double g) { return std::fabs(c - g) / std::max(1.0, std::fabs(c)); };
  auto differs = [&](int x, int y) { return cpu.at(x, y, F) != glim.at(x, y, F) || cpu.at(x, y, Hh) != glim.at(x, y, Hh); };
  // A pixel reads the texels within one texel (its bilinear footprint): it
  // is compared only where none of them differs in coverage.
  auto footprint_differs = [&](int x, int y) {
    for (int yy = std::max(0, y - scale); yy <= std::min(cpu.height - 1, y + scale); ++yy)
      for (int xx = std::max(0, x - scale); xx <= std::min(cpu.width - 1, x + scale); ++xx)
        if (differs(xx, yy)) return true;
    return false;
  };
  for (int y = 0; y < cpu.height; ++y)
    for (int x = 0; x < cpu.width; ++x) {
      ++a.pixels;
      const size_t i = size_t(y) * size_t(cpu.width) + size_t(x);
      if (differs(x, y)) {
        ++a.coverage_mismatch;
        a.interior_coverage_mismatch += !(cov_c[i] || cov_g[i]);
        continue;
      }
      if (surf_c[i] || surf_g[i] || (scale > 1 && footprint_differs(x, y))) continue;
      const float dc = cpu.at(x, y, D), dg = glim.at(x, y, D);
      if (std::isinf(dc) != std::isinf(dg)) ++a.distance_inf_mismatch;
      else if (std::isfinite(dc)) a.distance = std::max(a.distance, double(std::fabs(dc - dg) / dc));
      if (half_distance && dc != dg) continue;
      ++a.compared;
      const float ac = cpu.at(x, y, A), ag = glim.at(x, y, A);
      const double blends = std::max(1.0f, cpu.at(x, y, Hh));
      if (ac >= 0.0f && ac <= 1.0f) {
        a.alpha = std::max(a.alpha, double(std::fabs(ac - ag)));
        a.alpha_per_blend = std::max(a.alpha_per_blend, double(std::fabs(ac - ag)) / blends);
      }
      a.tau = std::max(a.tau, rel(cpu.at(x, y, T), glim.at(x, y, T)));
      for (int c = 0; c < 3; ++c) {
        a.rgb = std::max(a.rgb, rel(cpu.at(x, y, c), glim.at(x, y, c)));
        a.rgb_per_blend = std::max(a.rgb_per_blend, rel(cpu.at(x, y, c), glim.at(x, y, c)) / blends);
      }
    }
  return a;
}

struct Config {
  const char* label;
  int scale;
  const char* upsample;
  const char* distance;
  const char* target;
  const char* layers = "joint";
};

void expect_agreement(const std::string& what, const Agreement& a, bool eight_bit, bool half_distance, bool half_target = false) {
  std::printf("%-44s compared %5.1f%%  coverage differs %4zu (off an edge %zu)  max |dA| %.2e (per blend %.1e)  tau %.2e  RGB %.2e  distance %.2e\n",
              what.c_str(), 100.0 * double(a.compared) / double(a.pixels), a.coverage_mismatch, a.interior_coverage_mismatch, a.alpha,
              a.alpha_per_blend, a.tau, a.rgb, a.distance);
  EXPECT_EQ(a.interior_coverage_mismatch, 0u) << what;
  EXPECT_EQ(a.distance_inf_mismatch, 0u) << what;
  EXPECT_GT(double(a.compared), 0.3 * double(a.pixels)) << what << ": most of the image must be compared, or the test proves little";
  // The 8-bit and float16 targets round after every blend: a sum that lands
  // near a rounding tie in one renderer and not the other moves by one step
  // (1/255; float16: 2^-11 relative, at most 2^-11 below 1), and steps add
  // up over the pixel's blends: at most one step per contributing fragment.
  if (eight_bit || half_target) {
    const double step = eight_bit ? 1.0 / 255.0 : 1.0 / 2048.0;
    EXPECT_LE(a.alpha_per_blend, step * 1.001) << what;
    EXPECT_LE(a.rgb_per_blend, step * 1.001) << what;
  } else {
    EXPECT_LE(a.alpha, 1e-4) << what;
    EXPECT_LE(a.rgb, 1e-4) << what;
  }
  EXPECT_LE(a.tau, eight_bit ? 1e-3 : 1e-4) << what;
  EXPECT_LE(a.distance, half_distance ? 1.0 / 1024.0 : 1e-5) << what;  // float16: one step (2^-10 relative)
}

const std::vector<std::string> kScenes = {"single-sphere", "ground-clip", "duck-smoke", "flythrough", "explosion"};

TEST(GlBackend, AgreesWithTheCpuRendererOnEveryBundledSceneAndMethod) {
  std::printf("device: %s, %s\n", gl().device().renderer.c_str(), gl().device().version.c_str());
  const Config configs[] = {{"1", 1, "bilinear", "float32", "float"}, {"1/4 bilinear", 4, "bilinear", "float32", "float"}};
  for (const std::string& name : kScenes) {
    const Scene scene = load_gltf(test::source_path("scenes/" + name + "/" + name + ".gltf"));
    const double t = name == "flythrough" ? 1.5 : name == "explosion" ? 0.5 : 0.25;
    for (const SplatMethodInfo& m : splat_methods())
      for (const Config& c : configs) {
        SplatSettings s;
        s.method = m.name;
        s.particle_scale = c.scale;
        const SplatOptions opt = splat_options(s);
        // 150 x 101: neither side a multiple of the target scale, so the
        // target's rows must be aligned to the top in GL's bottom-up rows.
        const ChannelImage cpu = render_splat(scene, 0, t, 150, 101, opt, nullptr);
        SplatStats st;
        const ChannelImage& g = gl().render(scene, 0, t, 150, 101, opt, &st);
        EXPECT_GT(st.particles_drawn, 0u) << name;
        expect_agreement(name + " " + m.name + " " + c.label, compare(cpu, g, c.scale), false, false);
      }
  }
}

TEST(GlBackend, AgreesWithTheCpuRendererInEveryStorageAndUpsampling) {
  const Config configs[] = {{"1/2 nearest-depth", 2, "nearest-depth", "float32", "float"},
                            {"1/8 bilinear", 8, "bilinear", "float32", "float"},
                            {"float16 distance", 1, "bilinear", "float16", "float"},
                            {"8-bit target", 1, "bilinear", "float32", "8bit"},
                            {"float16 target", 1, "bilinear", "float32", "half"},
                            {"separate layers", 1, "bilinear", "float32", "float", "separate"},
                            {"separate layers 1/4", 4, "bilinear", "float32", "float", "separate"}};
  for (const std::string& name : {std::string("ground-clip"), std::string("flythrough"), std::string("explosion")}) {
    const Scene scene = load_gltf(test::source_path("scenes/" + name + "/" + name + ".gltf"));
    for (const Config& c : configs)
      for (const char* method : {"spherical", "planar"}) {
        SplatSettings s;
        s.method = method;
        s.particle_scale = c.scale;
        s.upsample = c.upsample;
        s.distance_storage = c.distance;
        s.target_storage = c.target;
        s.layers = c.layers;
        const SplatOptions opt = splat_options(s);
        const double t = name == "explosion" ? 0.5 : 1.5;
        SplatStats cpu_stats, gl_stats;
        const ChannelImage cpu = render_splat(scene, 0, t, 160, 120, opt, &cpu_stats);
        const ChannelImage& g = gl().render(scene, 0, t, 160, 120, opt, &gl_stats);
        // The same fragments, less the few at quad edges (and none of a
        // layer composition's).
        EXPECT_NEAR(double(gl_stats.fragments), double(cpu_stats.fragments), 0.01 * double(cpu_stats.fragments)) << name << " " << c.label;
        EXPECT_EQ(gl_stats.particles_drawn, cpu_stats.particles_drawn) << name << " " << c.label;
        expect_agreement(name + " " + method + " " + c.label, compare(cpu, g, c.scale, opt.distance_half), opt.target_8bit, opt.distance_half,
                         opt.target_half);
      }
  }
}

// The opaque pass on every model of scenes/real (textures, node
// hierarchies, many instances): the distance map from GL's depth buffer
// and the colour shaded from its visibility buffer.
TEST(GlBackend, OpaquePassAgreesOnEveryRealModel) {
  size_t models = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(test::source_path("scenes/real"))) {
    const std::string p = e.path().string();
    if (!(p.size() > 5 && (p.substr(p.size() - 5) == ".gltf" || p.substr(p.size() - 4) == ".glb"))) continue;
    const Scene scene = load_gltf(p);
    const SplatOptions opt = splat_options(SplatSettings{});
    const ChannelImage cpu = render_splat(scene, 0, 0.0, 96, 64, opt, nullptr);
    const ChannelImage& g = gl().render(scene, 0, 0.0, 96, 64, opt, nullptr);
    const Agreement a = compare(cpu, g, 1);
    size_t surface = 0;
    for (int y = 0; y < cpu.height; ++y)
      for (int x = 0; x < cpu.width; ++x) surface += std::isfinite(cpu.at(x, y, cpu.channel("distance")));
    EXPECT_GT(surface, 50u) << p << ": the model must be in view";
    EXPECT_EQ(a.distance_inf_mismatch, 0u) << p;
    EXPECT_LE(a.distance, 1e-5) << p;
    EXPECT_LE(a.rgb, 1e-4) << p;
    ++models;
  }
  EXPECT_GE(models, 10u);
}

// Negative controls: the comparison must see a different method, and an
// image upside down (a read-back left bottom-up).
TEST(GlBackend, TheComparisonCatchesAWrongMethodAndAFlippedImage) {
  const Scene scene = load_gltf(test::source_path("scenes/ground-clip/ground-clip.gltf"));
  SplatSettings s;
  s.method = "planar";
  const ChannelImage cpu_planar = render_splat(scene, 0, 0.25, 150, 101, splat_options(s), nullptr);
  s.method = "spherical";
  const ChannelImage g = gl().render(scene, 0, 0.25, 150, 101, splat_options(s), nullptr);
  EXPECT_GT(compare(cpu_planar, g, 1).alpha, 1e-2);
  const ChannelImage cpu = render_splat(scene, 0, 0.25, 150, 101, splat_options(s), nullptr);
  ChannelImage flipped = g;
  const size_t row = size_t(g.width) * g.names.size();
  for (int y = 0; y < g.height; ++y)
    std::copy(g.data.begin() + ptrdiff_t(size_t(g.height - 1 - y) * row), g.data.begin() + ptrdiff_t(size_t(g.height - y) * row),
              flipped.data.begin() + ptrdiff_t(size_t(y) * row));
  const Agreement a = compare(cpu, flipped, 1);
  EXPECT_TRUE(a.interior_coverage_mismatch > 0 || a.distance > 1e-3 || a.alpha > 1e-2);
}

TEST(GlBackend, SameBitsFromFrameToFrame) {
  const Scene scene = load_gltf(test::source_path("scenes/flythrough/flythrough.gltf"));
  const SplatOptions opt = splat_options(SplatSettings{});
  const ChannelImage a = gl().render(scene, 0, 1.5, 128, 96, opt, nullptr);
  gl().render(scene, 0, 1.52, 128, 96, opt, nullptr);
  const ChannelImage b = gl().render(scene, 0, 1.5, 128, 96, opt, nullptr);
  ASSERT_EQ(a.data.size(), b.data.size());
  EXPECT_EQ(std::memcmp(a.data.data(), b.data.data(), a.data.size() * sizeof(float)), 0);
}

TEST(GlBackend, AShaderThatDoesNotCompileNamesItsLine) {
  const std::string vs = "#version 430 core\nvoid main() { gl_Position = vec4(0.0); }\n";
  const std::string fs = "#version 430 core\nout vec4 o;\nvoid main() {\n  o = vec4(undeclared_name);\n}\n";
  try {
    gl().compile_program("a broken test shader", vs, fs);
    FAIL() << "compiled";
  } catch (const GlslError& e) {
    EXPECT_EQ(e.line(), 4) << e.what();
    EXPECT_NE(std::string(e.what()).find("a broken test shader (fragment)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("undeclared_name"), std::string::npos) << e.what();
  }
  // Control: the same program without the mistake links.
  EXPECT_NE(gl().compile_program("a good test shader", vs, "#version 430 core\nout vec4 o;\nvoid main() { o = vec4(1.0); }\n"), 0u);
}

TEST(GlBackend, TheBudgetsExactStagesAreRefused) {
  const Scene ground = load_gltf(test::source_path("scenes/ground-clip/ground-clip.gltf"));
  for (bool SplatOptions::*stage : {&SplatOptions::exact_d, &SplatOptions::exact_centre, &SplatOptions::exact_coverage, &SplatOptions::exact_fragment}) {
    SplatOptions o = splat_options(SplatSettings{});
    o.*stage = true;
    EXPECT_THROW(gl().render(ground, 0, 0.25, 32, 32, o, nullptr), Error);
  }
  SplatSettings s;
  s.layers = "separate";
  s.target_storage = "half";
  EXPECT_NO_THROW(check_gl_support(splat_options(s)));
}

}  // namespace
}  // namespace sbv
