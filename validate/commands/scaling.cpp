// sbv scaling: cost against particles, pixels and triangles (app/scaling.h).
#include <sbv/app/scaling.h>

#include <iostream>

#include "cli_common.h"
#include "pareto_report.h"
#include <sbv/util/atomic_file.h>

namespace sbv::cli {
namespace {

struct Args {
  std::string axes;
  bool quick = false;
  int repeats = 3;
  std::string out;
};

class Scaling final : public Command {
 public:
  void add_options(CLI::App& cmd) override {
    cmd.add_option("--axes", a.axes, "Comma-separated axes (default all): " + sbv::row_help(sbv::scaling_axes()));
    cmd.add_flag("--quick", a.quick, "The smaller sizes only (up to 1e5 particles or triangles, 512^2 pixels)");
    cmd.add_option("--repeats", a.repeats, "Timed renderer renders per point after one warm-up (default 3); the median is reported");
    cmd.add_option("--out", a.out, "Output folder (created if missing)")->required();
  }
  Outputs outputs() const override { return {a.out, {}, {}}; }
  Outcome run(const Context& ctx, const std::string& out) override {
    sbv::ScalingOptions so;
    so.axes = split_list(a.axes);
    for (const std::string& x : so.axes)
      if (!sbv::find_scaling_axis(x)) throw sbv::Error({"", "--axes"}, "unknown axis \"" + x + "\"; expected " + sbv::scaling_axis_names());
    if (a.repeats < 1) throw sbv::Error({"", "--repeats"}, "expected at least 1");
    so.repeats = a.repeats;
    so.quick = a.quick;
    sbv::ProgressPrinter progress("scaling", ctx.progress);
    so.progress = progress.fn();
    nlohmann::json j = sbv::run_scaling(so);
    j["command_line"] = ctx.command_line;
    for (const auto& axis : j["axes"]) {
      std::printf("%s (exponent: reference %s, renderer %s)\n", axis["axis"].get<std::string>().c_str(),
                  axis["exponent"]["reference"].dump().c_str(), axis["exponent"]["renderer"].dump().c_str());
      std::printf("  %12s %12s %14s %12s\n", "size", "reference s", "renderer ms", "peak MiB");
      for (const auto& p : axis["points"]) {
        const auto& mem = p["peak_memory_bytes"];
        std::printf("  %12.0f %12.3f %14.2f %12s\n", p["size"].get<double>(), p["reference"]["seconds"].get<double>(),
                    1e3 * p["renderer"]["median_seconds"].get<double>(),
                    mem.is_number() ? std::to_string(mem.get<long long>() >> 20).c_str() : "-");
      }
      sbv::write_file_atomic(out + "/scaling_" + axis["axis"].get<std::string>() + ".svg", sbv::scaling_svg(j, axis["axis"]));
    }
    sbv::write_file_atomic(out + "/scaling.html", sbv::scaling_html(j));
    sbv::write_file_atomic(out + "/scaling.json", j.dump(1) + "\n");
    std::printf("wrote %s/scaling.json, scaling.html and one SVG per axis\n", a.out.c_str());
    return Outcome::ok;
  }

 private:
  Args a;
};

}  // namespace

std::unique_ptr<Command> make_scaling() { return std::make_unique<Scaling>(); }

}  // namespace sbv::cli
