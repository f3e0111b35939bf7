// `sbv check`: another renderer's EXRs against the exact reference, read
// in the conventions engines write (row order, depth encoding, channel
// names, multi-part files), one frame or a sequence (docs/checking-a-renderer.md).
#pragma once

#include <sbv/util/api.h>

#include <sbv/app/validation.h>

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace sbv {
SBV_API_BEGIN

// How a candidate's depth channel encodes the surface, one row each: the
// conversion to sbv's distance (Euclidean, along the pixel-centre ray)
// from the value, the view's near and far planes and the pixel's sec
// (|(sx, sy, 1)|, distance = view depth x sec).
struct DepthConvention {
  const char* name;
  const char* help;
  double (*view_depth)(double value, double znear, double zfar);  // +inf: no surface
  bool is_distance;  // the value is already the Euclidean distance
};
const std::vector<DepthConvention>& depth_conventions();
const DepthConvention* find_depth_convention(const std::string& name);
std::string depth_convention_names();
// The row named `name`; throws sbv::Error at --depth otherwise.
const DepthConvention* depth_convention(const std::string& name);

// The contract channels a candidate may have: A or transmittance, and
// optionally tau, distance, R G B.
extern const char* const kContractChannels[7];

struct CandidateConventions {
  bool flip_y = false;  // rows bottom-up (OpenGL read-back order)
  const DepthConvention* depth = nullptr;  // nullptr: euclidean
  std::map<std::string, std::string> channels;  // contract channel -> the file's channel
};

// A candidate in sbv's conventions: contract channels only, rows top-down,
// distance Euclidean; and the file's channels it did not use.
struct Candidate {
  ChannelImage image;
  std::vector<std::string> ignored;
};
Candidate adapt_candidate(const ChannelImage& file_image, const std::string& file, const CandidateConventions& conv, const View& view);

// The file of frame `index` for a candidate name: NAME itself, or NAME
// with its one printf-style integer conversion (%d, %4d, %04d) replaced.
// Throws sbv::Error for any other '%'.
std::string candidate_file(const std::string& pattern, int index);

struct CheckOptions {
  int camera = 0;
  std::vector<double> times{0.0};
  std::vector<std::string> files;  // one per time
  // Or the candidates in memory, one per time (files, if given, name them).
  std::vector<ChannelImage> images;
  CandidateConventions conventions;
  DensityModel density = density_model("article");
  int spp = 1;
  bool radiance = false;  // also R G B against sbv's own shading, and their FLIP
  FlipViewing flip_viewing;
  std::map<std::string, std::set<double>> fraction;
  // The gates run_check applies (results "gates", "gate_summary", "pass");
  // unset: default_check_thresholds(radiance).
  std::optional<ThresholdsFile> thresholds;
  // When a gate fails, results "diagnoses" (diagnose_check): up to three
  // more reference renders. Off by default; `sbv check` and sbv.check()
  // turn it on.
  bool diagnose = false;
};

struct CheckOutput {
  nlohmann::json results;  // schema sbv-results/1, method "candidate"
  ChannelImage reference;  // first frame
  ChannelImage candidate;  // first frame, adapted
  ChannelImage error;      // first frame
  Plane<float> flip;       // first frame's HDR-FLIP (with radiance), else empty
  bool passed = false;     // no gate failed
};

// The candidate's metrics against the exact reference, gated
// (opt.thresholds), with the usual slips tried when a gate fails and
// opt.diagnose.
CheckOutput run_check(const Scene& scene, const CheckOptions& opt);

// Frame i's candidate as a check reads it, and its name: opt.images[i]
// when given, else the file opt.files[i]. Throws sbv::Error when the
// counts do not match opt.times.
ChannelImage check_candidate(const CheckOptions& opt, size_t i);
std::string check_candidate_name(const CheckOptions& opt, size_t i);

// The exact reference a check compares frame `t` with, sampled at raster
// points (x + 0.5 + s/2, y + 0.5 + s/2): s = 0 at sbv's pixel centres;
// s = -1 or 1 at those of a renderer half a pixel off (centres at integer
// coordinates, or at x + 1). Off by half a pixel, it is a (W+1)x(H+1)
// render of the camera widened so that its centres fall on this view's
// integer raster points, cropped (docs/design.md, "Checking a renderer").
ChannelImage check_reference(const Scene& scene, const CheckOptions& opt, double t, int width, int height, int half_pixels = 0);

// The usual slips of a candidate, one row each (docs/checking-a-renderer.md): a way the file may differ from sbv's conventions, and how to
// read it with the slip undone. Each variant is the file and conventions
// with one slip undone, and the hint that names the fix.
// A variant may also say the file was sampled half a pixel off; it is
// then compared with check_reference(..., half_pixels).
struct SlipInput {
  const ChannelImage& file;
  const CandidateConventions& conventions;
  bool radiance;  // R G B are gated (--radiance)
  std::function<const ChannelImage&()> surface;  // the opaque scene alone (the reference without particles), rows top-down
};
struct SlipVariant {
  std::string hint;
  ChannelImage image;
  CandidateConventions conventions;
  int half_pixels = 0;  // -1, 0, 1: check_reference's
};
struct CheckSlip {
  const char* name;
  const char* help;
  std::vector<SlipVariant> (*variants)(const SlipInput& in);
};
const std::vector<CheckSlip>& check_slips();

// When a check's gates failed: the first frame re-read under every slip's
// variants and gated again with the same thresholds; one entry per
// variant that fixes what failed ({slip, hint, failed_before,
// failed_after, would_pass}), the best first. Empty for a candidate no
// slip explains. Per-pixel gates only (popping and FLIP need more frames
// or radiance).
// `candidate`: the first frame as read, where the caller has it (else it
// is read again).
nlohmann::json diagnose_check(const Scene& scene, const CheckOptions& opt, const ChannelImage& reference, const ThresholdsFile& thresholds,
                              const ChannelImage* candidate = nullptr);

// The gates of `sbv check` without a thresholds file (docs/checking-a-renderer.md): alpha and transmittance within 1e-3 everywhere, tau and
// distance where the candidate has them, radiance with `radiance`.
ThresholdsFile default_check_thresholds(bool radiance);

SBV_API_END
}  // namespace sbv
