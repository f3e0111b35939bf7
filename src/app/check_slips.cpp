// The slips `sbv check` tries when a gate fails (check.h: check_slips):
// each row one file, hint and variants; diagnose_check re-measures them.
#include <sbv/app/check.h>

#include <sbv/app/gates.h>
#include <sbv/io/image_io.h>
#include <sbv/scene/camera.h>
#include <sbv/util/error.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace sbv {

namespace {

// The file's channel that holds contract channel `c` ("" if none).
std::string source_of(const ChannelImage& file, const CandidateConventions& conv, const char* c) {
  const auto it = conv.channels.find(c);
  const std::string name = it != conv.channels.end() ? it->second : c;
  return file.channel(name) >= 0 ? name : "";
}

std::vector<SlipVariant> flipped_rows(const SlipInput& in) {
  const ChannelImage& file = in.file;
  const CandidateConventions& conv = in.conventions;
  SlipVariant v{conv.flip_y ? "without --flip-y: the rows are already top-down" : "--flip-y: the rows are bottom-up (OpenGL read-back order)",
                file, conv};
  v.conventions.flip_y = !conv.flip_y;
  return {v};
}

std::vector<SlipVariant> other_depth(const SlipInput& in) {
  const ChannelImage& file = in.file;
  const CandidateConventions& conv = in.conventions;
  std::vector<SlipVariant> out;
  if (source_of(file, conv, "distance").empty()) return out;
  const DepthConvention* now = conv.depth ? conv.depth : &depth_conventions()[0];
  for (const DepthConvention& d : depth_conventions()) {
    if (&d == now) continue;
    SlipVariant v{std::string("--depth ") + d.name + ": the distance channel holds " + d.help, file, conv};
    v.conventions.depth = &d;
    out.push_back(v);
  }
  return out;
}

// A sky (no surface) written as 0 or as a huge number instead of +inf.
std::vector<SlipVariant> finite_sky(const SlipInput& in) {
  const ChannelImage& file = in.file;
  const CandidateConventions& conv = in.conventions;
  const std::string name = source_of(file, conv, "distance");
  if (name.empty()) return {};
  const int c = file.channel(name);
  const DepthConvention* d = conv.depth ? conv.depth : &depth_conventions()[0];
  if (!d->is_distance) return {};  // a depth buffer's far value is not a slip
  SlipVariant v{"", file, conv};
  size_t zeros = 0, huge = 0;
  for (int y = 0; y < file.height; ++y)
    for (int x = 0; x < file.width; ++x) {
      float& f = v.image.at(x, y, c);
      if (f == 0.0f) ++zeros, f = std::numeric_limits<float>::infinity();
      else if (std::isfinite(f) && std::fabs(f) >= 1e29f) ++huge, f = std::numeric_limits<float>::infinity();
    }
  if (zeros + huge == 0) return {};
  v.hint = "write +inf in the distance channel where no surface is: the file has " + std::to_string(zeros) + " pixels of 0 and " +
           std::to_string(huge) + " of 1e29 or more";
  return {v};
}

// Pixel centres half a pixel off: at integer raster coordinates (as
// Direct3D 9 and many hand-written ray generators put them), or at x + 1.
std::vector<SlipVariant> half_pixel(const SlipInput& in) {
  SlipVariant lo{"sample at pixel centres (x + 0.5, y + 0.5): the file's are at integer coordinates (x, y), half a pixel up and left",
                 in.file, in.conventions, -1};
  SlipVariant hi{"sample at pixel centres (x + 0.5, y + 0.5): the file's are at (x + 1, y + 1), half a pixel down and right", in.file,
                 in.conventions, 1};
  return {lo, hi};
}

// Colour that is straight (not multiplied by alpha), or the particles
// without the opaque scene behind them: sbv's R G B are the particles'
// radiance plus the transmittance times the surface's (docs/checking-a-renderer.md).
std::vector<SlipVariant> premultiplied(const SlipInput& in) {
  const ChannelImage& file = in.file;
  if (!in.radiance) return {};
  const std::string r = source_of(file, in.conventions, "R"), g = source_of(file, in.conventions, "G"), b = source_of(file, in.conventions, "B");
  const std::string a = source_of(file, in.conventions, "A"), t = source_of(file, in.conventions, "transmittance");
  if (r.empty() || g.empty() || b.empty() || (a.empty() && t.empty())) return {};
  const ChannelImage& surface = in.surface();
  if (surface.width != file.width || surface.height != file.height) return {};
  const int rgb[3] = {file.channel(r), file.channel(g), file.channel(b)};
  const int srgb[3] = {surface.channel("R"), surface.channel("G"), surface.channel("B")};
  SlipVariant straight{"write R G B premultiplied by A and over the opaque scene (R G B x A + (1 - A) x surface): they are straight colour",
                       file, in.conventions};
  SlipVariant alone{"composite R G B over the opaque scene (R G B + (1 - A) x surface): they hold the particles alone", file, in.conventions};
  const int ca = a.empty() ? file.channel(t) : file.channel(a);  // A, or transmittance (alpha = 1 - T)
  bool any_surface = false;
  for (int y = 0; y < file.height; ++y) {
    const int top = in.conventions.flip_y ? file.height - 1 - y : y;  // the surface's row of file row y
    for (int x = 0; x < file.width; ++x) {
      const double alpha = a.empty() ? 1.0 - file.at(x, y, ca) : file.at(x, y, ca);
      for (int c = 0; c < 3; ++c) {
        const double s = surface.at(x, top, srgb[c]), v = file.at(x, y, rgb[c]);
        any_surface |= s != 0.0;
        straight.image.at(x, y, rgb[c]) = float(v * alpha + (1.0 - alpha) * s);
        alone.image.at(x, y, rgb[c]) = float(v + (1.0 - alpha) * s);
      }
    }
  }
  if (!any_surface) return {straight};  // nothing behind the particles: "alone" is the file itself
  return {straight, alone};
}

}  // namespace

const std::vector<CheckSlip>& check_slips() {
  static const std::vector<CheckSlip> rows = {
      {"flip-y", "rows in the other order (OpenGL reads bottom-up)", flipped_rows},
      {"depth", "another depth encoding: view z, OpenGL or zero-to-one NDC, reversed Z", other_depth},
      {"sky", "no surface written as 0 or 1e30 instead of +inf", finite_sky},
      {"half-pixel", "pixel centres at integer coordinates (or at x + 1) instead of x + 0.5", half_pixel},
      {"premultiplied", "straight instead of premultiplied colour, or the particles without the opaque scene (--radiance)", premultiplied},
  };
  return rows;
}

namespace {

// The per-pixel gates that fail on one frame's metrics, and how far
// beyond their bounds they are (the sum of value / bound).
struct Verdict {
  int failed = 0;
  double excess = 0.0;
};
Verdict gate_frame(const nlohmann::json& pixel, double time, const ThresholdsFile& thresholds) {
  ThresholdsFile t = thresholds;
  t.thresholds.erase(std::remove_if(t.thresholds.begin(), t.thresholds.end(), [](const Threshold& th) { return th.metric.rfind("pixel.", 0) != 0; }),
                     t.thresholds.end());
  const nlohmann::json results = {{"metrics", {"pixel"}}, {"times", {time}},
                                  {"results", {{"candidate", {{"frames", {{{"time", time}, {"pixel", pixel}}}}}}}}};
  Verdict v;
  for (const auto& g : evaluate_gates(results, t)) {
    if (g.value("status", "") != "failed") continue;
    ++v.failed;
    const double value = g.contains("value") && g["value"].is_number() ? g["value"].get<double>() : 1e30;
    const double bound = g.contains("bound") && g["bound"].is_number() ? std::fabs(g["bound"].get<double>()) : 0.0;
    v.excess += std::min(1e30, value / std::max(bound, 1e-30));
  }
  return v;
}

}  // namespace

nlohmann::json diagnose_check(const Scene& scene, const CheckOptions& opt, const ChannelImage& reference, const ThresholdsFile& thresholds,
                              const ChannelImage* candidate) {
  const std::string file = check_candidate_name(opt, 0);
  const ChannelImage read = candidate ? ChannelImage{} : check_candidate(opt, 0);
  const ChannelImage& raw = candidate ? *candidate : read;
  const double t = opt.times.front();
  const View view = make_view(scene, opt.camera, t, raw.width, raw.height);
  // The references a variant may need, each rendered once when first asked.
  std::map<int, ChannelImage> shifted;
  auto reference_at = [&](int half_pixels) -> const ChannelImage& {
    if (half_pixels == 0) return reference;
    auto it = shifted.find(half_pixels);
    if (it == shifted.end()) it = shifted.emplace(half_pixels, check_reference(scene, opt, t, raw.width, raw.height, half_pixels)).first;
    return it->second;
  };
  ChannelImage surface;
  const SlipInput input{raw, opt.conventions, opt.radiance, [&]() -> const ChannelImage& {
                          if (surface.data.empty()) {
                            Scene opaque = scene;
                            opaque.particles.clear();
                            surface = check_reference(opaque, opt, t, raw.width, raw.height);
                          }
                          return surface;
                        }};
  auto measure = [&](const ChannelImage& img, const CandidateConventions& conv, int half_pixels) {
    const Candidate c = adapt_candidate(img, file, conv, view);
    return gate_frame(candidate_metrics(c.image, reference_at(half_pixels), file, opt.radiance, opt.fraction), t, thresholds);
  };
  const Verdict before = measure(raw, opt.conventions, 0);
  nlohmann::json out = nlohmann::json::array();
  if (before.failed == 0) return out;
  for (const CheckSlip& slip : check_slips()) {
    for (const SlipVariant& v : slip.variants(input)) {
      Verdict after;
      try {
        after = measure(v.image, v.conventions, v.half_pixels);
      } catch (const Error&) {
        continue;  // a variant the file cannot be read as
      }
      // It explains the failure: every gate holds, or the excess over the
      // bounds shrinks fourfold.
      if (after.failed == 0 || (after.failed <= before.failed && after.excess * 4 <= before.excess))
        out.push_back({{"slip", slip.name}, {"hint", v.hint}, {"failed_before", before.failed}, {"failed_after", after.failed},
                       {"would_pass", after.failed == 0}, {"excess", after.excess}});
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const nlohmann::json& a, const nlohmann::json& b) {
    return std::make_pair(a["failed_after"].get<int>(), a["excess"].get<double>()) < std::make_pair(b["failed_after"].get<int>(), b["excess"].get<double>());
  });
  for (auto& d : out) d.erase("excess");
  return out;
}

}  // namespace sbv
