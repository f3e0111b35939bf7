// sbv check's diagnoses: each usual slip planted in the exact reference is
// named by the hint that fixes it; the controls, the reference itself and
// a planar render (wrong, but no slip), get no hint that would pass.
#include <sbv/app/check.h>
#include <sbv/app/gates.h>
#include <sbv/io/image_io.h>
#include <sbv/scene/camera.h>
#include <sbv/scene/gltf_load.h>
#include "test_util.h"
#include <sbv/splat/splat.h>
#include <sbv/trace/reference.h>
#include <sbv/util/error.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace sbv {
namespace {

struct Fixture {
  Scene scene = load_gltf(test::source_path("scenes/duck-smoke/duck-smoke.gltf"));
  int w = 72, h = 48;  // the Duck camera's aspect ratio, 1.5
  ChannelImage ref;
  std::string dir = test::temp_dir("slips");
  Fixture() {
    ReferenceOptions ro;
    ro.blend = false;
    ref = render_reference(scene, 0, 0.0, w, h, ro, nullptr);
  }
  // The diagnoses of `candidate` under sbv check's default gates.
  nlohmann::json diagnose(const ChannelImage& candidate, const std::string& name, CandidateConventions conv = {}, bool radiance = false) {
    const std::string path = dir + "/" + name + ".exr";
    write_exr(path, candidate);
    CheckOptions opt;
    opt.files = {path};
    opt.conventions = conv;
    opt.radiance = radiance;
    return diagnose_check(scene, opt, ref, default_check_thresholds(radiance));
  }
  ChannelImage only(const std::vector<std::string>& channels) const { return only(channels, ref); }
  ChannelImage only(const std::vector<std::string>& channels, const ChannelImage& from) const {
    ChannelImage c;
    c.width = w, c.height = h, c.names = channels;
    c.data.resize(size_t(w) * size_t(h) * channels.size());
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (size_t k = 0; k < channels.size(); ++k) c.at(x, y, int(k)) = from.at(x, y, from.channel(channels[k]));
    return c;
  }
};

bool names(const nlohmann::json& d, const std::string& slip, bool would_pass) {
  for (const auto& e : d)
    if (e["slip"] == slip && (!would_pass || e["would_pass"].get<bool>())) return true;
  return false;
}

TEST(CheckSlips, EachSlipIsNamedAndTheControlsAreNot) {
  Fixture f;
  const ChannelImage good = f.only({"A", "transmittance", "tau", "distance"});
  // Controls: the reference itself needs no hint.
  EXPECT_TRUE(f.diagnose(good, "good").empty());
  // Rows bottom-up.
  ChannelImage flipped = good;
  for (int y = 0; y < f.h; ++y)
    for (int x = 0; x < f.w; ++x)
      for (int c = 0; c < 4; ++c) flipped.at(x, y, c) = good.at(x, f.h - 1 - y, c);
  const nlohmann::json df = f.diagnose(flipped, "flipped");
  EXPECT_TRUE(names(df, "flip-y", true)) << df.dump(1);
  EXPECT_EQ(df[0]["hint"].get<std::string>().rfind("--flip-y", 0), 0u) << df.dump(1);
  // View z in the distance channel.
  const View view = make_view(f.scene, 0, 0.0, f.w, f.h);
  ChannelImage viewz = good;
  const int dc = good.channel("distance");
  size_t sky = 0;
  for (int y = 0; y < f.h; ++y)
    for (int x = 0; x < f.w; ++x) {
      const double tx = (2.0 * (x + 0.5) / f.w - 1.0) * view.tan_half_x, ty = (1.0 - 2.0 * (y + 0.5) / f.h) * view.tan_half_y;
      viewz.at(x, y, dc) = float(good.at(x, y, dc) / std::sqrt(1.0 + tx * tx + ty * ty));
      sky += std::isinf(good.at(x, y, dc));
    }
  const nlohmann::json dv = f.diagnose(viewz, "viewz");
  EXPECT_TRUE(names(dv, "depth", true)) << dv.dump(1);
  EXPECT_NE(dv[0]["hint"].get<std::string>().find("--depth view-z"), std::string::npos) << dv.dump(1);
  // The sky written as 0 (the scene has sky pixels to write).
  ASSERT_GT(sky, 0u);
  ChannelImage zero_sky = good;
  for (float& v : zero_sky.data)
    if (std::isinf(v)) v = 0.0f;
  const nlohmann::json ds = f.diagnose(zero_sky, "zero_sky");
  EXPECT_TRUE(names(ds, "sky", true)) << ds.dump(1);
  // Control: a wrong renderer is no slip; nothing would pass.
  SplatOptions so;
  so.method = find_splat_method("planar");
  const ChannelImage planar = render_splat(f.scene, 0, 0.0, f.w, f.h, so, nullptr);
  ChannelImage pc = f.only({"A"});
  for (int y = 0; y < f.h; ++y)
    for (int x = 0; x < f.w; ++x) pc.at(x, y, 0) = planar.at(x, y, planar.channel("A"));
  for (const auto& d : f.diagnose(pc, "planar")) EXPECT_FALSE(d["would_pass"].get<bool>()) << d.dump();
}

// The widened camera of check_reference puts pixel x' + 0.5 of the
// (W+1)x(H+1) view on raster point x' of the W x H view, in x and y: for
// every perspective camera of every model in scenes/real and every bundled
// scene, at two image shapes.
TEST(CheckSlips, TheWidenedViewSamplesIntegerRasterPoints) {
  size_t cameras = 0;
  for (const std::string& path : test::every_model()) {
    SCOPED_TRACE(path);
    const Scene scene = load_gltf(path);
    for (int c = 0; c < int(scene.cameras.size()); ++c) {
      if (scene.cameras[size_t(c)].type != CameraType::perspective) continue;
      for (const auto& [w, h] : {std::pair<int, int>{72, 48}, {31, 57}}) {
        Scene wide = scene;
        Camera& cam = wide.cameras[size_t(c)];
        cam.yfov = 2.0 * std::atan(std::tan(0.5 * cam.yfov) * double(h + 1) / h);
        const View v = make_view(scene, c, 0.0, w, h), vw = make_view(wide, c, 0.0, w + 1, h + 1);
        double worst = 0.0, control = 0.0;
        for (int y = 0; y <= h; ++y)
          for (int x = 0; x <= w; ++x) {
            worst = std::max(worst, glm::length(camera_ray_direction(vw, x + 0.5, y + 0.5) - camera_ray_direction(v, x, y)));
            control = std::max(control, glm::length(camera_ray_direction(vw, x + 0.5, y + 0.5) - camera_ray_direction(v, x + 0.5, y + 0.5)));
          }
        EXPECT_LT(worst, 1e-14) << "camera " << c << " at " << w << "x" << h;
        EXPECT_GT(control, 1e-3) << "camera " << c << " at " << w << "x" << h;  // the control: sbv's own centres are elsewhere
        ++cameras;
      }
    }
  }
  EXPECT_GE(cameras, 36u);  // 18 models and scenes with a perspective camera, two shapes each
}

TEST(CheckSlips, HalfPixelAndPremultipliedSlipsAreNamed) {
  Fixture f;
  CheckOptions opt;
  // A renderer sampling at integer raster coordinates, and one at x + 1.
  for (int s : {-1, 1}) {
    const ChannelImage shifted = check_reference(f.scene, opt, 0.0, f.w, f.h, s);
    const ChannelImage cand = f.only({"A", "transmittance", "tau", "distance"}, shifted);
    const nlohmann::json d = f.diagnose(cand, "half" + std::to_string(s));
    ASSERT_FALSE(d.empty()) << s;
    EXPECT_EQ(d[0]["slip"], "half-pixel") << d.dump(1);
    EXPECT_TRUE(d[0]["would_pass"].get<bool>()) << d.dump(1);
    EXPECT_NE(d[0]["hint"].get<std::string>().find(s < 0 ? "integer coordinates" : "(x + 1, y + 1)"), std::string::npos) << d.dump(1);
  }
  // Radiance: sbv's R G B are L + T x surface. Straight colour is L / A;
  // the particles alone are L.
  Scene opaque = f.scene;
  opaque.particles.clear();
  const ChannelImage surface = check_reference(opaque, opt, 0.0, f.w, f.h);
  const ChannelImage good = f.only({"R", "G", "B", "A"});
  EXPECT_TRUE(f.diagnose(good, "radiance_good", {}, true).empty());  // the control
  ChannelImage straight = good, alone = good;
  for (int y = 0; y < f.h; ++y)
    for (int x = 0; x < f.w; ++x) {
      const double a = good.at(x, y, 3);
      for (int c = 0; c < 3; ++c) {
        const double particles = good.at(x, y, c) - (1.0 - a) * surface.at(x, y, surface.channel(good.names[size_t(c)]));
        alone.at(x, y, c) = float(particles);
        straight.at(x, y, c) = float(a > 0 ? particles / a : 0.0);
      }
    }
  const nlohmann::json ds = f.diagnose(straight, "straight", {}, true), da = f.diagnose(alone, "alone", {}, true);
  ASSERT_FALSE(ds.empty());
  ASSERT_FALSE(da.empty());
  EXPECT_EQ(ds[0]["slip"], "premultiplied") << ds.dump(1);
  EXPECT_NE(ds[0]["hint"].get<std::string>().find("straight colour"), std::string::npos) << ds.dump(1);
  EXPECT_TRUE(ds[0]["would_pass"].get<bool>()) << ds.dump(1);
  EXPECT_EQ(da[0]["slip"], "premultiplied") << da.dump(1);
  EXPECT_NE(da[0]["hint"].get<std::string>().find("particles alone"), std::string::npos) << da.dump(1);
  EXPECT_TRUE(da[0]["would_pass"].get<bool>()) << da.dump(1);
  // Without --radiance nothing is gated on R G B, so no premultiplied hint.
  EXPECT_TRUE(f.diagnose(straight, "straight_unchecked").empty());
}

// A gate failing on NaNs points at the first NaN (row-major, the first
// frame with one); without NaNs, at the worst value (the control).
TEST(CheckSlips, NanGatesPointAtTheFirstNan) {
  Fixture f;
  ChannelImage cand = f.only({"A"});
  ChannelImage clean = cand;
  clean.at(3, 2, 0) += 0.5f;  // the worst value, before the NaNs in row-major order
  cand = clean;
  cand.at(9, 4, 0) = std::numeric_limits<float>::quiet_NaN();
  cand.at(2, 7, 0) = std::numeric_limits<float>::quiet_NaN();
  for (const bool nan : {true, false}) {
    const std::string path = f.dir + (nan ? "/nan.exr" : "/clean.exr");
    write_exr(path, nan ? cand : clean);
    CheckOptions opt;
    opt.files = {path};
    const CheckOutput out = run_check(f.scene, opt);
    const nlohmann::json stat = out.results["results"]["candidate"]["frames"][0]["pixel"]["alpha"];
    nlohmann::json alpha_gate;
    for (const auto& g : evaluate_gates(out.results, default_check_thresholds(false)))
      if (g["metric"] == "pixel.alpha.max") alpha_gate = g;
    ASSERT_FALSE(alpha_gate.is_null());
    EXPECT_EQ(alpha_gate["status"], "failed");
    if (nan) {
      EXPECT_EQ(stat["nonfinite_pixel"], nlohmann::json({9, 4})) << stat.dump();
      EXPECT_EQ(alpha_gate["worst"]["pixel"], nlohmann::json({9, 4})) << alpha_gate.dump();
      EXPECT_NE(alpha_gate["why"].get<std::string>().find("2 non-finite"), std::string::npos) << alpha_gate.dump();
    } else {
      EXPECT_FALSE(stat.contains("nonfinite_pixel"));
      EXPECT_EQ(alpha_gate["worst"]["pixel"], nlohmann::json({3, 2})) << alpha_gate.dump();
    }
  }
}

}  // namespace
}  // namespace sbv
