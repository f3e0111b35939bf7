#include <sbv/app/validation.h>
#include <sbv/app/pipeline.h>

#include <sbv/app/timing.h>

#include <sbv/io/image_io.h>
#include <sbv/splat/budget.h>
#include <sbv/trace/reference.h>
#include <sbv/util/atomic_file.h>
#include <sbv/util/error.h>
#include <sbv/scene/gltf_safety.h>
#include <sbv/util/hash.h>
#include <sbv/util/json_read.h>
#include <sbv/util/json_path.h>
#include <sbv/util/table.h>
#include <sbv/util/version.h>

#include <tbb/parallel_for.h>

#include <chrono>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <mutex>
#include <optional>
#include <set>

namespace sbv {


ChannelImage error_image(const ChannelImage& m, const ChannelImage& ref) {
  ChannelImage e;
  e.width = m.width;
  e.height = m.height;
  e.names = {"A_error", "tau_error", "radiance_error"};
  e.data.assign(size_t(m.width) * size_t(m.height) * 3, 0.0f);
  const int ma = m.channel("A"), ra = ref.channel("A"), mt = m.channel("tau"), rt = ref.channel("tau");
  const bool rgb = m.channel("R") >= 0;
  const Plane<double> rad = rgb ? radiance_error(m, ref) : Plane<double>();
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      float* o = &e.at(x, y, 0);
      o[0] = ma >= 0 ? m.at(x, y, ma) - ref.at(x, y, ra) : 0.0f;
      o[1] = mt >= 0 ? m.at(x, y, mt) - ref.at(x, y, rt) : 0.0f;
      o[2] = rgb ? float(rad(x, y)) : 0.0f;
    }
  return e;
}

nlohmann::json pixel_stats_json(const Plane<double>& errors, const std::string& path,
                                const std::map<std::string, std::set<double>>& fraction) {
  nlohmann::json j = to_json(error_stats(errors));
  const auto it = fraction.find(path);
  if (it == fraction.end()) return j;
  j["above"] = nlohmann::json::array();
  for (double eps : it->second) {
    uint64_t n = 0;
    for (double e : errors.data) n += !(e <= eps);  // NaN and Inf count as above
    j["above"].push_back({{"epsilon", eps}, {"pixels", n}, {"percent", errors.size() ? 100.0 * double(n) / double(errors.size()) : 0.0}});
  }
  return j;
}

nlohmann::json pixel_metrics(const ChannelImage& a, const ChannelImage& ref, bool radiance,
                             const std::map<std::string, std::set<double>>& fraction) {
  nlohmann::json px;
  px["alpha"] = pixel_stats_json(channel_error(a, "A", ref, "A"), "pixel.alpha", fraction);
  px["transmittance"] = pixel_stats_json(channel_error(a, "transmittance", ref, "transmittance"), "pixel.transmittance", fraction);
  if (a.channel("tau") >= 0) px["tau"] = pixel_stats_json(channel_error(a, "tau", ref, "tau"), "pixel.tau", fraction);
  if (radiance && a.channel("R") >= 0 && a.channel("G") >= 0 && a.channel("B") >= 0) {
    const Plane<double> re = radiance_error(a, ref);
    px["radiance"] = pixel_stats_json(re, "pixel.radiance", fraction);
    const double rmse = px["radiance"]["rmse"].get<double>();
    px["radiance"]["psnr"] = std::isfinite(psnr(rmse)) ? nlohmann::json(psnr(rmse)) : nlohmann::json(999.0);
  }
  if (a.channel("distance") >= 0) {
    Plane<double> rel = channel_error(a, "distance", ref, "distance");
    const int cd = ref.channel("distance");
    for (int y = 0; y < a.height; ++y)
      for (int x = 0; x < a.width; ++x) {
        const double d = ref.at(x, y, cd);
        if (std::isfinite(d) && d > 0) rel(x, y) /= d;
      }
    px["distance_rel"] = pixel_stats_json(rel, "pixel.distance_rel", fraction);
  }
  return px;
}

ChannelImage with_alpha_and_transmittance(const ChannelImage& c, const std::string& file) {
  const bool has_a = c.channel("A") >= 0, has_t = c.channel("transmittance") >= 0;
  if (!has_a && !has_t) throw Error({file, "channels"}, "the candidate needs an A or a transmittance channel");
  ChannelImage a = c;
  if (!has_a || !has_t) {
    a.names.push_back(has_a ? "transmittance" : "A");
    const int src = has_a ? c.channel("A") : c.channel("transmittance");
    const size_t n0 = c.names.size();
    a.data.assign(size_t(c.width) * size_t(c.height) * (n0 + 1), 0.0f);
    for (size_t p = 0; p < size_t(c.width) * size_t(c.height); ++p) {
      for (size_t k = 0; k < n0; ++k) a.data[p * (n0 + 1) + k] = c.data[p * n0 + k];
      a.data[p * (n0 + 1) + n0] = 1.0f - c.data[p * n0 + size_t(src)];
    }
  }
  return a;
}

nlohmann::json candidate_metrics(const ChannelImage& c, const ChannelImage& ref, const std::string& file, bool radiance,
                                 const std::map<std::string, std::set<double>>& fraction) {
  // A renderer's NaN or Inf is an error of the render, not bad input: it
  // is counted by the statistics (nonfinite) and fails their gates.
  return pixel_metrics(with_alpha_and_transmittance(c, file), ref, radiance, fraction);
}


// The metric groups' table: one file each in app/groups/, one row here.
const MetricGroup& pixel_group();
const MetricGroup& fragment_group();
const MetricGroup& coverage_group();
const MetricGroup& budget_group();
const MetricGroup& clipping_group();
const MetricGroup& popping_group();
const MetricGroup& flip_group();

namespace {

const std::vector<MetricGroup>& table() {
  static const std::vector<MetricGroup> kMetricGroups = {pixel_group(), fragment_group(), coverage_group(), budget_group(), clipping_group(), popping_group(), flip_group()};
  return kMetricGroups;
}

// The metric groups of a run, in table order.
std::vector<const MetricGroup*> groups_of(const ValidateOptions& opt) {
  std::vector<const MetricGroup*> g;
  for (const MetricGroup& m : opt.groups ? *opt.groups : table())
    if ((opt.metrics.empty() || opt.metrics.count(m.name)) && opt.times.size() >= size_t(m.min_frames)) g.push_back(&m);
  return g;
}

// ---- the pipeline's stages --------------------------------------------------

// The times a run measures and reports: all but the warm-up frames.
std::vector<double> owned_times(const ValidateOptions& opt) {
  return std::vector<double>(opt.times.begin() + ptrdiff_t(std::min(opt.warmup, opt.times.size())), opt.times.end());
}

nlohmann::json run_header(const Scene& scene, const ValidateOptions& opt, const std::vector<const MetricGroup*>& groups) {
  nlohmann::json res;
  res["schema"] = "sbv-results/1";
  res["scene"] = scene.path;
  res["camera"] = scene.cameras[size_t(opt.camera)].name;
  res["size"] = {opt.width, opt.height};
  res["times"] = owned_times(opt);
  res["density"] = to_string(opt.density);
  res["particle_scale"] = opt.base.particle_scale;
  res["options"] = options_json(scene, opt);
  res["metrics"] = nlohmann::json::array();
  for (const MetricGroup* g : groups) res["metrics"].push_back(g->name);
  return res;
}

// The file of a reference frame in a cache folder, by its key.
std::string cache_file(const ReferenceCache& c, const std::string& key, const char* ext) {
  return c.dir + "/" + fnv1a_hex(key) + ext;
}

// A cached EXR with exactly the reference's channels, put back in their
// order (EXR files keep channels sorted by name). Nothing where the key
// file is missing or holds another key (a hash collision); an entry whose
// EXR does not carry this key, this scene hash and this build in its own
// header, or lacks a channel, is a miss noted in c.rejected. A key or
// image that is not a regular file is refused (read_input_file).
std::optional<ChannelImage> read_cached(ReferenceCache& c, const std::string& key, int width, int height) {
  const std::string key_path = cache_file(c, key, ".key"), exr_path = cache_file(c, key, ".exr");
  std::error_code ec;
  if (!std::filesystem::exists(std::filesystem::symlink_status(key_path, ec))) return std::nullopt;
  const std::string stored = read_input_file(key_path, 4096);
  if (stored != key) return std::nullopt;  // another key with the same hash
  auto reject = [&](const std::string& why) -> std::optional<ChannelImage> {
    c.rejected.push_back(exr_path + ": " + why);
    return std::nullopt;
  };
  if (!std::filesystem::exists(std::filesystem::symlink_status(exr_path, ec))) return reject("missing beside its key");
  const std::string quoted_key = "\"" + fnv1a_hex(key) + "\"";
  if (image_attribute(exr_path, "sbv:cache_key") != quoted_key) return reject("its header holds another key (not the image of this key)");
  if (image_attribute(exr_path, "sbv:scene_hash") != "\"" + c.scene_key + "\"") return reject("made from another scene");
  if (image_attribute(exr_path, "sbv:build") != "\"" + std::string(sbv_build_id()) + "\"") return reject("made by another sbv build");
  ChannelImage in;
  try {
    in = read_image(exr_path);
  } catch (const Error& e) {
    return reject(e.detail());
  }
  if (in.width != width || in.height != height) return reject("its size differs from the key's");
  const int n = kReferenceChannelCount;
  ChannelImage out;
  out.width = width;
  out.height = height;
  out.names.assign(kReferenceChannels, kReferenceChannels + n);
  std::vector<int> from;
  for (const std::string& name : out.names) {
    from.push_back(in.channel(name));
    if (from.back() < 0) return reject("no channel " + name);
  }
  out.data.resize(size_t(width) * size_t(height) * size_t(n));
  const size_t nin = in.names.size();
  for (size_t p = 0; p < size_t(width) * size_t(height); ++p)
    for (int k = 0; k < n; ++k) out.data[p * size_t(n) + size_t(k)] = in.data[p * nin + size_t(from[size_t(k)])];
  return out;
}

// The exact reference of frame t: from the run's cache (memory, then the
// folder) or rendered, and then kept there.
ChannelImage cached_reference(const Scene& scene, const ValidateOptions& opt, const ReferenceOptions& ro, double t) {
  ReferenceCache* c = opt.reference_cache;
  const std::pair<double, bool> mem_key{t, ro.blend};
  if (c && c->frames.count(mem_key)) return c->frames.at(mem_key);
  std::string key;
  if (c && !c->dir.empty()) {
    key = reference_cache_key(c->scene_key, opt.camera, t, opt.width, opt.height, ro.spp, ro.density, ro.blend);
    if (std::optional<ChannelImage> hit = read_cached(*c, key, opt.width, opt.height)) {
      ++c->hits;
      c->frames[mem_key] = *hit;
      return std::move(*hit);
    }
    ++c->misses;
  }
  ChannelImage ref = render_reference(scene, opt.camera, t, opt.width, opt.height, ro, nullptr);
  if (c) {
    if (!c->dir.empty()) {
      // The image first, then its key: a reader that finds the key finds
      // the whole image (each file is renamed into place), and the image
      // names its key, scene and build in its own header.
      ExrProvenance prov;
      prov.scene = scene.path;
      prov.time = t;
      prov.version = sbv_version();
      prov.build = sbv_build_id();
      prov.scene_hash = c->scene_key;
      prov.cache_key = fnv1a_hex(key);
      make_dirs(c->dir);
      write_exr(cache_file(*c, key, ".exr"), ref, &prov);
      write_file_atomic(cache_file(*c, key, ".key"), key);
    }
    c->frames[mem_key] = ref;
  }
  return ref;
}

// The reference's frames before, newest last: their LDR-FLIP sides (the
// reference's own frame-to-frame FLIP), radiance and times (the warped one).
struct ReferenceHistory {
  std::deque<FlipSide> sides;
  std::deque<Plane<vec3f>> radiance;
  std::deque<double> times;
};

// The exact reprojection to each frame before that the groups read, and
// the reference's warped LDR-FLIP there (FrameRef::reprojection).
void reproject_prepare(FrameRef& f, const std::vector<const MetricGroup*>& groups, const ReferenceHistory& h) {
  std::set<int> gaps;
  for (const MetricGroup* g : groups) gaps.insert(g->reprojected_gaps.begin(), g->reprojected_gaps.end());
  const Plane<vec3f> now = rgb_plane(f.ref);
  std::optional<FlipSide> side;
  for (int n : gaps) {
    if (int(h.times.size()) < n) continue;
    const size_t at = h.times.size() - size_t(n);
    const Reprojection& r = f.reprojection[n] = reproject(f.scene, f.opt.camera, f.t, h.times[at], f.opt.width, f.opt.height, f.exact());
    f.past_time[n] = h.times[at];
    if (!side) side = f.flip ? f.flip->ldr : flip_side(now, f.ppd);
    f.ref_warped_flip[n] = warped_ldr_flip(h.radiance[at], r, now, *side, f.ppd);
  }
}

// One frame's exact reference with what the groups share, its pairs made
// in `store`; `history` holds the frames before and takes this one.
FrameRef reference_frame(const Scene& scene, const ValidateOptions& opt, const std::vector<const MetricGroup*>& groups,
                         const ReferenceOptions& ro, double t, bool owned, ReferenceHistory& history, FrameStorage& store) {
  FrameRef f(scene, opt, t, store);
  f.owned = owned;
  f.ref = cached_reference(scene, opt, ro, t);
  f.distance = channel_plane(f.ref, "distance");
  f.reference_stages["time"] = t;
  for (const MetricGroup* g : groups)
    if (g->prepare && (owned || g->history > 0)) g->prepare(f);
  f.ppd = pixels_per_degree(opt.flip_viewing);
  std::deque<FlipSide>& previous = history.sides;
  if (std::any_of(groups.begin(), groups.end(), [](const MetricGroup* g) { return std::string(g->name) == "flip"; })) {
    f.flip = flip_reference(rgb_plane(f.ref), f.ppd);
    for (int n : kTemporalGaps)
      if (int(previous.size()) >= n) f.ref_temporal_flip[n] = mean_of(ldr_flip(previous[previous.size() - size_t(n)], f.flip->ldr));
    previous.push_back(f.flip->ldr);
    if (previous.size() > 7) previous.pop_front();
  }
  // Warm-up frames are only ever the frames before.
  if (owned) reproject_prepare(f, groups, history);
  size_t keep = 0;
  for (const MetricGroup* g : groups)
    for (int n : g->reprojected_gaps) keep = std::max(keep, size_t(n));
  if (keep > 0) {
    history.radiance.push_back(rgb_plane(f.ref));
    history.times.push_back(t);
    while (history.radiance.size() > keep) history.radiance.pop_front(), history.times.pop_front();
  }
  return f;
}

// One method across the frames: its results so far and what it carries.
struct MethodRun {
  SplatOptions so;
  nlohmann::json results = {{"frames", nlohmann::json::array()}};
  MethodImages images;
  Sequence seq;
  double render_seconds = 0;
};

// One method on one frame: render, then each group's per-frame function.
void method_frame(const Scene& scene, const ValidateOptions& opt, const FrameRef& f, const std::vector<const MetricGroup*>& groups,
                  bool first, MethodRun& run, WorkspacePool& pool) {
  // A warm-up frame runs only the groups that carry state to later frames.
  std::vector<const MetricGroup*> run_groups;
  for (const MetricGroup* g : groups)
    if (f.owned || g->history > 0) run_groups.push_back(g);
  bool need_log = false;
  for (const MetricGroup* g : run_groups) need_log |= g->needs_fragment_log;
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_ptr<Workspace> ws = pool.take();
  MethodFrame m{scene, opt, f, run.so, {}, {}, ws->log, ws->renderer, {}, {}, {}, {}, {}};
  m.img = need_log ? m.renderer.render(scene, opt.camera, f.t, opt.width, opt.height, run.so, &m.stats, m.log)
                   : m.renderer.render(scene, opt.camera, f.t, opt.width, opt.height, run.so, &m.stats);
  run.render_seconds += seconds_since(t0);
  nlohmann::json fj = {{"time", f.t}, {"render_seconds", m.stats.seconds}, {"fragments", m.stats.fragments}};
  nlohmann::json seconds = nlohmann::json::object();
  for (const MetricGroup* g : run_groups) {
    const auto g0 = std::chrono::steady_clock::now();
    g->frame(m, run.seq, fj);
    seconds[g->name] = seconds_since(g0);
  }
  fj["metric_seconds"] = std::move(seconds);
  // The method's radiance of the frames before, as many as the groups read.
  size_t keep = 0;
  for (const MetricGroup* g : groups) keep = std::max(keep, size_t(g->history));
  if (keep > 0) {
    run.seq.past_radiance.push_back(rgb_plane(m.img));
    while (run.seq.past_radiance.size() > keep) run.seq.past_radiance.pop_front();
  }
  if (first) run.images = MethodImages{m.img, error_image(m.img, f.ref), std::move(m.flip_map)};
  if (f.owned) run.results["frames"].push_back(fj);
  pool.give(std::move(ws));
}

}  // namespace

const std::vector<MetricGroup>& metric_groups() { return table(); }

const MetricGroup* find_metric_group(const std::string& name) { return find_row(table(), name); }

nlohmann::ordered_json results_schema(nlohmann::ordered_json base, const std::vector<MetricGroup>& groups) {
  nlohmann::ordered_json& frame = base["definitions"]["frame"]["properties"];
  nlohmann::ordered_json& method = base["definitions"]["method"]["properties"];
  nlohmann::ordered_json& names = base["properties"]["metrics"]["items"]["enum"];
  for (const auto& n : names) {
    frame.erase(n.get<std::string>());
    method.erase(n.get<std::string>());
  }
  names = nlohmann::ordered_json::array();
  for (const MetricGroup& g : groups) {
    names.push_back(g.name);
    if (g.frame_schema) frame[g.name] = nlohmann::ordered_json::parse(g.frame_schema);
    if (g.method_schema) method[g.name] = nlohmann::ordered_json::parse(g.method_schema);
  }
  return base;
}

std::vector<std::string (*)(const nlohmann::json&)> report_sections(const std::vector<MetricGroup>& groups) {
  std::vector<std::string (*)(const nlohmann::json&)> s;
  for (const MetricGroup& g : groups)
    if (g.report) s.push_back(g.report);
  return s;
}

namespace {

const char* const kStatFields[] = {"count", "nan", "inf", "nonfinite", "mean", "rmse", "max", "p50", "p95", "p99"};

// The catalog of some groups' paths.
void add_group(GateCatalog& c, const MetricGroup& g) {
  std::set<std::string>& paths = c.paths[g.name];
  for (const char* st : g.stats) {
    for (const char* f : kStatFields) paths.insert(std::string(st) + "." + f);
    if (g.per_pixel) c.fraction_stats.insert(st);
  }
  for (const char* sc : g.scalars) paths.insert(sc);
}

}  // namespace

GateCatalog validate_gate_catalog(const std::vector<MetricGroup>& groups) {
  GateCatalog c;
  for (const SplatMethodInfo& m : splat_methods()) c.methods.insert(m.name);
  for (const MetricGroup& g : groups) add_group(c, g);
  // The reference's certified error bounds (results.json reference.bounds):
  // gates with "method": "reference".
  c.methods.insert("reference");
  for (const char* ch : {"distance", "tau", "A"})
    for (const char* f : {"max", "unbounded_pixels"}) c.paths["bounds"].insert(std::string("bounds.") + ch + "." + f);
  c.run_keys = {"size", "camera", "times", "methods", "metrics", "density", "particle_scale", "upsample", "distance_storage",
                "target_storage", "fade", "layers", "budget_scale"};
  return c;
}

GateCatalog check_gate_catalog() {
  GateCatalog c;
  c.methods = {"candidate"};
  add_group(c, *find_metric_group("pixel"));
  add_group(c, *find_metric_group("flip"));
  add_group(c, *find_metric_group("clipping"));
  c.paths["popping"] = {"popping.score"};
  c.run_keys = {"size", "camera", "times", "density", "spp", "depth", "flip_y", "radiance", "channels"};
  return c;
}

nlohmann::json options_json(const Scene& scene, const ValidateOptions& opt) {
  nlohmann::json methods = nlohmann::json::array(), metrics = nlohmann::json::array();
  for (SplatMethod m : opt.methods) methods.push_back(m->name);
  for (const MetricGroup* g : groups_of(opt)) metrics.push_back(g->name);
  return {{"size", {opt.width, opt.height}},
          {"camera", scene.cameras[size_t(opt.camera)].name},
          {"times", owned_times(opt)},
          {"methods", methods},
          {"metrics", metrics},
          {"density", opt.density->name},
          {"particle_scale", opt.base.particle_scale},
          {"upsample", to_string(opt.base.upsample)},
          {"distance_storage", opt.base.distance_half ? "float16" : "float32"},
          {"target_storage", opt.base.target_8bit ? "8bit" : opt.base.target_half ? "half" : "float"},
          {"fade", opt.base.soft_fade},
          {"layers", opt.base.separate_layers ? "separate" : "joint"},
          {"budget_scale", budget_scale(opt)}};
}

int budget_scale(const ValidateOptions& opt) {
  if (opt.budget_scale == 0) {
    int s = 1;
    while (s < 8 && (opt.height + s - 1) / s > kBudgetAutoRows) s *= 2;
    return s;
  }
  if (opt.budget_scale != 1 && opt.budget_scale != 2 && opt.budget_scale != 4 && opt.budget_scale != 8)
    throw Error({"", "budget_scale"}, "expected auto, 1, 2, 4 or 8; got " + std::to_string(opt.budget_scale));
  return opt.budget_scale;
}

TargetSize budget_size(const ValidateOptions& opt) { return particle_target_size(opt.width, opt.height, budget_scale(opt)); }

std::string metric_group_names() { return row_names(table()); }

std::set<std::string> metric_groups_named(const std::vector<std::string>& names) {
  std::set<std::string> out;
  for (const std::string& g : names) {
    if (!find_metric_group(g)) throw Error({"", "metrics"}, "unknown metric group \"" + g + "\"; expected " + metric_group_names());
    out.insert(g);
  }
  return out;
}

int metrics_history(const std::set<std::string>& metrics, const std::vector<MetricGroup>& groups) {
  int h = 0;
  for (const MetricGroup& g : groups)
    if (metrics.empty() || metrics.count(g.name)) h = std::max(h, g.history);
  return h;
}

ShardRange shard_range(size_t frames, int index, int count, int history) {
  if (count < 1 || index < 1 || index > count)
    throw Error({"", "shard"}, "expected K/N with 1 <= K <= N; got " + std::to_string(index) + "/" + std::to_string(count));
  if (size_t(count) > frames)
    throw Error({"", "shard"}, std::to_string(count) + " shards of " + std::to_string(frames) + " frame(s): at most one shard per frame");
  // Frames split as evenly as integers allow, the larger shards first.
  const size_t base = frames / size_t(count), extra = frames % size_t(count), k = size_t(index - 1);
  ShardRange r;
  r.first = k * base + std::min(k, extra);
  r.end = r.first + base + (k < extra ? 1 : 0);
  r.warmup = std::min(r.first, size_t(std::max(0, history)));
  return r;
}

std::string fnv1a_hex(const std::string& text) {
  Fnv1a h;
  h.add(text);
  return h.hex();
}

nlohmann::json scene_provenance(const std::string& path, const LoadLimits& limits) {
  // The scene file as the loader reads it, refused as the loader refuses it.
  const SceneFile file = read_scene_file(path, limits);
  preflight(file, limits);
  Fnv1a h;
  h.add(file.bytes.data(), file.bytes.size());
  nlohmann::json files = nlohmann::json::array();
  const char* json_begin = reinterpret_cast<const char*>(file.bytes.data()) + file.json_offset;
  const nlohmann::json j = parse_json(json_begin, file.json_size, path);
  for (const char* list : {"buffers", "images"}) {
    if (!j.contains(list) || !j[list].is_array()) continue;
    for (size_t i = 0; i < j[list].size(); ++i) {
      const nlohmann::json& item = j[list][i];
      if (!item.is_object() || !item.contains("uri") || !item["uri"].is_string()) continue;
      const std::string uri = item["uri"].get<std::string>();
      if (uri.rfind("data:", 0) == 0) continue;
      h.add(uri);
      // The file as the loader resolves and reads it (read_scene_resource).
      const std::string pointer = "/" + std::string(list) + "/" + std::to_string(i) + "/uri";
      const std::string rel = uri_decode(uri);
      const std::filesystem::path target =
          std::filesystem::path(rel).is_absolute() ? std::filesystem::path(rel) : std::filesystem::path(file.dir) / rel;
      std::vector<unsigned char> bytes;
      std::string why;
      if (!read_scene_resource(target.string(), file.dir, limits.allow_outside_uris, limits.max_file_bytes, &bytes, &why))
        throw Error({path, pointer}, why);
      h.add(bytes.data(), bytes.size());
      Fnv1a one;
      one.add(bytes.data(), bytes.size());
      files.push_back({{"pointer", pointer}, {"uri", uri}, {"bytes", bytes.size()}, {"hash", one.hex()}});
    }
  }
  return {{"file", path}, {"hash", h.hex()}, {"files", files}};
}

std::string scene_content_hash(const std::string& path, const LoadLimits& limits) {
  return scene_provenance(path, limits)["hash"].get<std::string>();
}

nlohmann::json file_provenance(const std::string& path, uint64_t max_bytes) {
  const std::string bytes = read_input_file(path, max_bytes);
  return {{"file", path}, {"hash", fnv1a_hex(bytes)}};
}

nlohmann::json run_provenance(const std::string& scene, const LoadLimits& limits, const std::string& thresholds,
                              const std::string& options) {
  nlohmann::json p = {{"build", sbv_build_id()},
                      {"scene", scene_provenance(scene, limits)},
                      {"options", {{"text", options}, {"hash", fnv1a_hex(options)}}}};
  p["thresholds"] = thresholds.empty() ? nlohmann::json(nullptr) : file_provenance(thresholds, JsonLimits{}.max_bytes);
  return p;
}

std::string reference_cache_key(const std::string& scene_key, int camera, double time, int width, int height, int spp,
                                DensityModel density, bool blend) {
  char b[512];
  std::snprintf(b, sizeof b, "sbv-reference/2 build=%s scene=%s camera=%d time=%.17g size=%dx%d spp=%d density=%s blend=%d\n",
                sbv_build_id(), scene_key.c_str(), camera, time, width, height, spp, density->name, blend ? 1 : 0);
  return b;
}

ValidateOutput run_validation(const Scene& scene, const ValidateOptions& opt) {
  const std::vector<const MetricGroup*> groups = groups_of(opt);
  ValidateOutput out;
  out.results = run_header(scene, opt, groups);
  ReferenceOptions ro;
  ro.density = opt.density;
  // Only the budget's compositing stage reads blend.*, at the budget's size.
  const TargetSize bs = budget_size(opt);
  ro.blend = (opt.metrics.empty() || opt.metrics.count("budget")) && bs.width == opt.width && bs.height == opt.height;
  std::vector<MethodRun> runs(opt.methods.size());
  for (size_t mi = 0; mi < runs.size(); ++mi) {
    runs[mi].so = opt.base;
    runs[mi].so.method = opt.methods[mi];
  }

  // Frames one at a time (memory does not grow with their number): the
  // exact reference once, then every method as a parallel task (renders
  // nest their own parallelism; results are kept by method index).
  nlohmann::json ref_frames = nlohmann::json::array();
  ReferenceHistory previous;  // the references' frames before
  WorkspacePool pool;
  FrameStorage store;  // one frame at a time
  // The wait of opt.on_pictures, called before the output leaves this
  // function, by return or by exception.
  struct PicturesWait {
    std::function<void()> wait;
    void finish() {
      if (wait) wait();
      wait = nullptr;
    }
    ~PicturesWait() { finish(); }
  } pictures;
  double ref_seconds = 0;
  // The largest certified error bound of each bound channel over every
  // measured frame (trace/bounds.h), and how many pixels had none (a
  // decision that rounding could flip).
  struct BoundMax {
    const char* channel;
    double max = 0.0;
    uint64_t unbounded = 0;
  } bound_max[] = {{"distance.bound"}, {"tau.bound"}, {"A.bound"}};
  double alpha_max = 0.0;  // the reference's largest alpha over the frames measured
  if (opt.warmup >= opt.times.size()) throw Error({"", "warmup"}, "every frame is a warm-up frame: nothing to measure");
  for (size_t fi = 0; fi < opt.times.size(); ++fi) {
    const bool owned = fi >= opt.warmup;
    char item[96];
    std::snprintf(item, sizeof item, "frame %zu/%zu, t = %.6g%s", fi + 1, opt.times.size(), opt.times[fi], owned ? "" : ", warm-up");
    if (opt.progress) opt.progress({fi, opt.times.size(), item, "reference"});
    const auto t0 = std::chrono::steady_clock::now();
    const FrameRef f = reference_frame(scene, opt, groups, ro, opt.times[fi], owned, previous, store);
    ref_seconds += seconds_since(t0);
    if (opt.progress) opt.progress({fi, opt.times.size(), item, "methods"});
    if (owned) {
      ref_frames.push_back(f.reference_stages);
      if (const int ca = f.ref.channel("A"); ca >= 0)
        for (size_t p = 0; p < size_t(f.ref.width) * size_t(f.ref.height); ++p)
          alpha_max = std::max(alpha_max, double(f.ref.data[p * f.ref.names.size() + size_t(ca)]));
      for (BoundMax& b : bound_max) {
        const int c = f.ref.channel(b.channel);
        if (c < 0) continue;
        for (size_t p = 0; p < size_t(f.ref.width) * size_t(f.ref.height); ++p) {
          const double v = f.ref.data[p * f.ref.names.size() + size_t(c)];
          if (std::isfinite(v)) b.max = std::max(b.max, v);
          else ++b.unbounded;
        }
      }
    }
    const bool first = fi == opt.warmup;  // the pictures are of the first frame measured
    if (first) out.reference = f.ref;
    tbb::parallel_for(size_t(0), runs.size(), [&](size_t mi) { method_frame(scene, opt, f, groups, first, runs[mi], pool); });
    if (owned)
      for (const MetricGroup* g : groups) {
        if (!g->across) continue;
        std::vector<Sequence*> seqs;
        std::vector<nlohmann::json*> frames;
        for (MethodRun& r : runs) seqs.push_back(&r.seq), frames.push_back(&r.results["frames"].back());
        g->across(f, seqs, frames);
      }
    if (first) {
      for (size_t mi = 0; mi < runs.size(); ++mi) out.images[opt.methods[mi]->name] = std::move(runs[mi].images);
      if (opt.on_pictures) pictures.wait = opt.on_pictures(out);
    }
  }
  pictures.finish();
  if (opt.progress) opt.progress({opt.times.size(), opt.times.size(), "", ""});
  out.results["reference"] = {{"seconds", ref_seconds}, {"frames", ref_frames}, {"alpha_max", alpha_max}};
  for (const BoundMax& b : bound_max)
    out.results["reference"]["bounds"][std::string(b.channel).substr(0, std::string(b.channel).find('.'))] = {
        {"max", b.max}, {"unbounded_pixels", b.unbounded}};
  if (const ReferenceCache* c = opt.reference_cache; c && !c->dir.empty())
    out.results["reference"]["cache"] = {{"hits", c->hits}, {"misses", c->misses}, {"rejected", c->rejected}};
  nlohmann::json per_method = nlohmann::json::object();
  for (size_t mi = 0; mi < runs.size(); ++mi) {
    for (const MetricGroup* g : groups)
      if (g->sequence) g->sequence(runs[mi].seq, runs[mi].results);
    runs[mi].results["render_seconds"] = runs[mi].render_seconds;
    if (runs[mi].seq.pop > 0 && runs[mi].seq.pop_before.width > 0)
      out.popping_pairs[opt.methods[mi]->name] = {std::move(runs[mi].seq.pop_before), std::move(runs[mi].seq.pop_after)};
    if (runs[mi].seq.worst_alpha_error.width > 0) out.worst_alpha_frames[opt.methods[mi]->name] = std::move(runs[mi].seq.worst_alpha_error);
    per_method[opt.methods[mi]->name] = std::move(runs[mi].results);
  }
  out.results["results"] = per_method;
  if (nlohmann::json w = run_warnings(out.results); !w.empty()) out.results["warnings"] = w;
  return out;
}

nlohmann::json run_warnings(const nlohmann::json& results) {
  nlohmann::json w = nlohmann::json::array();
  const nlohmann::json* a = json_at(results, "reference.alpha_max");
  if (a && a->is_number() && a->get<double>() <= 0.0)
    w.push_back("no particle is visible in any frame measured (the reference's alpha is 0 at every pixel): every method equals the "
                "reference, and its errors of 0 say nothing about splatting");
  return w;
}

}  // namespace sbv
