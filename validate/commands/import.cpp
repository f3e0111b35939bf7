// sbv import: a point cloud (PLY, CSV) as an SBV_particles system, with
// an opaque scene and a camera, written as glTF or GLB (scene/point_import.h).
#include <sbv/scene/point_import.h>

#include <cmath>
#include <iostream>

#include "cli_common.h"
#include <sbv/scene/gltf_write.h>

namespace sbv::cli {
namespace {

struct Args {
  std::string points, scene, camera, out, name = "points";
  PointDefaults defaults;
  double g = 0.0;
};

// "eye=X,Y,Z:target=X,Y,Z[:yfov=DEG][:znear=N]": a look-at camera.
struct LookAt {
  vec3 eye{0.0}, target{0.0};
  double yfov_deg = 45.0, znear = 0.0;
};
LookAt parse_camera(const std::string& s) {
  LookAt c;
  bool eye = false, target = false;
  auto fail = [&](const std::string& why) -> void {
    throw Error({"", "camera"}, why + " (expected eye=X,Y,Z:target=X,Y,Z[:yfov=DEGREES][:znear=DISTANCE])");
  };
  for (const std::string& part : split_list(s, ':', true)) {
    const size_t eq = part.find('=');
    if (eq == std::string::npos) fail("\"" + printable(part) + "\" is not KEY=VALUE");
    const std::string key = part.substr(0, eq), value = part.substr(eq + 1);
    const std::vector<std::string> nums = split_list(value, ',', true);
    std::vector<double> v;
    for (const std::string& n : nums) {
      char* end = nullptr;
      const double x = std::strtod(n.c_str(), &end);
      if (n.empty() || end != n.c_str() + n.size() || !std::isfinite(x)) fail(key + ": \"" + printable(n) + "\" is not a finite number");
      v.push_back(x);
    }
    if ((key == "eye" || key == "target") && v.size() != 3) fail(key + " needs three numbers");
    if ((key == "yfov" || key == "znear") && v.size() != 1) fail(key + " needs one number");
    if (key == "eye") c.eye = vec3(v[0], v[1], v[2]), eye = true;
    else if (key == "target") c.target = vec3(v[0], v[1], v[2]), target = true;
    else if (key == "yfov") c.yfov_deg = v[0];
    else if (key == "znear") c.znear = v[0];
    else fail("unknown key \"" + printable(key) + "\"");
  }
  if (!eye || !target) fail("needs eye= and target=");
  if (glm::length(c.target - c.eye) == 0) fail("target is the eye");
  if (!(c.yfov_deg > 0 && c.yfov_deg < 180)) fail("yfov in (0, 180) degrees");
  if (c.znear < 0) fail("znear > 0");
  return c;
}

// The column table as --help's footer.
std::string columns_help() {
  std::string s = "Columns (PLY vertex properties or CSV header names; others are read past and listed):\n";
  for (const PointColumn& c : point_columns()) s += "  " + std::string(c.names) + " -> " + c.becomes + ": " + c.mapping + "\n";
  return s;
}

class Import final : public Command {
 public:
  void add_options(CLI::App& cmd) override {
    cmd.add_option("points", a.points, "Points: a .ply (ASCII or binary, e.g. 3D Gaussian splats) or a .csv with a header")->required();
    cmd.add_option("--out", a.out, "The scene to write: SCENE.gltf (one file) or SCENE.glb")->required();
    cmd.add_option("--scene", a.scene, "An opaque scene (.gltf/.glb) to put the particles in: its meshes, cameras and lights are kept");
    cmd.add_option("--camera", a.camera, "A camera: eye=X,Y,Z:target=X,Y,Z[:yfov=DEGREES, default 45][:znear=D, default 1e-3 x the distance]");
    cmd.add_option("--kind", a.defaults.kind, "Particle kind: smoke (default), dust or fire");
    cmd.add_option("--name", a.name, "The particle system's name (default points)");
    cmd.add_option("--g", a.g, "Phase asymmetry g in (-1, 1) (default 0)")->check(kFinite);
    cmd.add_option("--radius", a.defaults.radius, "Radius of every particle, where the file has no radius or scale_0..2 column")->check(kFinite);
    cmd.add_option("--density", a.defaults.density, "Density tau of every particle, where the file has no density or opacity column")->check(kFinite);
    cmd.add_option("--albedo", a.defaults.albedo, "Albedo of every particle, where the file has no albedo column")->check(CLI::Range(0.0, 1.0));
    cmd.add_option("--temperature", a.defaults.temperature, "Temperature (K) of every particle (fire), where the file has none")->check(kFinite);
    cmd.add_option("--sigmas", a.defaults.sigmas, "Gaussian splats: radius = SIGMAS x sigma (default 3)")->check(CLI::PositiveNumber);
    cmd.footer(columns_help());
  }
  Outputs outputs() const override {
    std::vector<std::string> inputs = {a.points};
    if (!a.scene.empty()) inputs.push_back(a.scene);
    return {"", inputs, {{"--out", a.out}}};
  }
  Outcome run(const Context& ctx, const std::string& /*out*/) override {
    if (a.defaults.kind != "smoke" && a.defaults.kind != "dust" && a.defaults.kind != "fire")
      throw Error({"", "kind"}, "expected smoke, dust or fire, got \"" + printable(a.defaults.kind) + "\"");
    const bool glb = a.out.size() > 4 && a.out.compare(a.out.size() - 4, 4, ".glb") == 0;
    const bool gltf = a.out.size() > 5 && a.out.compare(a.out.size() - 5, 5, ".gltf") == 0;
    if (!glb && !gltf) throw Error({"", "out"}, "expected SCENE.gltf or SCENE.glb, got \"" + printable(a.out) + "\"");
    const LookAt cam = a.camera.empty() ? LookAt{} : parse_camera(a.camera);
    const ImportedPoints pts = read_points(a.points, a.defaults, ctx.load_limits);
    check_particles(a.name, a.defaults.kind, a.g, pts.particles);
    GltfBuilder b = a.scene.empty() ? GltfBuilder(empty_doc()) : GltfBuilder::from_file(a.scene, ctx.load_limits);
    if (!b.doc.contains("scenes") || b.doc["scenes"].empty()) b.doc["scenes"] = nlohmann::json::array({{{"nodes", nlohmann::json::array()}}}), b.doc["scene"] = 0;
    b.add_node({{"name", a.name}, {"mesh", b.add_particles(a.name, a.defaults.kind, a.g, pts.particles)}});
    if (!a.camera.empty()) {
      const double dist = glm::length(cam.target - cam.eye);
      const int c = b.add_camera("import", cam.yfov_deg * pi / 180.0, 0.0, cam.znear > 0 ? cam.znear : 1e-3 * dist, 0.0);
      b.add_node({{"name", "import"}, {"camera", c}, {"translation", {cam.eye.x, cam.eye.y, cam.eye.z}},
                  {"rotation", look_at_rotation(cam.eye, cam.target)}});
    }
    b.write(a.out);
    std::printf("%s: %zu particles from %s (%s)\n", a.out.c_str(), pts.particles.p.size(), a.points.c_str(), pts.format.c_str());
    for (const std::string& u : pts.used) std::printf("  %s\n", u.c_str());
    if (!pts.ignored.empty()) {
      std::string s;
      for (const std::string& i : pts.ignored) s += (s.empty() ? "" : ", ") + i;
      std::printf("  read past: %s\n", s.c_str());
    }
    return Outcome::ok;
  }

 private:
  static nlohmann::json empty_doc() {
    return {{"asset", {{"version", "2.0"}, {"generator", "sbv import"}}}, {"scene", 0}, {"scenes", {{{"nodes", nlohmann::json::array()}}}}};
  }
  Args a;
};

}  // namespace

std::unique_ptr<Command> make_import() { return std::make_unique<Import>(); }

}  // namespace sbv::cli
