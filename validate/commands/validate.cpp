// sbv validate: every method rendered and measured against the exact reference (app/validation.h).
#include <filesystem>
#include <iostream>
#include <thread>

#include <sbv/app/validation.h>
#include "cli_common.h"
#include <sbv/util/json_read.h>
#include <sbv/util/run_limits.h>

namespace sbv::cli {
namespace {

struct Args {
  ViewArgs view;
  std::string frames;
  std::string methods;
  std::string thresholds;
  std::vector<std::string> gates;  // --gate
  std::string metrics;
  std::string density = "article";
  SplatSettings splat;  // particle scale, storage, upsampling, fade
  double ppd = 0;       // flip: pixels per degree (0: the papers' monitor)
  std::string budget_scale = "auto";
  std::string shard;            // K/N
  std::string reference_cache;  // folder
  std::string out;
  ReportArgs report;
};

class Validate final : public Command {
 public:
  void add_options(CLI::App& cmd) override {
    add_view_options(cmd, &a.view);
    cmd.add_option("--frames", a.frames, "Times START:END:STEP (seconds) instead of --time; popping needs two or more");
    cmd.add_option("--methods", a.methods, "Comma-separated methods (default all): " + sbv::splat_method_names());
    cmd.add_option("--thresholds", a.thresholds,
                   "Thresholds file (JSON, docs/commands.md, Thresholds); exit 2 if a bound is exceeded, 1 if only a warning bound is");
    add_gate_option(cmd, &a.gates);
    cmd.add_option("--metrics", a.metrics, "Comma-separated metric groups (default all): " + sbv::metric_group_names());
    cmd.add_option("--density", a.density, "Reference density model (default article): " + density_help());
    add_splat_options(cmd, &a.splat);
    cmd.add_option("--ppd", a.ppd, "flip: pixels per degree of the observer (default 67.02: a 0.7 m wide 3840-pixel monitor at 0.7 m)")
        ->check(kFinite & CLI::PositiveNumber);
    cmd.add_option("--budget-scale", a.budget_scale,
                   "budget: its renders at 1/S of the output: auto (default: the least S giving at most " +
                       std::to_string(sbv::kBudgetAutoRows) + " rows), 1, 2, 4 or 8");
    cmd.add_option("--shard", a.shard,
                   "Measure only shard K of N of the frames (K/N, 1-based, contiguous), starting as many frames early as popping "
                   "and temporal FLIP need; sbv merge joins the shards' results");
    cmd.add_option("--reference-cache", a.reference_cache,
                   "Folder of exact reference frames shared between runs and jobs: a frame found there is read, one missing is "
                   "rendered and added (keyed by scene content, camera, time, size, density, sbv version)");
    add_report_files(cmd, &a.report);
    cmd.add_flag("--embed", a.report.embed, "report.html with its images inlined: one self-contained file");
    cmd.add_flag("--json", a.report.json, "Print a JSON summary on stdout (outputs, gate summary, shard, reference cache hits and misses)");
    cmd.add_option("--out", a.out, "Output folder (created if missing)")->required();
  }
  Outputs outputs() const override { return {a.out, {a.view.scene, a.thresholds, a.reference_cache}, report_files(a.report)}; }
  Outcome run(const Context& ctx, const std::string& out) override {
    const sbv::ThresholdsFile thresholds = with_gates(thresholds_of(a.thresholds, sbv::validate_gate_catalog()), a.gates, sbv::validate_gate_catalog());
    sbv::ValidateOptions vo = options(thresholds);
    const sbv::Scene scene = sbv::load_gltf(a.view.scene, ctx.load_limits);
    const ResolvedView rv = resolve_view(scene, a.view);
    vo.camera = rv.camera;
    vo.width = rv.width;
    vo.height = rv.height;
    vo.times = a.frames.empty() ? std::vector<double>{a.view.time} : parse_frames(a.frames);
    const nlohmann::json shard = take_shard(&vo);
    // What the results come from, read once before the work: its scene hash
    // also keys the reference cache and goes into every EXR.
    const nlohmann::json run_prov = sbv::run_provenance(a.view.scene, ctx.load_limits, a.thresholds, ctx.image_options);
    const std::string scene_hash = run_prov["scene"]["hash"].get<std::string>();
    sbv::ReferenceCache cache;
    if (!a.reference_cache.empty()) {
      std::error_code ec;
      if (std::filesystem::exists(a.reference_cache, ec) && !std::filesystem::is_directory(a.reference_cache, ec))
        throw sbv::Error({"", "--reference-cache"}, "\"" + sbv::printable(a.reference_cache) + "\" exists and is not a folder");
      cache.dir = a.reference_cache;
      cache.scene_key = scene_hash;
      vo.reference_cache = &cache;
    }
    check_run_memory(ctx, scene, rv, vo);
    sbv::ProgressPrinter progress("validate", ctx.progress);
    vo.progress = progress.fn();
    const sbv::ExrProvenance prov = provenance(ctx, scene, scene_hash, vo.camera, vo.times[vo.warmup], vo.width, vo.height);
    // The pictures (all of the first measured frame) and error images on
    // shared scales, written by a thread of their own while the other frames
    // are measured (mostly waiting on the file system, which the frames do
    // not), then the results.
    HeatScales scales;
    bool flip = false;
    std::thread writer;
    std::exception_ptr write_error;
    vo.on_pictures = [&](const sbv::ValidateOutput& pics) -> std::function<void()> {
      for (const auto& [name, im] : pics.images) {
        add_alpha_scale(&scales, name, im.error);
        flip |= im.flip.size() > 0;
      }
      writer = std::thread([&, p = &pics] {
        try {
          sbv::write_exr(out + "/reference.exr", p->reference, &prov);
          write_preview(out + "/reference.png", p->reference);
          for (const auto& [name, im] : p->images)
            write_method_images(out + "/" + name, name, im.render, im.error, prov, scales, im.flip);
          std::map<std::string, const sbv::ChannelImage*> renders;
          for (const auto& [name, im] : p->images) renders[name] = &im.render;
          write_viewer_values(out, p->reference, renders);
        } catch (...) {
          write_error = std::current_exception();
        }
      });
      return [&] { writer.join(); };
    };
    const sbv::ValidateOutput vr = sbv::run_validation(scene, vo);
    if (write_error) std::rethrow_exception(write_error);
    nlohmann::json results = vr.results;
    // The worst popping pair of each method: its alpha in both frames (grey).
    for (const auto& [name, pair] : vr.popping_pairs) {
      const nlohmann::json pics = popping_pictures(name);
      write_preview(out + "/" + pics["before"].get<std::string>(), pair.first);
      write_preview(out + "/" + pics["after"].get<std::string>(), pair.second);
      results["results"][name]["popping"]["pictures"] = pics;
    }
    // With two or more frames, the worst frame's |alpha error| (the report's
    // per-frame curve links to it); a shard writes it for merge to pick.
    if (vo.times.size() - vo.warmup >= 2 || !shard.is_null())
      for (const auto& [name, error] : vr.worst_alpha_frames) {
        const nlohmann::json pics = worst_frame_pictures(name);
        write_own_alpha_heatmap(out + "/" + pics["alpha_error"].get<std::string>(), error);
        results["results"][name]["pixel"]["pictures"] = pics;
      }
    for (const std::string& r : cache.rejected)
      std::fprintf(stderr, "sbv: warning: --reference-cache: %s; rendered again and replaced\n", sbv::printable(r).c_str());
    results["heatmaps"] = write_heat_legends(out, scales, flip);
    if (!shard.is_null()) results["shard"] = shard;
    results["provenance"] = run_prov;
    print_summary(results, vo.methods, a.report.json ? stderr : stdout);
    return finish_run(ctx, results, thresholds, out, a.out, a.report);
  }

  // The run's options from the command line, before the scene is read.
  sbv::ValidateOptions options(const sbv::ThresholdsFile& thresholds) const {
    sbv::ValidateOptions vo;
    vo.fraction = sbv::fraction_requests(thresholds);
    vo.flip_viewing.ppd_override = a.ppd;
    if (a.budget_scale != "auto") {
      const std::string& b = a.budget_scale;
      if (b != "1" && b != "2" && b != "4" && b != "8")
        throw sbv::Error({"", "--budget-scale"}, "expected auto, 1, 2, 4 or 8; got \"" + b + "\"");
      vo.budget_scale = std::stoi(b);
    }
    SplatSettings base = a.splat;
    base.method = "spherical";
    vo.base = sbv::splat_options(base);
    vo.methods = sbv::splat_methods_named(split_list(a.methods));
    if (vo.methods.empty())
      for (const sbv::SplatMethodInfo& m : sbv::splat_methods()) vo.methods.push_back(&m);
    vo.metrics = sbv::metric_groups_named(split_list(a.metrics));
    vo.density = sbv::density_model(a.density);
    return vo;
  }

  // --shard K/N: shard K of N owns a contiguous run of the frames and
  // starts as many frames early as popping and temporal FLIP read back
  // (warm-up frames, rendered, not reported): merged shards equal the whole
  // run. Narrows vo's times; returns results.json's "shard" (null without).
  nlohmann::json take_shard(sbv::ValidateOptions* vo_out) const {
    sbv::ValidateOptions& vo = *vo_out;
    nlohmann::json shard = nullptr;
    if (!a.shard.empty()) {
      int k = 0, n = 0;
      char extra = 0;
      if (std::sscanf(a.shard.c_str(), "%d/%d%c", &k, &n, &extra) != 2)
        throw sbv::Error({"", "--shard"}, "expected K/N (shard K of N, 1-based), got \"" + a.shard + "\"");
      const sbv::ShardRange r = sbv::shard_range(vo.times.size(), k, n, sbv::metrics_history(vo.metrics));
      std::vector<double> warm(vo.times.begin() + ptrdiff_t(r.first - r.warmup), vo.times.begin() + ptrdiff_t(r.first));
      shard = {{"index", k},           {"count", n},           {"frames", {r.first, r.end}}, {"of_frames", vo.times.size()},
               {"warmup_times", warm}, {"all_times", vo.times}};
      vo.times = std::vector<double>(vo.times.begin() + ptrdiff_t(r.first - r.warmup), vo.times.begin() + ptrdiff_t(r.end));
      vo.warmup = r.warmup;
    }
    return shard;
  }

  // Frames are streamed: images cost per pixel and method once; each frame
  // adds only its results (about 64 KiB per method).
  static void check_run_memory(const Context& ctx, const sbv::Scene& scene, const ResolvedView& rv, const sbv::ValidateOptions& vo) {
    const double image_bytes = pixels(rv) * 1434.0 * double(vo.methods.size());
    const double results_bytes = 65536.0 * double(vo.times.size()) * double(vo.methods.size());
    check_memory(ctx, image_bytes + results_bytes, results_bytes > image_bytes ? "--frames" : "--size",
                 "validating " + std::to_string(vo.methods.size()) + " methods at " + std::to_string(rv.width) + "x" +
                     std::to_string(rv.height) + " over " + std::to_string(vo.times.size()) + " frame(s)");
    check_scene_memory(ctx, scene, image_bytes + results_bytes, double(vo.methods.size()) + 1.0,
                       "validating " + std::to_string(vo.methods.size()) + " methods");
  }

 private:
  Args a;
};

}  // namespace

std::unique_ptr<Command> make_validate() { return std::make_unique<Validate>(); }

}  // namespace sbv::cli
