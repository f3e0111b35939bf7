// sbv camera: the view as sbv renders it, for another renderer (scene/camera_export.h).
#include <sbv/scene/camera.h>

#include <iostream>

#include "cli_common.h"
#include <sbv/scene/camera_export.h>
#include <sbv/util/atomic_file.h>

namespace sbv::cli {
namespace {

struct Args {
  ViewArgs view;
  bool json = false;
  std::string particles;  // FILE.json or FILE.bin
};

class Camera final : public Command {
 public:
  void add_options(CLI::App& cmd) override {
    add_view_options(cmd, &a.view);
    cmd.add_flag("--json", a.json, "Print JSON (the matrices) instead of a summary");
    cmd.add_option("--particles", a.particles,
                   "Write the view's particles in camera space to FILE.json, or FILE.bin (binary, layout in docs/commands.md)");
  }
  Outputs outputs() const override { return {"", {a.view.scene}, {{"--particles", a.particles}}}; }
  Outcome run(const Context& ctx, const std::string& /*out*/) override {
    const sbv::Scene scene = sbv::load_gltf(a.view.scene, ctx.load_limits);
    const ResolvedView rv = resolve_view(scene, a.view);
    const nlohmann::json cam = sbv::camera_json(scene, rv.camera, a.view.time, rv.width, rv.height);
    if (!a.particles.empty()) {
      const bool bin = a.particles.size() > 4 && a.particles.compare(a.particles.size() - 4, 4, ".bin") == 0;
      sbv::write_file_atomic(a.particles, bin ? sbv::particles_blob(scene, rv.camera, a.view.time, rv.width, rv.height)
                                              : sbv::particles_json(scene, rv.camera, a.view.time, rv.width, rv.height).dump(1) + "\n");
    }
    if (a.json) {
      std::cout << cam.dump(2) << "\n";
    } else {
      std::printf("camera %s at t = %g, %dx%d: yfov %.6g rad, aspect %.6g, near %g, far %s\n", cam["camera"].get<std::string>().c_str(),
                  a.view.time, rv.width, rv.height, cam["yfov"].get<double>(), cam["aspect"].get<double>(), cam["near"].get<double>(),
                  cam["far"].dump().c_str());
      std::printf("%s\n(--json prints the matrices)\n", cam["conventions"].get<std::string>().c_str());
    }
    return Outcome::ok;
  }

 private:
  Args a;
};

}  // namespace

std::unique_ptr<Command> make_camera() { return std::make_unique<Camera>(); }

}  // namespace sbv::cli
