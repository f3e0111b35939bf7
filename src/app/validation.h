// The validation pipeline behind `sbv validate` and `sbv check`: the exact
// reference once per camera and time, shared by every method; each method
// rendered and measured; the error budget; clipping and popping; results
// as JSON (schema "sbv-results/1", docs/commands.md) and error images.
#pragma once

#include <sbv/util/api.h>

#include <sbv/metrics/flip.h>
#include <sbv/app/gates.h>
#include <sbv/metrics/metrics.h>
#include <sbv/scene/gltf_load.h>
#include <sbv/shade/volume.h>
#include <sbv/util/progress.h>

#include <functional>
#include <map>
#include <set>
#include <string>

namespace sbv {
SBV_API_BEGIN

struct FrameRef;     // one frame's exact reference and what methods share
struct MethodFrame;  // one method's render of one frame and what derives from it
struct Sequence;     // what a method carries from frame to frame

// A column of the console summary: a dotted path into a method's first
// frame, or into its method-level results.
struct ConsoleColumn {
  const char* label;
  const char* path;
  bool method_level;
};

// A metric group (`--metrics`): one row of the registry in validation.cpp.
struct MetricGroup {
  const char* name;
  const char* help;
  int min_frames;           // frames it needs (popping: 2)
  // Frames before a frame that its figures read (popping 1, temporal FLIP
  // 7): a shard starts this many frames early (ValidateOptions::warmup).
  int history;
  bool needs_fragment_log;  // renders record every fragment
  void (*prepare)(FrameRef&);                                  // per frame, shared by methods; may be nullptr
  void (*frame)(MethodFrame&, Sequence&, nlohmann::json& frame_results);  // per method and frame
  void (*sequence)(const Sequence&, nlohmann::json& method_results);      // after the last frame; may be nullptr
  // `sbv merge`: the group's method-level results of the whole run from the
  // shards' (each shard's method results, in frame order); `merged` holds
  // every frame already. nullptr: the group has only per-frame results.
  void (*merge)(const std::vector<const nlohmann::json*>& shards, nlohmann::json& merged);
  std::vector<ConsoleColumn> columns;
  // What gates may name: statistics (each with count nan inf nonfinite mean
  // rmse max p50 p95 p99) and plain numbers, as dotted paths.
  std::vector<const char*> stats;
  std::vector<const char*> scalars;
  bool per_pixel = false;  // its statistics are per pixel: fraction gates may use them
  // Its section of report.html, from the results alone (report/html_report.h);
  // nullptr: the summary table and the pictures show it.
  std::string (*report)(const nlohmann::json& results);
  // Its part of the results' JSON Schema: of a frame's and of a method's
  // results under its name (JSON text; nullptr: none). results_schema()
  // writes them into report/schemas/results.schema.json.
  const char* frame_schema;
  const char* method_schema;
  // After every method has run a measured frame: what takes all methods at
  // once (the per-pixel minimum of StopThePop's FLIP), their sequences and
  // that frame's results in method order. nullptr: none.
  void (*across)(const FrameRef&, const std::vector<Sequence*>&, const std::vector<nlohmann::json*>& frame_results) = nullptr;
  // Gaps n of the exact reprojection to the frame n before that its
  // figures read (FrameRef::reprojection).
  std::vector<int> reprojected_gaps = {};
};



// Every group, in table order (the order of results.json's "metrics").
// Each is one file in app/groups/ and one row of this table; a run may be
// given another table (ValidateOptions::groups), as a test adding a group
// of its own does.
const std::vector<MetricGroup>& metric_groups();
const MetricGroup* find_metric_group(const std::string& name);  // nullptr if unknown
// The results' JSON Schema with the groups' parts: `base` (the schema
// file) with each group's frame and method parts and the list of group
// names replaced by the rows' (ctest schemas.results_follow_rows keeps the
// file equal to what this makes of it).
nlohmann::ordered_json results_schema(nlohmann::ordered_json base, const std::vector<MetricGroup>& groups = metric_groups());
// The report sections of a table's groups, in table order.
std::vector<std::string (*)(const nlohmann::json&)> report_sections(const std::vector<MetricGroup>& groups = metric_groups());
std::string metric_group_names();                               // "pixel, fragment, ..."
// The groups named in `names`; throws sbv::Error at --metrics for a name that is none.
std::set<std::string> metric_groups_named(const std::vector<std::string>& names);

// What thresholds may name in a `validate` run: every method of the table
// and every group's paths; and in a `check` run: method "candidate" and
// the pixel group.
GateCatalog validate_gate_catalog(const std::vector<MetricGroup>& groups = metric_groups());
GateCatalog check_gate_catalog();

// The per-pixel error statistic of `errors` as JSON, with, for each
// epsilon requested for `path` (a fraction gate), the pixels whose error
// is above it or not finite: "above": [{"epsilon", "pixels", "percent"}].
nlohmann::json pixel_stats_json(const Plane<double>& errors, const std::string& path,
                                const std::map<std::string, std::set<double>>& fraction);

// Each frame's exact reference, kept for later runs over the same scene,
// camera, size and density model (`sbv pareto` validates one grid point of
// renderer options after another against the same references), and, with
// `dir`, on disk for other processes (`--reference-cache`): one EXR per
// frame under a key of everything the reference depends on
// (reference_cache_key), written atomically, so that concurrent jobs
// sharing the folder never read a half-written file.
struct ReferenceCache {
  std::map<std::pair<double, bool>, ChannelImage> frames;  // (time, with blend.* channels) -> reference
  std::string dir;        // empty: memory only
  std::string scene_key;  // scene_content_hash of the scene file and what it names
  uint64_t hits = 0, misses = 0;  // disk lookups (memory hits are not counted)
  // Entries found but not served (an EXR whose embedded key, scene hash or
  // build differs from its .key, a wrong size or channel set): each
  // "FILE: why", rendered again and overwritten; results.json lists them.
  std::vector<std::string> rejected;
};

// FNV-1a 64 of `text` as 16 hex digits (cache file names).
std::string fnv1a_hex(const std::string& text);

// A digest (16 hex digits, FNV-1a 64) of a glTF file's bytes and of every
// file its buffers and images name (data: URIs are inside the file), each
// read as the loader reads it under `limits` (inside the scene's folder
// unless allow_outside_uris, regular files, bounded). Throws sbv::Error
// (file and JSON pointer) where the loader would refuse the file.
std::string scene_content_hash(const std::string& gltf_path, const LoadLimits& limits = {});

// The same digest with what went into it: {"file", "hash", "files": [{"pointer",
// "uri", "bytes", "hash"}]} (results.json's provenance.scene).
nlohmann::json scene_provenance(const std::string& gltf_path, const LoadLimits& limits = {});

// {"file", "hash"} of an input file (a regular file of at most max_bytes).
nlohmann::json file_provenance(const std::string& path, uint64_t max_bytes);

// results.json's provenance: the build id, the scene's provenance, the
// thresholds file's (null without one) and the image options' text and
// hash (docs/commands.md, "Provenance").
nlohmann::json run_provenance(const std::string& scene, const LoadLimits& limits, const std::string& thresholds,
                              const std::string& options);

// The cache key text of one reference frame: sbv build id, scene hash,
// camera, time, size, spp, density model, blend channels.
std::string reference_cache_key(const std::string& scene_key, int camera, double time, int width, int height, int spp,
                                DensityModel density, bool blend);

// A contiguous part of a frame sequence: shard `index` (1-based) of
// `count` owns frames [first, end); it starts `warmup` frames earlier so
// that figures reading frames before (popping, temporal FLIP) are whole at
// its first frame. Throws sbv::Error on field "shard" when index is not in
// 1..count or count exceeds the frames.
struct ShardRange {
  size_t first = 0, end = 0, warmup = 0;
};
ShardRange shard_range(size_t frames, int index, int count, int history);

// The most history any of these metric groups needs (empty: all groups).
int metrics_history(const std::set<std::string>& metrics, const std::vector<MetricGroup>& groups = metric_groups());

struct ValidateOutput;

struct ValidateOptions {
  int camera = 0;
  std::vector<double> times{0.0};
  int width = 0, height = 0;
  std::vector<SplatMethod> methods;
  std::set<std::string> metrics;  // empty: all
  // The metric groups' table the run measures with (nullptr: metric_groups()).
  const std::vector<MetricGroup>* groups = nullptr;
  SplatOptions base;              // particle scale, storage, upsampling, fade (method is overridden)
  DensityModel density = density_model("article");
  ProgressFn progress;  // frames done of all, the frame, its stage (reference, methods)
  FlipViewing flip_viewing;  // the observer of the flip group (--ppd)
  // Fraction gates' per-pixel error thresholds (gates.h: fraction_requests).
  std::map<std::string, std::set<double>> fraction;
  // The budget group's renders at 1/S of the output (S = 1, 2, 4 or 8);
  // 0: the least S that gives at most kBudgetAutoRows rows (docs/budget.md).
  int budget_scale = 0;
  // Optional: references are taken from and added to it (the caller
  // keeps scene, camera, size and density the same across runs).
  ReferenceCache* reference_cache = nullptr;
  // The first `warmup` times only prime what later frames read (popping's
  // previous frame, temporal FLIP's past frames): they are rendered but not
  // measured or reported (a shard's overlap with the one before).
  size_t warmup = 0;
  // Optional: called once the first measured frame is done, with its
  // pictures (`reference` and `images` of the output; `results` not yet),
  // so that they can be written while the other frames are measured. It
  // returns a function that waits for that work to end, which
  // run_validation calls before it returns or throws: the pictures stay
  // valid until then. The wait must not throw.
  std::function<std::function<void()>(const ValidateOutput& pictures)> on_pictures;
};

// The budget's automatic scale renders at most this many rows.
constexpr int kBudgetAutoRows = 128;
// The budget's scale and size for these options (throws sbv::Error on
// field "budget_scale" for a scale other than 0, 1, 2, 4, 8).
int budget_scale(const ValidateOptions& opt);
TargetSize budget_size(const ValidateOptions& opt);

// The run's options as results.json records them ("options"): size,
// camera, times, methods, metrics, density, particle_scale, upsample,
// distance_storage, target_storage, fade, budget_scale.
nlohmann::json options_json(const Scene& scene, const ValidateOptions& opt);

// Per method, what people look at: the first frame's render and errors.
struct MethodImages {
  ChannelImage render;
  ChannelImage error;  // A_error (signed), tau_error (signed), radiance_error
  Plane<float> flip;   // HDR-FLIP of the radiance (metric group flip), else empty
};

struct ValidateOutput {
  nlohmann::json results;
  ChannelImage reference;  // first frame
  std::map<std::string, MethodImages> images;
  // Per method with a popping score above 0: the worst pair's coverage-exact
  // alpha (channel A only; earlier frame first), for the pictures of a
  // popping failure.
  std::map<std::string, std::pair<ChannelImage, ChannelImage>> popping_pairs;
  // Per method (metric group pixel): the signed alpha error (A_error) of
  // the frame with the largest alpha RMSE (results.<method>.pixel.worst_frame).
  std::map<std::string, ChannelImage> worst_alpha_frames;
};

ValidateOutput run_validation(const Scene& scene, const ValidateOptions& opt);

// What a reader of a run's results must know before trusting its numbers
// ("warnings" in results.json): today, that no particle was visible in
// any frame measured (reference.alpha_max is 0), so every method equals
// the reference and its zeros say nothing about splatting.
nlohmann::json run_warnings(const nlohmann::json& results);

// `c` with both A and transmittance (the missing one as 1 minus the
// other); throws sbv::Error naming `file` when it has neither.
ChannelImage with_alpha_and_transmittance(const ChannelImage& c, const std::string& file);

// Pixel metrics of any candidate image against a reference image of the
// same size, over the channels the candidate has (A or transmittance
// required; tau, distance optional; R G B only with `radiance`, since
// radiance can only match sbv's own shading model). Non-finite values are
// counted by the statistics, not refused. Throws sbv::Error (`file` names
// the candidate) when neither A nor transmittance is there.
nlohmann::json candidate_metrics(const ChannelImage& candidate, const ChannelImage& reference, const std::string& file,
                                 bool radiance = false, const std::map<std::string, std::set<double>>& fraction = {});

// The error image of m against ref: A_error, tau_error (m - ref), radiance_error.
ChannelImage error_image(const ChannelImage& m, const ChannelImage& ref);

SBV_API_END
}  // namespace sbv
