// What several subcommands share: the view options, list and frame
// parsing, memory checks, previews and provenance, the heatmaps, and the
// end of a gated run (results.json, report.html, JUnit).
#pragma once

#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <sbv/app/gates.h>
#include "command.h"
#include <sbv/io/heatmap.h>
#include <sbv/io/image_io.h>
#include <sbv/scene/scene.h>
#include <sbv/splat/splat.h>
#include <sbv/util/error.h>
#include <sbv/util/plane.h>
#include <sbv/util/run_limits.h>
#include <sbv/util/table.h>

namespace sbv::cli {

// CLI11 check: a finite number (NaN and infinities are refused).
extern const CLI::Validator kFinite;

// Refuses, before any work, a run whose estimated peak memory exceeds the
// limit (docs/bad-input.md); `option` is the one to lower.
void check_memory(const Context& ctx, double bytes, const std::string& option, const std::string& what);
// The scene's share of a run's memory: its particles and triangles, once
// for each of `renders` renderers holding them.
void check_scene_memory(const Context& ctx, const Scene& scene, double image_bytes, double renders, const std::string& what);

struct ViewArgs {
  std::string scene;
  std::string camera;
  double time = 0.0;
  std::string size;  // empty: 512 rows, width from the camera's aspect
};
// Scene, camera and time; --size unless the image size comes from elsewhere.
void add_view_options(CLI::App& cmd, ViewArgs* a, bool with_size = true);

struct ResolvedView {
  int camera = 0;
  int width = 0;
  int height = 0;
};
inline double pixels(const ResolvedView& rv) { return double(rv.width) * double(rv.height); }
// The camera and size; no --size: `rows` rows, width from the aspect.
ResolvedView resolve_view(const Scene& scene, const ViewArgs& a, int rows = 512);

// Parses "WxH" (digits only, 1 to 65536 a side); throws naming --size.
void parse_size(const std::string& s, int* w, int* h);
// Parses A:B:STEP into the times A, A+STEP, ... <= B (at most 100000).
std::vector<double> parse_frames(const std::string& s);
// The items of a list separated by `sep`: the non-empty ones, or with
// `keep_empty` every one (so that "1,,2" can be refused).
std::vector<std::string> split_list(const std::string& s, char sep = ',', bool keep_empty = false);

// A comma-separated option's items, each one of `names` (mapped to its
// value); throws sbv::Error naming the option.
template <class T>
std::vector<T> list_option(const std::string& text, const std::string& option, const std::vector<std::pair<std::string, T>>& names) {
  std::vector<T> out;
  for (const std::string& item : split_list(text)) {
    bool found = false;
    for (const auto& [n, v] : names)
      if (item == n) out.push_back(v), found = true;
    if (!found) {
      std::string expected;
      for (const auto& nv : names) expected += (expected.empty() ? "" : ", ") + nv.first;
      throw Error({"", option}, "unknown value \"" + item + "\"; expected a comma-separated list of " + expected);
    }
  }
  if (out.empty()) throw Error({"", option}, "expected at least one value");
  return out;
}

// The renderer's options shared by `render` and `validate`.
void add_splat_options(CLI::App& cmd, SplatSettings* s);
// The density models' and depth conventions' tables for --help.
std::string density_help();
std::string depth_help();

// A fraction of rows done as percent events of `printer`.
std::function<void(double)> percent_progress(ProgressPrinter* printer);
// Writes img's R G B as an sRGB PNG; without them, its opacity in grey.
void write_preview(const std::string& path, const ChannelImage& img);
// values.js beside report.html: the first frame's alpha of the reference
// and of each render, float32 little-endian in base64, which the report's
// image viewer reads to show the values under the pointer, and their
// linear radiance for its exposure control. Alpha is left out above
// kViewerValuesMax floats in all, radiance above it with alpha (the viewer
// then says so).
constexpr size_t kViewerValuesMax = size_t(1) << 21;  // 8 MiB of float32
// Pictures of one frame (or frame pair) of a method's run that validate
// writes beside its others and merge copies from the shard holding that
// frame: results.<method>.<group>.pictures, the frame located by
// <group>.<locator>, the names sbv's own (never read from a results file).
struct HeldPictures {
  const char* group;
  const char* locator;
  nlohmann::json (*names)(const std::string& method);
};
const std::vector<HeldPictures>& held_pictures();
// The worst popping pair's alpha, both frames (popping.where).
nlohmann::json popping_pictures(const std::string& method);
// The |alpha error| of the frame with the largest alpha RMSE, on its own
// scale (pixel.worst_frame).
nlohmann::json worst_frame_pictures(const std::string& method);
void write_viewer_values(const std::string& out, const ChannelImage& reference, const std::map<std::string, const ChannelImage*>& renders);
// Provenance of an image sbv writes: the view's matrices, scene, camera,
// time, version, build id, the scene's content hash and the options.
ExrProvenance provenance(const Context& ctx, const Scene& scene, const std::string& scene_hash, int camera, double t, int width,
                         int height);

// The heatmaps' scales (docs/design.md, "The report"). |alpha error| is
// on a log scale over 4 decades below the largest error, inferno: each
// method on its own scale (alpha_error.png; the first frame's largest
// error) and every method on one shared scale (the largest over all
// methods; alpha_error_shared.png where it differs), so that both the
// shape of each method's error and the colours across methods compare.
// HDR-FLIP is linear over [0, 1], magma (as NVIDIA's tool shows it).
struct HeatScales {
  HeatScale alpha{1e-6, 4};
  HeatScale flip{1.0, 0};
  std::map<std::string, HeatScale> alpha_by_method;
};
double max_abs_alpha_error(const ChannelImage& error);
// A method's own |alpha error| scale, and the shared scale widened by it.
HeatScale own_alpha_scale(const ChannelImage& error);
void add_alpha_scale(HeatScales* s, const std::string& method, const ChannelImage& error);
// Writes the colour bars beside results.json; returns what results.json
// records of the scales ("heatmaps").
nlohmann::json write_heat_legends(const std::string& out, const HeatScales& s, bool flip);
// |alpha error| of `error` (channel A_error) on its own scale (own_alpha_scale).
void write_own_alpha_heatmap(const std::string& path, const ChannelImage& error);
// One method's (or a candidate's) pictures: render.exr/.png, error.exr,
// alpha_error.png on the method's own scale (alpha_error_shared.png on the
// shared one where they differ) and flip.png.
void write_method_images(const std::string& dir, const std::string& method, const ChannelImage& render, ChannelImage error,
                         const ExrProvenance& prov, const HeatScales& scales, const Plane<float>& flip = {});

// A thresholds file checked against what the run can gate on, before any
// work; no file: no gates.
ThresholdsFile thresholds_of(const std::string& path, const GateCatalog& catalog);
// --gate (repeatable): quick gates on the command line, added to the
// thresholds file's (parse_gate).
void add_gate_option(CLI::App& cmd, std::vector<std::string>* gates);
ThresholdsFile with_gates(ThresholdsFile t, const std::vector<std::string>& gates, const GateCatalog& catalog);

// A run's results.json: `path` itself, or results.json in the --out folder it names.
std::string results_file(const std::string& path);

// How a gated run reports: --junit, --summary, --csv, --embed, --json.
struct ReportArgs {
  std::string junit;
  std::string summary;  // markdown
  std::string csv;
  bool embed = false;
  bool json = false;
};
// --junit, --summary and --csv: the gates for CI tools, as files beside
// the output folder; report_files() lists them for Outputs::files.
void add_report_files(CLI::App& cmd, ReportArgs* report);
std::vector<std::pair<std::string, std::string>> report_files(const ReportArgs& report);
// Writes results.json (last, atomically), report.html and, with --junit,
// --summary or --csv, those files; prints failures, warnings and the gate summary. failure if a
// gate failed; warning if one warned or the run differs from the one the
// thresholds were set for.
Outcome finish_run(const Context& ctx, nlohmann::json results, const ThresholdsFile& thresholds, const std::string& out,
                   const std::string& shown, const ReportArgs& report);
// The console summary: one row per method, the metric groups' columns.
void print_summary(const nlohmann::json& results, const std::vector<SplatMethod>& methods, std::FILE* text);

}  // namespace sbv::cli
