// The slips `sbv check` tries when a gate fails (check.h: check_slips):
// each row one file, hint and variants; diagnose_check re-measures them.
#include "app/check.h"

#include "app/gates.h"
#include "io/image_io.h"
#include "scene/camera.h"
#include "util/error.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sbv {

namespace {

// The file's channel that holds contract channel `c` ("" if none).
std::string source_of(const ChannelImage& file, const CandidateConventions& conv, const char* c) {
  const auto it = conv.channels.find(c);
  const std::string name = it != conv.channels.end() ? it->second : c;
  return file.channel(name) >= 0 ? name : "";
}

std::vector<SlipVariant> flipped_rows(const ChannelImage& file, const CandidateConventions& conv) {
  SlipVariant v{conv.flip_y ? "without --flip-y: the rows are already top-down" : "--flip-y: the rows are bottom-up (OpenGL read-back order)",
                file, conv};
  v.conventions.flip_y = !conv.flip_y;
  return {v};
}

std::vector<SlipVariant> other_depth(const ChannelImage& file, const CandidateConventions& conv) {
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
std::vector<SlipVariant> finite_sky(const ChannelImage& file, const CandidateConventions& conv) {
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

}  // namespace

const std::vector<CheckSlip>& check_slips() {
  static const std::vector<CheckSlip> rows = {
      {"flip-y", "rows in the other order (OpenGL reads bottom-up)", flipped_rows},
      {"depth", "another depth encoding: view z, OpenGL or zero-to-one NDC, reversed Z", other_depth},
      {"sky", "no surface written as 0 or 1e30 instead of +inf", finite_sky},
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

nlohmann::json diagnose_check(const Scene& scene, const CheckOptions& opt, const ChannelImage& reference, const ThresholdsFile& thresholds) {
  const std::string& file = opt.files.front();
  const ChannelImage raw = read_image(file);
  const View view = make_view(scene, opt.camera, opt.times.front(), raw.width, raw.height);
  auto measure = [&](const ChannelImage& img, const CandidateConventions& conv) {
    const Candidate c = adapt_candidate(img, file, conv, view);
    return gate_frame(candidate_metrics(c.image, reference, file, opt.radiance, opt.fraction), opt.times.front(), thresholds);
  };
  const Verdict before = measure(raw, opt.conventions);
  nlohmann::json out = nlohmann::json::array();
  if (before.failed == 0) return out;
  for (const CheckSlip& slip : check_slips()) {
    for (const SlipVariant& v : slip.variants(raw, opt.conventions)) {
      Verdict after;
      try {
        after = measure(v.image, v.conventions);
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
