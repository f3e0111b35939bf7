// sbv check's diagnoses: each usual slip planted in the exact reference is
// named by the hint that fixes it; the controls, the reference itself and
// a planar render (wrong, but no slip), get no hint that would pass.
#include "app/check.h"
#include "app/gates.h"
#include "io/image_io.h"
#include "scene/camera.h"
#include "scene/gltf_load.h"
#include "test_util.h"
#include "splat/splat.h"
#include "trace/reference.h"
#include "util/error.h"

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
  nlohmann::json diagnose(const ChannelImage& candidate, const std::string& name, CandidateConventions conv = {}) {
    const std::string path = dir + "/" + name + ".exr";
    write_exr(path, candidate);
    CheckOptions opt;
    opt.files = {path};
    opt.conventions = conv;
    return diagnose_check(scene, opt, ref, default_check_thresholds(false));
  }
  ChannelImage only(const std::vector<std::string>& channels) const {
    ChannelImage c;
    c.width = w, c.height = h, c.names = channels;
    c.data.resize(size_t(w) * size_t(h) * channels.size());
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (size_t k = 0; k < channels.size(); ++k) c.at(x, y, int(k)) = ref.at(x, y, ref.channel(channels[k]));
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

}  // namespace
}  // namespace sbv
