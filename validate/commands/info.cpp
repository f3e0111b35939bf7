// sbv info: a scene summary (scene_info.h).
#include <iostream>

#include "cli_common.h"
#include <sbv/scene/scene_info.h>

namespace sbv::cli {
namespace {

struct Args {
  std::string scene;
  bool json = false;
};

class Info final : public Command {
 public:
  void add_options(CLI::App& cmd) override {
    cmd.add_option("scene", a.scene, "glTF 2.0 scene (.gltf or .glb)")->required();
    cmd.add_flag("--json", a.json, "Print JSON instead of text");
  }
  Outcome run(const Context& ctx, const std::string& /*out*/) override {
    const sbv::Scene scene = sbv::load_gltf(a.scene, ctx.load_limits);
    const nlohmann::json info = sbv::scene_info(scene);
    if (a.json)
      std::cout << info.dump(2) << "\n";
    else
      std::cout << sbv::scene_info_text(info);
    return Outcome::ok;
  }

 private:
  Args a;
};

}  // namespace

std::unique_ptr<Command> make_info() { return std::make_unique<Info>(); }

}  // namespace sbv::cli
