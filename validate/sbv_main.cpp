// sbv: validate particle-splatting renderers against an exact reference.
// Thin front end: parse the command line, call the library, map the
// outcome to an exit code (0 ok, 1 a threshold exceeded, 2 bad input or
// usage, 3 internal error).
#include "scene/gltf_load.h"
#include "scene/scene_info.h"
#include "util/error.h"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>

namespace {

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;
constexpr int kExitInternal = 3;

struct InfoArgs {
  std::string scene;
  bool json = false;
};

int run_info(const InfoArgs& a) {
  const sbv::Scene scene = sbv::load_gltf(a.scene);
  const nlohmann::json info = sbv::scene_info(scene);
  if (a.json) std::cout << info.dump(2) << "\n";
  else std::cout << sbv::scene_info_text(info);
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"sbv - how wrong is a particle-splatting renderer, where, and at what cost"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "sbv 0.1.0");

  InfoArgs info;
  CLI::App* info_cmd = app.add_subcommand("info", "Summarise a glTF scene: meshes, particles, cameras, lights, animations");
  info_cmd->add_option("scene", info.scene, "glTF 2.0 scene (.gltf or .glb)")->required();
  info_cmd->add_flag("--json", info.json, "Print JSON instead of text");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitBadInput;
  }
  try {
    if (*info_cmd) return run_info(info);
  } catch (const sbv::Error& e) {
    std::fprintf(stderr, "sbv: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sbv: internal error: %s\n", e.what());
    return kExitInternal;
  }
  return kExitOk;
}
