// sbv check: another renderer's EXR against the exact reference (app/check.h).
#include <sbv/app/check.h>
#include <sbv/trace/reference.h>

#include <iostream>

#include <sbv/app/validation.h>
#include "cli_common.h"
#include <sbv/util/json_read.h>

namespace sbv::cli {
namespace {

struct Args {
  ViewArgs view;
  std::string candidate;
  std::string frames;
  std::string thresholds;
  std::vector<std::string> gates;  // --gate
  std::string out;
  ReportArgs report;
  bool flip_y = false;
  std::string depth = "euclidean";
  std::vector<std::string> channels;  // CONTRACT=FILE_CHANNEL
  std::string density = "article";
  int spp = 1;
  bool radiance = false;
  bool diagnose = true;  // --no-diagnose turns the slip search off
};

class Check final : public Command {
 public:
  void add_options(CLI::App& cmd) override {
    add_view_options(cmd, &a.view, false);  // the size is the candidate's
    cmd.add_option("--candidate", a.candidate,
                   "The EXR to check, or a pattern with one %d conversion (dir/frame_%04d.exr, frame 0 first) with --frames")
        ->required();
    cmd.add_option("--frames", a.frames, "Times START:END:STEP of the candidate's frames (popping and per-frame errors)");
    cmd.add_flag("--flip-y", a.flip_y, "The candidate's rows are bottom-up (OpenGL read-back order)");
    cmd.add_option("--depth", a.depth, "How the distance channel is encoded (default euclidean): " + depth_help());
    cmd.add_option("--channel", a.channels,
                   "CHANNEL=NAME: take sbv's CHANNEL (A, transmittance, tau, distance, R, G, B) from the file's channel NAME; parts of a "
                   "multi-part EXR are PART.CHANNEL (repeatable)");
    cmd.add_option("--density", a.density, "Reference density model (default article): " + density_help());
    cmd.add_option("--spp", a.spp, "Reference samples per pixel: N x N stratified (default 1: the pixel centre)");
    cmd.add_flag("--radiance", a.radiance, "Also check R G B (they can only match sbv's own shading model; off by default)");
    cmd.add_flag("!--no-diagnose", a.diagnose,
                 "When a gate fails, do not try the usual slips (rows bottom-up, depth encodings, half-pixel offsets, ...: up to three "
                 "more reference renders)");
    cmd.add_option("--thresholds", a.thresholds, "Thresholds file (default bounds: docs/commands.md, sbv check)");
    add_gate_option(cmd, &a.gates);
    add_report_files(cmd, &a.report);
    cmd.add_flag("--embed", a.report.embed, "report.html with its images inlined: one self-contained file");
    cmd.add_option("--out", a.out, "Output folder (created if missing)")->required();
  }
  Outputs outputs() const override { return {a.out, {a.view.scene, a.candidate, a.thresholds}, report_files(a.report)}; }
  Outcome run(const Context& ctx, const std::string& out) override {
    const sbv::ThresholdsFile thresholds =
        with_gates(a.thresholds.empty() ? sbv::default_check_thresholds(a.radiance) : thresholds_of(a.thresholds, sbv::check_gate_catalog()),
                   a.gates, sbv::check_gate_catalog());
    sbv::CheckOptions co;
    co.fraction = sbv::fraction_requests(thresholds);
    co.radiance = a.radiance;
    co.spp = sbv::checked_spp(a.spp);
    co.density = sbv::density_model(a.density);
    co.conventions.flip_y = a.flip_y;
    co.conventions.depth = sbv::depth_convention(a.depth);
    for (const std::string& m : a.channels) {
      const size_t eq = m.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == m.size())
        throw sbv::Error({"", "--channel"}, "expected CHANNEL=NAME_IN_FILE (for example A=ViewLayer.Combined.A), got \"" + m + "\"");
      co.conventions.channels[m.substr(0, eq)] = m.substr(eq + 1);
    }
    co.times = a.frames.empty() ? std::vector<double>{a.view.time} : parse_frames(a.frames);
    if (a.frames.empty() && a.candidate.find('%') != std::string::npos)
      throw sbv::Error({"", "--candidate"}, "a file name pattern needs --frames");
    for (size_t i = 0; i < co.times.size(); ++i) co.files.push_back(sbv::candidate_file(a.candidate, int(i)));
    const sbv::Scene scene = sbv::load_gltf(a.view.scene, ctx.load_limits);
    co.camera = sbv::find_camera(scene, a.view.camera);
    const sbv::ChannelImage first = sbv::read_image(co.files.front());
    check_memory(ctx, double(first.width) * double(first.height) * 256.0, "--candidate",
                 "checking a " + std::to_string(first.width) + "x" + std::to_string(first.height) + " candidate");
    nlohmann::json run_prov = sbv::run_provenance(a.view.scene, ctx.load_limits, a.thresholds, ctx.image_options);
    co.thresholds = thresholds;
    co.diagnose = a.diagnose;
    const sbv::CheckOutput r = sbv::run_check(scene, co);
    const sbv::ExrProvenance prov =
        provenance(ctx, scene, run_prov["scene"]["hash"].get<std::string>(), co.camera, co.times.front(), first.width, first.height);
    sbv::write_exr(out + "/reference.exr", r.reference, &prov);
    write_preview(out + "/reference.png", r.reference);
    HeatScales scales;
    add_alpha_scale(&scales, "candidate", r.error);
    write_method_images(out + "/candidate", "candidate", r.candidate, r.error, prov, scales, r.flip);
    write_viewer_values(out, r.reference, {{"candidate", &r.candidate}});
    const auto& px = r.results["results"]["candidate"]["frames"][0]["pixel"];
    std::printf("candidate %s: alpha rmse %.4g max %.4g (non-finite %s)", co.files.front().c_str(), px["alpha"]["rmse"].get<double>(),
                px["alpha"]["max"].get<double>(), px["alpha"]["nonfinite"].dump().c_str());
    if (!r.results["ignored_channels"].empty()) std::printf("; channels not checked: %s", r.results["ignored_channels"].dump().c_str());
    std::printf("\n");
    nlohmann::json results = r.results;
    results["heatmaps"] = write_heat_legends(out, scales, r.flip.size() > 0);
    run_prov["candidates"] = nlohmann::json::array();
    for (const std::string& f : co.files) run_prov["candidates"].push_back(sbv::file_provenance(f, uint64_t(4) << 30));
    results["provenance"] = run_prov;
    // A failed gate: which of the usual slips would explain it.
    if (results.contains("diagnoses"))
      for (const auto& d : results["diagnoses"])
        std::printf("HINT  %s %s\n", d["would_pass"].get<bool>() ? "would pass with" : "closer with", d["hint"].get<std::string>().c_str());
    return finish_run(ctx, results, thresholds, out, a.out, a.report);
  }

 private:
  Args a;
};

}  // namespace

std::unique_ptr<Command> make_check() { return std::make_unique<Check>(); }

}  // namespace sbv::cli
