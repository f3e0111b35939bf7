// sbv reference: the exact reference image (trace/reference.h).
#include <sbv/trace/reference.h>

#include <iostream>

#include <sbv/app/validation.h>
#include "cli_common.h"
#include <sbv/util/json_read.h>
#include <sbv/util/version.h>

namespace sbv::cli {
namespace {

struct Args {
  ViewArgs view;
  int spp = 1;
  std::string density = "article";
  std::string spheres = "bins";
  std::string out;
  bool json = false;
};

class Reference final : public Command {
 public:
  void add_options(CLI::App& cmd) override {
    add_view_options(cmd, &a.view);
    cmd.add_option("--spp", a.spp, "N: N x N stratified samples per pixel (default 1: the pixel centre)");
    cmd.add_option("--density", a.density, "Density model (default article): " + density_help());
    cmd.add_option("--spheres", a.spheres,
                   "How each ray finds the particles it may meet (default bins; every search, the same bits): " +
                       sbv::row_help(sbv::sphere_searches()));
    cmd.add_option("--out", a.out, "Output folder (created if missing)")->required();
    cmd.add_flag("--json", a.json, "Print a JSON summary (time, rays, hits per ray, what was skipped)");
  }
  Outputs outputs() const override { return {a.out, {a.view.scene}, {}}; }
  Outcome run(const Context& ctx, const std::string& out) override {
    sbv::ReferenceOptions opt;
    opt.density = sbv::density_model(a.density);
    opt.spp = sbv::checked_spp(a.spp);
    opt.spheres = sbv::sphere_search(a.spheres);
    const sbv::Scene scene = sbv::load_gltf(a.view.scene, ctx.load_limits);
    const ResolvedView rv = resolve_view(scene, a.view);
    check_memory(ctx, pixels(rv) * sbv::kReferenceBytesPerPixel, "--size",
                 "the reference at " + std::to_string(rv.width) + "x" + std::to_string(rv.height));
    check_scene_memory(ctx, scene, pixels(rv) * sbv::kReferenceBytesPerPixel, 1.0, "the reference");
    sbv::ReferenceStats st;
    sbv::ProgressPrinter progress("reference", ctx.progress);
    const sbv::ChannelImage img =
        sbv::render_reference(scene, rv.camera, a.view.time, rv.width, rv.height, opt, &st, percent_progress(&progress));
    const sbv::ExrProvenance prov =
        provenance(ctx, scene, sbv::scene_content_hash(a.view.scene, ctx.load_limits), rv.camera, a.view.time, rv.width, rv.height);
    sbv::write_exr(out + "/reference.exr", img, &prov);
    write_preview(out + "/reference.png", img);
    const double mrays = st.seconds > 0 ? st.rays / st.seconds * 1e-6 : 0.0;
    if (a.json) {
      nlohmann::json j = {{"scene", a.view.scene},
                          {"camera", scene.cameras[rv.camera].name},
                          {"time", a.view.time},
                          {"width", rv.width},
                          {"height", rv.height},
                          {"spp", a.spp},
                          {"density", a.density},
                          {"sphere_search", a.spheres},
                          {"seconds", st.seconds},
                          {"rays", st.rays},
                          {"mrays_per_second", mrays},
                          {"triangle_bvh", st.triangle_bvh},
                          {"triangles", st.triangles},
                          {"triangle_rays", st.triangle_rays},
                          {"sphere_bvh", st.sphere_bvh},
                          {"particles", st.particles},
                          {"particles_in_view", st.particles_in_view},
                          {"culled_near", st.culled.near},
                          {"culled_frustum", st.culled.frustum},
                          {"culled_degenerate", st.culled.degenerate},
                          {"particle_rays", st.particle_rays},
                          {"skipped_rays", st.skipped_rays},
                          {"candidates", st.candidates},
                          {"segments", st.segments},
                          {"hits_per_particle_ray", st.particle_rays ? double(st.segments) / double(st.particle_rays) : 0.0},
                          {"outputs", {a.out + "/reference.exr", a.out + "/reference.png"}}};
      std::cout << j.dump(2) << "\n";
    } else {
      std::printf("reference: %dx%d, %llu rays in %.3f s (%.2f Mrays/s), %zu of %zu particles in view, %.2f hits per particle ray\n",
                  rv.width, rv.height, (unsigned long long)st.rays, st.seconds, mrays, st.particles_in_view, st.particles,
                  st.particle_rays ? double(st.segments) / double(st.particle_rays) : 0.0);
      std::printf("wrote %s/reference.exr and %s/reference.png\n", a.out.c_str(), a.out.c_str());
    }
    return Outcome::ok;
  }

 private:
  Args a;
};

}  // namespace

std::unique_ptr<Command> make_reference() { return std::make_unique<Reference>(); }

}  // namespace sbv::cli
