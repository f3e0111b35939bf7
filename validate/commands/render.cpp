// sbv render: the splatting renderer on the CPU or in OpenGL (splat/splat.h, gl/gl_renderer.h).
#include <iostream>

#include <sbv/app/validation.h>
#include "cli_common.h"
#include <sbv/splat/splat.h>
#ifdef SBV_HAVE_GL
#include <sbv/gl/gl_renderer.h>
#endif
#include <sbv/util/json_read.h>

namespace sbv::cli {
namespace {

// The backends of `sbv render`: the CPU renderer, or the OpenGL one where
// it was built (src/gl/).
struct Backend {
  sbv::SplatRenderer cpu;
#ifdef SBV_HAVE_GL
  std::unique_ptr<sbv::GlRenderer> gl;
#endif
  std::string device = "cpu";
  const sbv::ChannelImage& render(const sbv::Scene& scene, const ResolvedView& rv, double t, const sbv::SplatOptions& opt,
                                  sbv::SplatStats* st) {
#ifdef SBV_HAVE_GL
    if (gl) return gl->render(scene, rv.camera, t, rv.width, rv.height, opt, st);
#endif
    return cpu.render(scene, rv.camera, t, rv.width, rv.height, opt, st);
  }
};

// Checks --backend before any work; gl: that it was built.
void check_backend(const std::string& backend) {
  if (backend == "cpu") return;
  if (backend != "gl") throw sbv::Error({"", "--backend"}, "expected cpu or gl, got \"" + backend + "\"");
#ifndef SBV_HAVE_GL
  throw sbv::Error({"", "--backend"},
                   "this sbv was built without the OpenGL backend (libepoxy-dev, libegl-dev and libgl-dev were not found)");
#endif
}

struct Args {
  ViewArgs view;
  std::string frames;
  sbv::SplatSettings splat;
  std::string backend = "cpu";  // render only: cpu or gl
  std::string out;
  bool json = false;
};

class Render final : public Command {
 public:
  void add_options(CLI::App& cmd) override {
    add_view_options(cmd, &a.view);
    cmd.add_option("--frames", a.frames, "Render times START:END:STEP (seconds) instead of --time");
    cmd.add_option("--method", a.splat.method,
                   "Fragment method (default spherical): " + sbv::splat_method_names() + "; `sbv methods` describes them");
    add_splat_options(cmd, &a.splat);
    cmd.add_option(
        "--backend", a.backend,
        "Renderer: cpu (default: sbv's deterministic CPU renderer) or gl (the same pipeline in OpenGL 4.3 with GLSL, headless through EGL"
#ifndef SBV_HAVE_GL
        "; not built into this sbv"
#endif
        ")");
    cmd.add_option("--out", a.out, "Output folder (created if missing)")->required();
    cmd.add_flag("--json", a.json, "Print JSON statistics per frame");
  }
  Outputs outputs() const override { return {a.out, {a.view.scene}, {}}; }
  Outcome run(const Context& ctx, const std::string& out) override {
    const sbv::SplatOptions opt = sbv::splat_options(a.splat);
    check_backend(a.backend);
    const sbv::Scene scene = sbv::load_gltf(a.view.scene, ctx.load_limits);
    const ResolvedView rv = resolve_view(scene, a.view);
    check_memory(ctx, pixels(rv) * sbv::kRenderBytesPerPixel, "--size",
                 "rendering at " + std::to_string(rv.width) + "x" + std::to_string(rv.height));
    check_scene_memory(ctx, scene, pixels(rv) * sbv::kRenderBytesPerPixel, 1.0, "rendering");
    const std::vector<double> times = a.frames.empty() ? std::vector<double>{a.view.time} : parse_frames(a.frames);
    Backend backend;
#ifdef SBV_HAVE_GL
    if (a.backend == "gl") {
      sbv::check_gl_support(opt);
      backend.gl = std::make_unique<sbv::GlRenderer>();
      backend.device = "gl: " + backend.gl->device().renderer + ", " + backend.gl->device().version;
    }
#endif
    nlohmann::json frames = nlohmann::json::array();
    const std::string scene_hash = sbv::scene_content_hash(a.view.scene, ctx.load_limits);
    sbv::ProgressPrinter progress("render", ctx.progress);
    for (size_t f = 0; f < times.size(); ++f) {
      sbv::SplatStats st;
      const sbv::ChannelImage& img = backend.render(scene, rv, times[f], opt, &st);
      char name[64];
      if (a.frames.empty())
        std::snprintf(name, sizeof name, "render");
      else
        std::snprintf(name, sizeof name, "render_%04zu", f);
      const sbv::ExrProvenance prov = provenance(ctx, scene, scene_hash, rv.camera, times[f], rv.width, rv.height);
      sbv::write_exr(out + "/" + name + ".exr", img, &prov);
      write_preview(out + "/" + name + ".png", img);
      frames.push_back({{"time", times[f]},
                        {"exr", a.out + "/" + name + ".exr"},
                        {"seconds", st.seconds},
                        {"opaque_pass", st.opaque_pass},
                        {"triangles", st.triangles},
                        {"particles", st.particles},
                        {"particles_drawn", st.particles_drawn},
                        {"culled_near", st.culled.near},
                        {"culled_frustum", st.culled.frustum},
                        {"culled_degenerate", st.culled.degenerate},
                        {"culled_behind", st.culled_behind},
                        {"fragments", st.fragments},
                        {"fragments_contributing", st.fragments_contributing},
                        {"target", {st.target_width, st.target_height}}});
      if (times.size() > 1) {
        char item[64];
        std::snprintf(item, sizeof item, "frame %zu/%zu, t = %.6g", f + 1, times.size(), times[f]);
        progress({f + 1, times.size(), item, ""});
      }
      if (!a.json && times.size() == 1)
        std::printf(
            "render: %s on %s, %dx%d (particle target %dx%d) in %.3f s; %zu of %zu particles drawn, %llu fragments\nwrote %s/%s.exr and "
            ".png\n",
            a.splat.method.c_str(), backend.device.c_str(), rv.width, rv.height, st.target_width, st.target_height, st.seconds,
            st.particles_drawn, st.particles, (unsigned long long)st.fragments, a.out.c_str(), name);
    }
    if (a.json)
      std::cout << nlohmann::json{{"scene", a.view.scene},
                                  {"method", a.splat.method},
                                  {"backend", a.backend},
                                  {"device", backend.device},
                                  {"frames", frames}}
                       .dump(2)
                << "\n";
    else if (times.size() > 1)
      std::printf("wrote %zu frames to %s\n", times.size(), a.out.c_str());
    return Outcome::ok;
  }

 private:
  Args a;
};

}  // namespace

std::unique_ptr<Command> make_render() { return std::make_unique<Render>(); }

}  // namespace sbv::cli
