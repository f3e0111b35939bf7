// sbv pareto: run time against error over a grid of configurations (app/pareto.h).
#include <sbv/app/pareto.h>

#include <iostream>

#include "cli_common.h"
#include "pareto_report.h"
#include <sbv/util/atomic_file.h>

namespace sbv::cli {
namespace {

struct Args {
  ViewArgs view;
  std::string frames;
  std::string methods;
  std::string scales = "1,2,4,8";
  std::string upsample = "bilinear,nearest-depth";
  std::string target_storage = "float,8bit";
  std::string distance_storage = "float32,float16";
  std::string measures;
  std::string density = "article";
  int repeats = 5;
  std::string out;
};

class Pareto final : public Command {
 public:
  void add_options(CLI::App& cmd) override {
    add_view_options(cmd, &a.view);
    cmd.get_option("--size")->description("Image size WIDTHxHEIGHT (default: 256 rows, width from the camera's aspect ratio)");
    cmd.add_option("--frames", a.frames, "Times START:END:STEP (seconds) instead of --time; popping needs two or more");
    cmd.add_option("--methods", a.methods, "Comma-separated methods (default all): " + sbv::splat_method_names());
    cmd.add_option("--scales", a.scales, "Particle target scales, comma-separated among 1, 2, 4, 8 (default 1,2,4,8)");
    cmd.add_option("--upsample", a.upsample, "Upsampling filters: bilinear, nearest-depth (default both)");
    cmd.add_option("--target-storage", a.target_storage, "Particle target storages: float, 8bit (default both)");
    cmd.add_option("--distance-storage", a.distance_storage, "Distance map storages: float32, float16 (default both)");
    cmd.add_option("--measures", a.measures,
                   "Error measures (default all the frames allow, but flip): " + sbv::row_help(sbv::pareto_measures()));
    cmd.add_option("--repeats", a.repeats, "Timed renders per configuration after one warm-up (default 5); the median is reported");
    cmd.add_option("--density", a.density, "Reference density model (default article): " + density_help());
    cmd.add_option("--out", a.out, "Output folder (created if missing)")->required();
  }
  Outputs outputs() const override { return {a.out, {a.view.scene}, {}}; }
  Outcome run(const Context& ctx, const std::string& out) override {
    sbv::ParetoOptions po;
    po.methods = sbv::splat_methods_named(split_list(a.methods));
    po.scales = list_option<int>(a.scales, "--scales", {{"1", 1}, {"2", 2}, {"4", 4}, {"8", 8}});
    po.upsample = list_option<sbv::Upsample>(a.upsample, "--upsample",
                                             {{"bilinear", sbv::Upsample::bilinear}, {"nearest-depth", sbv::Upsample::nearest_depth}});
    po.target_8bit = list_option<bool>(a.target_storage, "--target-storage", {{"float", false}, {"8bit", true}});
    po.distance_half = list_option<bool>(a.distance_storage, "--distance-storage", {{"float32", false}, {"float16", true}});
    po.measures = split_list(a.measures);
    for (const std::string& m : po.measures)
      if (!sbv::find_pareto_measure(m))
        throw sbv::Error({"", "--measures"}, "unknown measure \"" + m + "\"; expected " + sbv::pareto_measure_names());
    if (a.repeats < 1) throw sbv::Error({"", "--repeats"}, "expected at least 1");
    po.repeats = a.repeats;
    po.density = sbv::density_model(a.density);
    const sbv::Scene scene = sbv::load_gltf(a.view.scene, ctx.load_limits);
    ViewArgs view = a.view;
    const ResolvedView rv = [&] {
      if (!view.size.empty()) return resolve_view(scene, view);
      ResolvedView r;  // the sweep's default: 256 rows (docs/run-time-vs-error.md)
      r.camera = sbv::find_camera(scene, view.camera);
      sbv::default_image_size(scene.cameras[size_t(r.camera)], 256, &r.width, &r.height);
      return r;
    }();
    po.camera = rv.camera;
    po.width = rv.width;
    po.height = rv.height;
    po.times = a.frames.empty() ? std::vector<double>{a.view.time} : parse_frames(a.frames);
    const size_t methods = po.methods.empty() ? sbv::splat_methods().size() : po.methods.size();
    check_memory(ctx, pixels(rv) * 1434.0 * double(methods) + 65536.0 * double(po.times.size() * methods), "--size",
                 "the sweep at " + std::to_string(rv.width) + "x" + std::to_string(rv.height));
    sbv::ProgressPrinter progress("pareto", ctx.progress);
    po.progress = progress.fn();
    nlohmann::json j = sbv::run_pareto(scene, po);
    j["command_line"] = ctx.command_line;
    std::printf("%-40s %9s", "configuration", "ms");
    for (const auto& m : j["measures"]) std::printf(" %15s", m["name"].get<std::string>().c_str());
    std::printf("\n");
    for (size_t i = 0; i < j["points"].size(); ++i) {
      const auto& p = j["points"][i];
      std::printf("%-40s %9.2f", p["label"].get<std::string>().c_str(), 1e3 * p["seconds"]["median"].get<double>());
      for (const auto& m : j["measures"]) {
        const std::string name = m["name"];
        bool front = false;
        for (const auto& k : j["fronts"][name]) front |= k.get<size_t>() == i;
        const auto& e = p["errors"][name];
        char b[32] = "-";
        if (e.is_number()) std::snprintf(b, sizeof b, "%.4g%s", e.get<double>(), front ? " *" : "");
        std::printf(" %15s", b);
      }
      std::printf("\n");
    }
    for (const auto& m : j["measures"]) {
      const std::string name = m["name"];
      sbv::write_file_atomic(out + "/pareto_" + name + ".svg", sbv::pareto_svg(j, name));
    }
    sbv::write_file_atomic(out + "/pareto.html", sbv::pareto_html(j));
    sbv::write_file_atomic(out + "/pareto.json", j.dump(1) + "\n");
    std::printf("* on the Pareto front of that measure; wrote %s/pareto.json, pareto.html and one SVG per measure\n", a.out.c_str());
    return Outcome::ok;
  }

 private:
  Args a;
};

}  // namespace

std::unique_ptr<Command> make_pareto() { return std::make_unique<Pareto>(); }

}  // namespace sbv::cli
