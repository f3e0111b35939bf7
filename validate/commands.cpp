// The subcommands' table (command.h). Adding one: a file in commands/
// defining its make function, and a row here.
#include "command.h"

namespace sbv::cli {

std::unique_ptr<Command> make_info();
std::unique_ptr<Command> make_reference();
std::unique_ptr<Command> make_render();
std::unique_ptr<Command> make_validate();
std::unique_ptr<Command> make_merge();
std::unique_ptr<Command> make_check();
std::unique_ptr<Command> make_pareto();
std::unique_ptr<Command> make_scaling();
std::unique_ptr<Command> make_camera();
std::unique_ptr<Command> make_methods();
std::unique_ptr<Command> make_stress();
std::unique_ptr<Command> make_import();
std::unique_ptr<Command> make_baseline();
std::unique_ptr<Command> make_diff();

const std::vector<CommandRow>& commands() {
  static const std::vector<CommandRow> rows = {
      {"import", "A point cloud (PLY, e.g. 3D Gaussian splats, or CSV) as SBV_particles, with an opaque scene and a camera: writes SCENE.gltf or .glb",
       make_import},
      {"info", "Summarise a glTF scene: meshes, particles, cameras, lights, animations", make_info},
      {"reference", "Exact reference (surfaces on Embree, particles in double): writes DIR/reference.exr and DIR/reference.png",
       make_reference},
      {"render", "Splatting renderer: writes DIR/render.exr and .png (or render_NNNN.* per frame)", make_render},
      {"validate", "Exact reference once per camera and time, every method rendered and measured; results.json, report.html, error images",
       make_validate},
      {"merge", "Join the results.json of validate --shard runs into one results.json and report, gates evaluated on the whole",
       make_merge},
      {"check", "Check another renderer's EXR (channels A or transmittance; optional tau, distance, R G B) against the exact reference",
       make_check},
      {"pareto",
       "Run time against error over a grid of renderer configurations: pareto.json, pareto.html, a plot per error measure with its "
       "Pareto front",
       make_pareto},
      {"scaling",
       "Cost of the reference and the renderer against particle count, pixels and triangles on generated scenes: fitted exponents, "
       "peak memory; scaling.json, scaling.html, a plot per axis",
       make_scaling},
      {"baseline",
       "Thresholds from a run: each measured headline value a gate at the value plus a margin, the run recorded; --update keeps "
       "hand-written gates",
       make_baseline},
      {"diff", "Compare two runs' results.json: each headline value of A and B, regressions beyond a margin flagged (exit 2)",
       make_diff},
      {"camera",
       "The view as sbv renders it: matrices (OpenGL and zero-to-one), fov, near/far, pixel-centre rule; optionally the visible "
       "particles",
       make_camera},
      {"methods", "The splatting methods' table: quad, coverage, interval, source, what each gets wrong", make_methods},
      {"stress",
       "Numerical stress table of the exact reference: worst relative error per case against long double, and its bound; exit 2 if "
       "one is exceeded",
       make_stress},
  };
  return rows;
}

}  // namespace sbv::cli
