// sbv: validate particle-splatting renderers against an exact reference.
// Thin front end: parse the command line, call the library, map the
// outcome to an exit code, as OpenImageIO's idiff does: 0 pass, 1 warning,
// 2 failure, 3 size mismatch, 4 file or usage error; 5 the output cannot be
// written, 6 internal error (README: Commands).
#include "html_report.h"
#include "html_util.h"
#include "io/heatmap.h"
#include "io/image_io.h"
#include "metrics/gates.h"
#include "metrics/merge.h"
#include "metrics/validation.h"
#include "metrics/check.h"
#include "metrics/pareto.h"
#include "metrics/scaling.h"
#include "pareto_report.h"
#include "scene/camera.h"
#include "scene/camera_export.h"
#include "scene/gltf_load.h"
#include "scene/scene_info.h"
#include "splat/splat.h"
#ifdef SBV_HAVE_GL
#include "gl/gl_renderer.h"
#endif
#include "trace/reference.h"
#include "trace/stress.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/heap.h"
#include "util/json_path.h"
#include "util/json_read.h"
#include "util/progress.h"
#include "util/run_limits.h"
#include "util/table.h"
#include "util/version.h"

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <new>
#include <thread>
#include <unistd.h>

namespace {

constexpr int kExitOk = 0;
constexpr int kExitWarning = 1;   // a warning bound exceeded, or the run differs from the thresholds' run
constexpr int kExitFailure = 2;   // a bound exceeded, or a gate not computed
constexpr int kExitSize = 3;      // the candidate's size does not match the view
constexpr int kExitBadInput = 4;  // unreadable scene or image, bad option, bad thresholds file
constexpr int kExitOutput = 5;    // the output cannot be written (permissions, disk full)
constexpr int kExitInternal = 6;  // a bug, or out of memory despite the estimate

// The command line, recorded in results.json; and without what never
// changes an image (--out, --threads, --junit, --json), in every EXR.
std::string g_command_line, g_image_options;

// What a scene file may make sbv read and allocate (--allow-outside-uris).
sbv::LoadLimits g_load_limits;
// How long work shows progress on stderr (--progress, --quiet).
sbv::ProgressStyle g_progress = sbv::ProgressStyle::lines;

// Memory a run may use, in GiB (--max-memory); 0: 80 % of physical memory.
double g_max_memory_gib = 0.0;

// Refuses, before any work, a run whose estimated peak memory exceeds the
// limit. The estimates are per pixel, measured on the bundled scenes with
// headroom (README: Bad input): reference 64 B, render 256 B, validate
// 1.4 KiB per pixel per method (frames are streamed) plus 64 KiB of results per frame and method.
void check_memory(double bytes, const std::string& option, const std::string& what) {
  sbv::check_memory(bytes, g_max_memory_gib, {"", option}, what);
}

// The scene's share of a run's memory: its particles and triangles, once
// for each of `renders` renderers holding them (a scene over the limit is
// refused at the scene, not at --size).
void check_scene_memory(const sbv::Scene& scene, double image_bytes, double renders, const std::string& what) {
  size_t particles = 0, triangles = 0;
  for (const auto& ps : scene.particles) particles += ps.positions.size();
  for (const auto& m : scene.meshes) triangles += m.indices.size() / 3;
  const double scene_bytes = (double(particles) * sbv::kBytesPerParticle + double(triangles) * sbv::kBytesPerTriangle) * renders;
  if (scene_bytes > image_bytes)
    sbv::check_memory(scene_bytes + image_bytes, g_max_memory_gib, {scene.path, ""},
                      what + " with " + std::to_string(particles) + " particles and " + std::to_string(triangles) + " triangles");
}

// CLI11 check: a finite number (NaN and infinities are refused).
const CLI::Validator kFinite(
    [](std::string& s) {
      char* end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      return end != s.c_str() && *end == '\0' && std::isfinite(v) ? std::string() : "expected a finite number, got " + s;
    },
    "FINITE");

struct InfoArgs {
  std::string scene;
  bool json = false;
};

int run_info(const InfoArgs& a) {
  const sbv::Scene scene = sbv::load_gltf(a.scene, g_load_limits);
  const nlohmann::json info = sbv::scene_info(scene);
  if (a.json) std::cout << info.dump(2) << "\n";
  else std::cout << sbv::scene_info_text(info);
  return kExitOk;
}

// Parses "WxH"; throws sbv::Error naming the option.
// Digits only, no sign, and at most 65536 a side (sscanf's %d wraps
// 4294967312 to 16).
void parse_size(const std::string& s, int* w, int* h) {
  const auto bad = [&s] {
    return sbv::Error({"", "--size"}, "expected WIDTHxHEIGHT with each side 1 to 65536 (for example 512x512), got \"" + sbv::printable(s) + "\"");
  };
  const size_t x = s.find_first_of("xX");
  if (x == std::string::npos) throw bad();
  long side[2] = {0, 0};
  const std::string parts[2] = {s.substr(0, x), s.substr(x + 1)};
  for (int i = 0; i < 2; ++i) {
    if (parts[i].empty() || parts[i].size() > 6 || parts[i].find_first_not_of("0123456789") != std::string::npos) throw bad();
    side[i] = std::stol(parts[i]);
    if (side[i] < 1 || side[i] > 65536) throw bad();
  }
  *w = int(side[0]);
  *h = int(side[1]);
}

// A fraction of rows done as percent events of `printer`.
std::function<void(double)> percent_progress(sbv::ProgressPrinter* printer) {
  return [printer](double f) { (*printer)({size_t(f * 100.0 + 0.5), 100, "percent of the rows", ""}); };
}

// Writes img's R G B as an sRGB PNG; an image without them (a candidate
// with only A or transmittance) shows its opacity in grey.
void write_preview(const std::string& path, const sbv::ChannelImage& img) {
  std::vector<float> rgb(size_t(img.width) * size_t(img.height) * 3, 0.0f);
  int ch[3] = {img.channel("R"), img.channel("G"), img.channel("B")};
  if (ch[0] < 0 || ch[1] < 0 || ch[2] < 0) ch[0] = ch[1] = ch[2] = img.channel("A");
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      float* o = &rgb[(size_t(y) * size_t(img.width) + size_t(x)) * 3];
      for (int c = 0; c < 3; ++c) o[c] = ch[c] >= 0 ? img.at(x, y, ch[c]) : 0.0f;
    }
  sbv::write_png_srgb(path, img.width, img.height, rgb);
}

// Provenance of an image sbv writes: the view's matrices, scene, camera,
// time, version, build id, the scene's content hash and the command line.
sbv::ExrProvenance provenance(const sbv::Scene& scene, const std::string& scene_hash, int camera, double t, int width, int height) {
  const sbv::View v = sbv::make_view(scene, camera, t, width, height);
  sbv::ExrProvenance p;
  const sbv::mat4 ndc = sbv::projection_gl(v) * v.camera_from_world;
  // glm's column-major storage is Imath's row-vector row-major layout.
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) {
      p.world_to_camera[4 * c + r] = v.camera_from_world[c][r];
      p.world_to_ndc[4 * c + r] = ndc[c][r];
    }
  p.scene = scene.path;
  p.camera = scene.cameras[size_t(camera)].name;
  p.time = t;
  p.version = sbv::sbv_version();
  p.options = g_image_options;
  p.build = sbv::sbv_build_id();
  p.scene_hash = scene_hash;
  return p;
}

struct ViewArgs {
  std::string scene;
  std::string camera;
  double time = 0.0;
  std::string size;  // empty: 512 rows, width from the camera's aspect
};

// Scene, camera and time; --size unless the image size comes from elsewhere.
void add_view_options(CLI::App* cmd, ViewArgs* a, bool with_size = true) {
  cmd->add_option("scene", a->scene, "glTF 2.0 scene (.gltf or .glb)")->required();
  cmd->add_option("--camera", a->camera, "Camera name or index (default: the first)");
  cmd->add_option("--time", a->time, "Animation time in seconds (default 0)")->check(kFinite);
  if (with_size) cmd->add_option("--size", a->size, "Image size WIDTHxHEIGHT (default: 512 rows, width from the camera's aspect ratio)");
}

struct ResolvedView {
  int camera = 0;
  int width = 0;
  int height = 0;
};

double pixels(const ResolvedView& rv) { return double(rv.width) * double(rv.height); }

ResolvedView resolve_view(const sbv::Scene& scene, const ViewArgs& a) {
  ResolvedView r;
  r.camera = sbv::find_camera(scene, a.camera);
  if (a.size.empty()) sbv::default_image_size(scene.cameras[r.camera], 512, &r.width, &r.height);
  else parse_size(a.size, &r.width, &r.height);
  return r;
}

struct ReferenceArgs {
  ViewArgs view;
  int spp = 1;
  std::string density = "article";
  std::string spheres = "bins";
  std::string out;
  bool json = false;
};

int run_reference(const ReferenceArgs& a, const std::string& out) {
  sbv::ReferenceOptions opt;
  opt.density = sbv::density_model(a.density);
  opt.spp = sbv::checked_spp(a.spp);
  opt.spheres = sbv::sphere_search(a.spheres);
  const sbv::Scene scene = sbv::load_gltf(a.view.scene, g_load_limits);
  const ResolvedView rv = resolve_view(scene, a.view);
  check_memory(pixels(rv) * sbv::kReferenceBytesPerPixel, "--size", "the reference at " + std::to_string(rv.width) + "x" + std::to_string(rv.height));
  check_scene_memory(scene, pixels(rv) * sbv::kReferenceBytesPerPixel, 1.0, "the reference");
  sbv::ReferenceStats st;
  sbv::ProgressPrinter progress("reference", g_progress);
  const sbv::ChannelImage img =
      sbv::render_reference(scene, rv.camera, a.view.time, rv.width, rv.height, opt, &st, percent_progress(&progress));
  const sbv::ExrProvenance prov = provenance(scene, sbv::scene_content_hash(a.view.scene, g_load_limits), rv.camera, a.view.time, rv.width, rv.height);
  sbv::write_exr(out + "/reference.exr", img, &prov);
  write_preview(out + "/reference.png", img);
  const double mrays = st.seconds > 0 ? st.rays / st.seconds * 1e-6 : 0.0;
  if (a.json) {
    nlohmann::json j = {
        {"scene", a.view.scene}, {"camera", scene.cameras[rv.camera].name}, {"time", a.view.time},
        {"width", rv.width}, {"height", rv.height}, {"spp", a.spp}, {"density", a.density}, {"sphere_search", a.spheres},
        {"seconds", st.seconds}, {"rays", st.rays}, {"mrays_per_second", mrays},
        {"triangle_bvh", st.triangle_bvh}, {"triangles", st.triangles}, {"triangle_rays", st.triangle_rays},
        {"sphere_bvh", st.sphere_bvh}, {"particles", st.particles}, {"particles_in_view", st.particles_in_view},
        {"culled_near", st.culled.near}, {"culled_frustum", st.culled.frustum}, {"culled_degenerate", st.culled.degenerate},
        {"particle_rays", st.particle_rays}, {"skipped_rays", st.skipped_rays}, {"candidates", st.candidates},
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
  return kExitOk;
}

// Parses A:B:STEP into the times A, A+STEP, ... <= B (at most 100000).
std::vector<double> parse_frames(const std::string& s) {
  double a = 0, b = 0, step = 0;
  char c1 = 0, c2 = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%lf%c%lf%c%lf%c", &a, &c1, &b, &c2, &step, &extra) != 5 || c1 != ':' || c2 != ':' ||
      !(step > 0) || !(b >= a) || !std::isfinite(a) || !std::isfinite(b) || !std::isfinite(step))
    throw sbv::Error({"", "--frames"}, "expected START:END:STEP with END >= START and STEP > 0, got \"" + s + "\"");
  const double n = std::floor((b - a) / step + 1e-9) + 1;
  if (n > 100000) throw sbv::Error({"", "--frames"}, "more than 100000 frames");
  std::vector<double> t;
  for (int i = 0; i < int(n); ++i) t.push_back(a + i * step);
  return t;
}

struct RenderArgs {
  ViewArgs view;
  std::string frames;
  sbv::SplatSettings splat;
  std::string backend = "cpu";  // render only: cpu or gl
  std::string out;
  bool json = false;
};

// The renderer's options shared by `render` and `validate`.
void add_splat_options(CLI::App* cmd, RenderArgs* a) {
  cmd->add_option("--particle-scale", a->splat.particle_scale, "Particle target at 1/S of the output: 1 (default), 2, 4 or 8");
  cmd->add_option("--upsample", a->splat.upsample, "Particle target upsampling: bilinear (default) or nearest-depth");
  cmd->add_option("--distance-storage", a->splat.distance_storage, "Distance map: float32 (default) or float16");
  cmd->add_option("--target-storage", a->splat.target_storage, "Particle target: float (default), 8bit or half (float16, a GPU's RGBA16F)");
  cmd->add_option("--fade", a->splat.fade, "Fade distance of the fading methods (soft, depth-fade), scene units (default 0.25)")->check(kFinite);
  cmd->add_option("--layers", a->splat.layers,
                  "Particle systems: joint (default: one target, every particle sorted) or separate (one target per system, composited back to front, as the article)");
}

// The backends of `sbv render`: the CPU renderer, or the OpenGL one where
// it was built (src/gl/).
struct Backend {
  sbv::SplatRenderer cpu;
#ifdef SBV_HAVE_GL
  std::unique_ptr<sbv::GlRenderer> gl;
#endif
  std::string device = "cpu";
  const sbv::ChannelImage& render(const sbv::Scene& scene, const ResolvedView& rv, double t, const sbv::SplatOptions& opt, sbv::SplatStats* st) {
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
  throw sbv::Error({"", "--backend"}, "this sbv was built without the OpenGL backend (libepoxy-dev, libegl-dev and libgl-dev were not found)");
#endif
}

int run_render(const RenderArgs& a, const std::string& out) {
  const sbv::SplatOptions opt = sbv::splat_options(a.splat);
  check_backend(a.backend);
  const sbv::Scene scene = sbv::load_gltf(a.view.scene, g_load_limits);
  const ResolvedView rv = resolve_view(scene, a.view);
  check_memory(pixels(rv) * sbv::kRenderBytesPerPixel, "--size", "rendering at " + std::to_string(rv.width) + "x" + std::to_string(rv.height));
  check_scene_memory(scene, pixels(rv) * sbv::kRenderBytesPerPixel, 1.0, "rendering");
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
  const std::string scene_hash = sbv::scene_content_hash(a.view.scene, g_load_limits);
  sbv::ProgressPrinter progress("render", g_progress);
  for (size_t f = 0; f < times.size(); ++f) {
    sbv::SplatStats st;
    const sbv::ChannelImage& img = backend.render(scene, rv, times[f], opt, &st);
    char name[64];
    if (a.frames.empty()) std::snprintf(name, sizeof name, "render");
    else std::snprintf(name, sizeof name, "render_%04zu", f);
    const sbv::ExrProvenance prov = provenance(scene, scene_hash, rv.camera, times[f], rv.width, rv.height);
    sbv::write_exr(out + "/" + name + ".exr", img, &prov);
    write_preview(out + "/" + name + ".png", img);
    frames.push_back({{"time", times[f]}, {"exr", a.out + "/" + name + ".exr"}, {"seconds", st.seconds},
                      {"opaque_pass", st.opaque_pass}, {"triangles", st.triangles}, {"particles", st.particles},
                      {"particles_drawn", st.particles_drawn}, {"culled_near", st.culled.near},
                      {"culled_frustum", st.culled.frustum}, {"culled_degenerate", st.culled.degenerate}, {"culled_behind", st.culled_behind},
                      {"fragments", st.fragments}, {"fragments_contributing", st.fragments_contributing},
                      {"target", {st.target_width, st.target_height}}});
    if (times.size() > 1) {
      char item[64];
      std::snprintf(item, sizeof item, "frame %zu/%zu, t = %.6g", f + 1, times.size(), times[f]);
      progress({f + 1, times.size(), item, ""});
    }
    if (!a.json && times.size() == 1)
      std::printf("render: %s on %s, %dx%d (particle target %dx%d) in %.3f s; %zu of %zu particles drawn, %llu fragments\nwrote %s/%s.exr and .png\n",
                  a.splat.method.c_str(), backend.device.c_str(), rv.width, rv.height, st.target_width, st.target_height, st.seconds, st.particles_drawn,
                  st.particles, (unsigned long long)st.fragments, a.out.c_str(), name);
  }
  if (a.json)
    std::cout << nlohmann::json{{"scene", a.view.scene}, {"method", a.splat.method}, {"backend", a.backend}, {"device", backend.device}, {"frames", frames}}
                     .dump(2)
              << "\n";
  else if (times.size() > 1) std::printf("wrote %zu frames to %s\n", times.size(), a.out.c_str());
  return kExitOk;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t comma = s.find(',', start);
    const std::string item = s.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!item.empty()) out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

// Writes results.json (last, atomically), report.html and, with --junit,
// JUnit XML; prints failures, warnings and the gate summary; returns the
// exit code: 2 if a gate failed, 1 if one warned or the run differs from
// the one the thresholds were set for, else 0.
int finish_run(nlohmann::json results, const sbv::ThresholdsFile& thresholds, const std::string& out, const std::string& shown,
               const std::string& junit, bool embed, bool json = false) {
  // --json: stdout carries one JSON summary; the text goes to stderr.
  std::FILE* text = json ? stderr : stdout;
  results["sbv_version"] = sbv::sbv_version();
  results["command_line"] = g_command_line;
  const sbv::GateSummary sum = sbv::add_verdict(results, thresholds);
  const std::vector<std::string> diffs = results["run_differences"];
  for (const auto& g : results["gates"]) {
    const std::string st = g.value("status", "failed");
    if (st != "failed" && st != "warned") continue;
    std::fprintf(text, "%s  %s  %s = %s, bound %s %s (%s)%s%s\n", st == "failed" ? "FAIL" : "WARN", g["method"].get<std::string>().c_str(),
                g["metric"].get<std::string>().c_str(), g.value("value", nlohmann::json(nullptr)).dump().c_str(),
                g["kind"] == "min" ? ">=" : "<=", (st == "warned" && g.contains("warn") ? g["warn"] : g["bound"]).dump().c_str(),
                g["reason"].get<std::string>().c_str(), g.contains("why") ? ("; " + g["why"].get<std::string>()).c_str() : "",
                g.contains("worst") ? ("; worst at t = " + g["worst"]["time"].dump() + ", pixel " + g["worst"]["pixel"].dump()).c_str() : "");
  }
  for (const std::string& d : diffs) std::fprintf(text, "WARN  run differs from the thresholds' run: %s\n", d.c_str());
  // --embed: every image inlined as a data: URI, one file to mail or attach.
  sbv::ImageSource src;
  if (embed)
    src = [&out](const std::string& rel) { return "data:image/png;base64," + sbv::html::base64(sbv::read_file(out + "/" + rel)); };
  sbv::write_file_atomic(out + "/report.html", sbv::html_report(results, src));
  if (!junit.empty()) sbv::write_file_atomic(junit, sbv::junit_xml(results["gates"], diffs, "sbv"));
  sbv::write_file_atomic(out + "/results.json", results.dump(1) + "\n");
  std::fprintf(text, "%zu gates: %d held, %d failed, %d warned, %d skipped; wrote %s/results.json and %s/report.html\n", results["gates"].size(),
              sum.held, sum.failed, sum.warned, sum.skipped, shown.c_str(), shown.c_str());
  if (json) {
    nlohmann::json j = {{"results", shown + "/results.json"}, {"report", shown + "/report.html"}, {"pass", results["pass"]},
                        {"gate_summary", results["gate_summary"]}, {"times", results["times"].size()}};
    if (results.contains("reference") && results["reference"].contains("cache")) j["reference_cache"] = results["reference"]["cache"];
    if (results.contains("shard")) j["shard"] = results["shard"];
    std::cout << j.dump(2) << "\n";
  }
  if (sum.failed) return kExitFailure;
  return sum.warned || !diffs.empty() ? kExitWarning : kExitOk;
}

// A thresholds file checked against what the run can gate on, before any
// work; no file: no gates.
sbv::ThresholdsFile thresholds_of(const std::string& path, const sbv::GateCatalog& catalog) {
  return path.empty() ? sbv::ThresholdsFile{} : sbv::load_thresholds(path, catalog);
}

// The console summary: one row per method, the columns of the metric
// groups that ran (validation.h: MetricGroup::columns).
void print_summary(const nlohmann::json& results, const std::vector<sbv::SplatMethod>& methods, std::FILE* text) {
  std::vector<const sbv::ConsoleColumn*> cols;
  for (const sbv::MetricGroup& g : sbv::metric_groups())
    for (const sbv::ConsoleColumn& c : g.columns) cols.push_back(&c);
  std::fprintf(text, "%-18s", "method");
  for (const sbv::ConsoleColumn* c : cols) std::fprintf(text, " %10s", c->label);
  std::fprintf(text, "\n");
  for (const sbv::SplatMethod m : methods) {
    const nlohmann::json& r = results["results"][m->name];
    std::fprintf(text, "%-18s", m->name);
    for (const sbv::ConsoleColumn* c : cols) {
      const nlohmann::json* v = sbv::json_at(c->method_level ? r : r["frames"][0], c->path);
      char b[32] = "-";
      if (v && v->is_number()) std::snprintf(b, sizeof b, v->is_number_integer() ? "%.0f" : "%.4g", v->get<double>());
      std::fprintf(text, " %10s", b);
    }
    std::fprintf(text, "\n");
  }
}

struct ValidateArgs {
  ViewArgs view;
  std::string frames;
  std::string methods;
  std::string thresholds;
  std::string metrics;
  std::string density = "article";
  RenderArgs render;  // particle scale, storage, upsampling, fade
  double ppd = 0;     // flip: pixels per degree (0: the papers' monitor)
  std::string budget_scale = "auto";
  std::string shard;            // K/N
  std::string reference_cache;  // folder
  std::string out;
  std::string junit;
  bool embed = false;
  bool json = false;
};

// The heatmaps' scales, shared by every method of a run so that colours
// compare: |alpha error| on a log scale over 4 decades below the largest
// over all methods (first frame), inferno; HDR-FLIP linear over [0, 1],
// magma (as NVIDIA's tool shows it).
struct HeatScales {
  sbv::HeatScale alpha{1e-6, 4};
  sbv::HeatScale flip{1.0, 0};
};
constexpr sbv::ColourMap kAlphaMap = sbv::ColourMap::inferno, kFlipMap = sbv::ColourMap::magma;

double max_abs_alpha_error(const sbv::ChannelImage& error) {
  double m = 0;
  const int ca = error.channel("A_error");
  for (int y = 0; y < error.height; ++y)
    for (int x = 0; x < error.width; ++x) {
      const double e = std::abs(error.at(x, y, ca));
      if (std::isfinite(e)) m = std::max(m, e);
    }
  return m;
}

// Writes the colour bars beside results.json; returns what results.json
// records of the scales ("heatmaps"), which the report labels.
nlohmann::json write_heat_legends(const std::string& out, const HeatScales& s, bool flip) {
  auto scale = [](const sbv::HeatScale& h, sbv::ColourMap m, const std::string& file) {
    return nlohmann::json{{"max", h.max}, {"decades", h.decades}, {"colour_map", sbv::to_string(m)}, {"legend", file}};
  };
  nlohmann::json j = {{"alpha_error", scale(s.alpha, kAlphaMap, "legend_inferno.png")}};
  sbv::write_colour_bar_png(out + "/legend_inferno.png", kAlphaMap);
  if (flip) {
    j["flip"] = scale(s.flip, kFlipMap, "legend_magma.png");
    sbv::write_colour_bar_png(out + "/legend_magma.png", kFlipMap);
  }
  return j;
}

// One method's (or a candidate's) pictures: render.exr/.png, error.exr and
// alpha_error.png (and flip.png), colour-mapped on the run's shared scales.
void write_method_images(const std::string& dir, const sbv::ChannelImage& render, sbv::ChannelImage error,
                         const sbv::ExrProvenance& prov, const HeatScales& scales, const sbv::Plane<float>& flip = {}) {
  sbv::make_dirs(dir);
  sbv::write_exr(dir + "/render.exr", render, &prov);
  write_preview(dir + "/render.png", render);
  if (flip.size() == size_t(error.width) * size_t(error.height) && flip.size() > 0) {
    // HDR-FLIP: a channel of error.exr and a magma map.
    sbv::ChannelImage e = error;
    e.names.push_back("flip");
    e.data.resize(0);
    for (size_t p = 0; p < flip.size(); ++p) {
      for (size_t c = 0; c < error.names.size(); ++c) e.data.push_back(error.data[p * error.names.size() + c]);
      e.data.push_back(flip.data[p]);
    }
    error = std::move(e);
    const std::vector<double> fv(flip.data.begin(), flip.data.end());
    sbv::write_heatmap_png(dir + "/flip.png", fv, flip.width, flip.height, scales.flip, kFlipMap, "HDR-FLIP, 0 to 1 linear, magma");
  }
  sbv::write_exr(dir + "/error.exr", error, &prov);
  std::vector<double> ae(size_t(error.width) * size_t(error.height));
  const int ca = error.channel("A_error");
  for (int y = 0; y < error.height; ++y)
    for (int x = 0; x < error.width; ++x) ae[size_t(y) * size_t(error.width) + size_t(x)] = std::abs(error.at(x, y, ca));
  char desc[160];
  std::snprintf(desc, sizeof desc, "|alpha error|, log scale from %.3g to %.3g (%d decades), inferno", scales.alpha.max * std::pow(10.0, -scales.alpha.decades),
                scales.alpha.max, scales.alpha.decades);
  sbv::write_heatmap_png(dir + "/alpha_error.png", ae, error.width, error.height, scales.alpha, kAlphaMap, desc);
}

int run_validate(const ValidateArgs& a, const std::string& out) {
  const sbv::ThresholdsFile thresholds = thresholds_of(a.thresholds, sbv::validate_gate_catalog());
  sbv::ValidateOptions vo;
  vo.fraction = sbv::fraction_requests(thresholds);
  vo.flip_viewing.ppd_override = a.ppd;
  if (a.budget_scale != "auto") {
    const std::string& b = a.budget_scale;
    if (b != "1" && b != "2" && b != "4" && b != "8") throw sbv::Error({"", "--budget-scale"}, "expected auto, 1, 2, 4 or 8; got \"" + b + "\"");
    vo.budget_scale = std::stoi(b);
  }
  RenderArgs ra = a.render;
  ra.splat.method = "spherical";
  vo.base = sbv::splat_options(ra.splat);
  vo.methods = sbv::splat_methods_named(split_list(a.methods));
  if (vo.methods.empty())
    for (const sbv::SplatMethodInfo& m : sbv::splat_methods()) vo.methods.push_back(&m);
  vo.metrics = sbv::metric_groups_named(split_list(a.metrics));
  vo.density = sbv::density_model(a.density);
  const sbv::Scene scene = sbv::load_gltf(a.view.scene, g_load_limits);
  const ResolvedView rv = resolve_view(scene, a.view);
  vo.camera = rv.camera;
  vo.width = rv.width;
  vo.height = rv.height;
  vo.times = a.frames.empty() ? std::vector<double>{a.view.time} : parse_frames(a.frames);
  nlohmann::json shard = nullptr;
  if (!a.shard.empty()) {
    // Shard K of N owns a contiguous run of the frames and starts as many
    // frames early as popping and temporal FLIP read back (warm-up frames,
    // rendered, not reported): merged shards equal the whole run.
    int k = 0, n = 0;
    char extra = 0;
    if (std::sscanf(a.shard.c_str(), "%d/%d%c", &k, &n, &extra) != 2)
      throw sbv::Error({"", "--shard"}, "expected K/N (shard K of N, 1-based), got \"" + a.shard + "\"");
    const sbv::ShardRange r = sbv::shard_range(vo.times.size(), k, n, sbv::metrics_history(vo.metrics));
    std::vector<double> warm(vo.times.begin() + ptrdiff_t(r.first - r.warmup), vo.times.begin() + ptrdiff_t(r.first));
    shard = {{"index", k}, {"count", n}, {"frames", {r.first, r.end}}, {"of_frames", vo.times.size()}, {"warmup_times", warm},
             {"all_times", vo.times}};
    vo.times = std::vector<double>(vo.times.begin() + ptrdiff_t(r.first - r.warmup), vo.times.begin() + ptrdiff_t(r.end));
    vo.warmup = r.warmup;
  }
  // What the results come from, read once before the work: its scene hash
  // also keys the reference cache and goes into every EXR.
  const nlohmann::json run_prov = sbv::run_provenance(a.view.scene, g_load_limits, a.thresholds, g_image_options);
  const std::string scene_hash = run_prov["scene"]["hash"].get<std::string>();
  sbv::ReferenceCache cache;
  if (!a.reference_cache.empty()) {
    std::error_code ec;
    if (std::filesystem::exists(a.reference_cache, ec) && !std::filesystem::is_directory(a.reference_cache, ec))
      throw sbv::Error({"", "--reference-cache"}, "\"" + sbv::printable(a.reference_cache) + "\" exists and is not a folder");
    cache.dir = a.reference_cache;
    cache.scene_key = scene_hash;
    vo.reference_cache = &cache;
  }
  // Frames are streamed: images cost per pixel and method once; each frame
  // adds only its results (about 64 KiB per method).
  const double image_bytes = pixels(rv) * 1434.0 * double(vo.methods.size());
  const double results_bytes = 65536.0 * double(vo.times.size()) * double(vo.methods.size());
  check_memory(image_bytes + results_bytes, results_bytes > image_bytes ? "--frames" : "--size",
               "validating " + std::to_string(vo.methods.size()) + " methods at " + std::to_string(rv.width) + "x" +
                   std::to_string(rv.height) + " over " + std::to_string(vo.times.size()) + " frame(s)");
  check_scene_memory(scene, image_bytes + results_bytes, double(vo.methods.size()) + 1.0, "validating " + std::to_string(vo.methods.size()) + " methods");
  sbv::ProgressPrinter progress("validate", g_progress);
  vo.progress = progress.fn();
  const sbv::ExrProvenance prov = provenance(scene, scene_hash, vo.camera, vo.times[vo.warmup], vo.width, vo.height);
  // The pictures (all of the first measured frame) and error images on
  // shared scales, written by a thread of their own while the other frames
  // are measured (mostly waiting on the file system, which the frames do
  // not), then the results.
  HeatScales scales;
  bool flip = false;
  std::thread writer;
  std::exception_ptr write_error;
  vo.on_pictures = [&](const sbv::ValidateOutput& pics) -> std::function<void()> {
    for (const auto& [name, im] : pics.images) {
      scales.alpha.max = std::max(scales.alpha.max, max_abs_alpha_error(im.error));
      flip |= im.flip.size() > 0;
    }
    writer = std::thread([&, p = &pics] {
      try {
        sbv::write_exr(out + "/reference.exr", p->reference, &prov);
        write_preview(out + "/reference.png", p->reference);
        for (const auto& [name, im] : p->images) write_method_images(out + "/" + name, im.render, im.error, prov, scales, im.flip);
      } catch (...) {
        write_error = std::current_exception();
      }
    });
    return [&] { writer.join(); };
  };
  const sbv::ValidateOutput vr = sbv::run_validation(scene, vo);
  if (write_error) std::rethrow_exception(write_error);
  nlohmann::json results = vr.results;
  for (const std::string& r : cache.rejected)
    std::fprintf(stderr, "sbv: warning: --reference-cache: %s; rendered again and replaced\n", sbv::printable(r).c_str());
  results["heatmaps"] = write_heat_legends(out, scales, flip);
  if (!shard.is_null()) results["shard"] = shard;
  results["provenance"] = run_prov;
  print_summary(results, vo.methods, a.json ? stderr : stdout);
  return finish_run(results, thresholds, out, a.out, a.junit, a.embed, a.json);
}

struct MergeArgs {
  std::vector<std::string> inputs;
  std::string thresholds;
  std::string out;
  std::string junit;
  bool embed = false;
  bool json = false;
};

int run_merge(const MergeArgs& a, const std::string& out) {
  const sbv::ThresholdsFile thresholds = thresholds_of(a.thresholds, sbv::validate_gate_catalog());
  std::vector<sbv::ShardFile> shards;
  for (const std::string& p : a.inputs) shards.push_back(sbv::read_shard(p));
  nlohmann::json merged = sbv::merge_shards(shards);
  merged["provenance"]["thresholds"] =
      a.thresholds.empty() ? nlohmann::json(nullptr) : sbv::file_provenance(a.thresholds, sbv::JsonLimits{}.max_bytes);
  // Fraction gates read per-pixel counts that a shard computes only for the
  // thresholds it was given: shards run without this file cannot be gated
  // by it (every fraction gate would read "not computed").
  if (!sbv::fraction_requests(thresholds).empty())
    for (const sbv::ShardFile& s : shards) {
      const nlohmann::json& t = s.j["provenance"].value("thresholds", nlohmann::json(nullptr));
      if (!t.is_object() || t.value("hash", "") != merged["provenance"]["thresholds"]["hash"])
        throw sbv::Error({"", "--thresholds"}, "its fraction gates need the per-pixel counts each shard computes for them, and " + s.path +
                                                   " was run " + (t.is_object() ? "with other thresholds" : "without thresholds") +
                                                   ": run every validate --shard with --thresholds " + a.thresholds);
    }
  // The pictures are the first frame's: shard 1's, copied beside the results.
  const sbv::ShardFile& first = *std::min_element(shards.begin(), shards.end(), [](const sbv::ShardFile& x, const sbv::ShardFile& y) { return x.index < y.index; });
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(first.path).parent_path();
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir.empty() ? fs::path(".") : dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name == "results.json" || name == "report.html" || name.rfind(".", 0) == 0) continue;
    fs::copy(e.path(), fs::path(out) / name, fs::copy_options::recursive | fs::copy_options::overwrite_existing, ec);
    if (ec) throw sbv::Error({out + "/" + name, ""}, "cannot copy from " + e.path().string() + ": " + ec.message(), sbv::ErrorKind::output);
  }
  std::vector<sbv::SplatMethod> methods;
  for (const auto& name : merged["options"]["methods"])
    if (const sbv::SplatMethod sm = sbv::find_splat_method(name.get<std::string>())) methods.push_back(sm);
  std::fprintf(stderr, "merge: %zu shards, %zu frames, %zu methods\n", shards.size(), merged["times"].size(), methods.size());
  print_summary(merged, methods, a.json ? stderr : stdout);
  return finish_run(merged, thresholds, out, a.out, a.junit, a.embed, a.json);
}

struct ParetoArgs {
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

// A comma-separated option's items, each one of `names` (mapped to its
// value); throws sbv::Error naming the option.
template <class T>
std::vector<T> list_option(const std::string& text, const std::string& option, const std::vector<std::pair<std::string, T>>& names) {
  std::vector<T> out;
  for (const std::string& item : split_list(text)) {
    bool found = false;
    for (const auto& [n, v] : names)
      if (item == n) out.push_back(v), found = true;
    if (!found) {
      std::string expected;
      for (const auto& nv : names) expected += (expected.empty() ? "" : ", ") + nv.first;
      throw sbv::Error({"", option}, "unknown value \"" + item + "\"; expected a comma-separated list of " + expected);
    }
  }
  if (out.empty()) throw sbv::Error({"", option}, "expected at least one value");
  return out;
}

int run_pareto(const ParetoArgs& a, const std::string& out) {
  sbv::ParetoOptions po;
  po.methods = sbv::splat_methods_named(split_list(a.methods));
  po.scales = list_option<int>(a.scales, "--scales", {{"1", 1}, {"2", 2}, {"4", 4}, {"8", 8}});
  po.upsample = list_option<sbv::Upsample>(a.upsample, "--upsample", {{"bilinear", sbv::Upsample::bilinear}, {"nearest-depth", sbv::Upsample::nearest_depth}});
  po.target_8bit = list_option<bool>(a.target_storage, "--target-storage", {{"float", false}, {"8bit", true}});
  po.distance_half = list_option<bool>(a.distance_storage, "--distance-storage", {{"float32", false}, {"float16", true}});
  po.measures = split_list(a.measures);
  for (const std::string& m : po.measures)
    if (!sbv::find_pareto_measure(m))
      throw sbv::Error({"", "--measures"}, "unknown measure \"" + m + "\"; expected " + sbv::pareto_measure_names());
  if (a.repeats < 1) throw sbv::Error({"", "--repeats"}, "expected at least 1");
  po.repeats = a.repeats;
  po.density = sbv::density_model(a.density);
  const sbv::Scene scene = sbv::load_gltf(a.view.scene, g_load_limits);
  ViewArgs view = a.view;
  const ResolvedView rv = [&] {
    if (!view.size.empty()) return resolve_view(scene, view);
    ResolvedView r;  // the sweep's default: 256 rows (README: Run time against error)
    r.camera = sbv::find_camera(scene, view.camera);
    sbv::default_image_size(scene.cameras[size_t(r.camera)], 256, &r.width, &r.height);
    return r;
  }();
  po.camera = rv.camera;
  po.width = rv.width;
  po.height = rv.height;
  po.times = a.frames.empty() ? std::vector<double>{a.view.time} : parse_frames(a.frames);
  const size_t methods = po.methods.empty() ? sbv::splat_methods().size() : po.methods.size();
  check_memory(pixels(rv) * 1434.0 * double(methods) + 65536.0 * double(po.times.size() * methods), "--size",
               "the sweep at " + std::to_string(rv.width) + "x" + std::to_string(rv.height));
  sbv::ProgressPrinter progress("pareto", g_progress);
  po.progress = progress.fn();
  nlohmann::json j = sbv::run_pareto(scene, po);
  j["command_line"] = g_command_line;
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
  return kExitOk;
}

struct ScalingArgs {
  std::string axes;
  bool quick = false;
  int repeats = 3;
  std::string out;
};

int run_scaling(const ScalingArgs& a, const std::string& out) {
  sbv::ScalingOptions so;
  so.axes = split_list(a.axes);
  for (const std::string& x : so.axes)
    if (!sbv::find_scaling_axis(x)) throw sbv::Error({"", "--axes"}, "unknown axis \"" + x + "\"; expected " + sbv::scaling_axis_names());
  if (a.repeats < 1) throw sbv::Error({"", "--repeats"}, "expected at least 1");
  so.repeats = a.repeats;
  so.quick = a.quick;
  sbv::ProgressPrinter progress("scaling", g_progress);
  so.progress = progress.fn();
  nlohmann::json j = sbv::run_scaling(so);
  j["command_line"] = g_command_line;
  for (const auto& axis : j["axes"]) {
    std::printf("%s (exponent: reference %s, renderer %s)\n", axis["axis"].get<std::string>().c_str(), axis["exponent"]["reference"].dump().c_str(),
                axis["exponent"]["renderer"].dump().c_str());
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
  return kExitOk;
}

struct CheckArgs {
  ViewArgs view;
  std::string candidate;
  std::string frames;
  std::string thresholds;
  std::string out;
  std::string junit;
  bool embed = false;
  bool flip_y = false;
  std::string depth = "euclidean";
  std::vector<std::string> channels;  // CONTRACT=FILE_CHANNEL
  std::string density = "article";
  int spp = 1;
  bool radiance = false;
};


int run_check(const CheckArgs& a, const std::string& out) {
  const sbv::ThresholdsFile thresholds =
      a.thresholds.empty() ? sbv::default_check_thresholds(a.radiance) : thresholds_of(a.thresholds, sbv::check_gate_catalog());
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
  const sbv::Scene scene = sbv::load_gltf(a.view.scene, g_load_limits);
  co.camera = sbv::find_camera(scene, a.view.camera);
  const sbv::ChannelImage first = sbv::read_image(co.files.front());
  check_memory(double(first.width) * double(first.height) * 256.0, "--candidate",
               "checking a " + std::to_string(first.width) + "x" + std::to_string(first.height) + " candidate");
  nlohmann::json run_prov = sbv::run_provenance(a.view.scene, g_load_limits, a.thresholds, g_image_options);
  const sbv::CheckOutput r = sbv::run_check(scene, co);
  const sbv::ExrProvenance prov =
      provenance(scene, run_prov["scene"]["hash"].get<std::string>(), co.camera, co.times.front(), first.width, first.height);
  sbv::write_exr(out + "/reference.exr", r.reference, &prov);
  write_preview(out + "/reference.png", r.reference);
  HeatScales scales;
  scales.alpha.max = std::max(scales.alpha.max, max_abs_alpha_error(r.error));
  write_method_images(out + "/candidate", r.candidate, r.error, prov, scales, r.flip);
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
  return finish_run(results, thresholds, out, a.out, a.junit, a.embed);
}

struct CameraArgs {
  ViewArgs view;
  bool json = false;
  std::string particles;  // FILE.json or FILE.bin
};

// `sbv camera`: the view as sbv renders it, for another renderer.
int run_camera(const CameraArgs& a) {
  const sbv::Scene scene = sbv::load_gltf(a.view.scene, g_load_limits);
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
  return kExitOk;
}

}  // namespace

// The numerical stress table: every row of kStressCases, its worst error
// and its bound, then the same row under its planted fault, which must
// exceed the bound; exit 2 (failure) if a row exceeds its bound or its
// fault goes unseen. `scenes_dir`: also write each row's glTF file there.
int run_stress(bool json, const std::string& scenes_dir) {
  nlohmann::json rows = nlohmann::json::array();
  bool ok = true;
  if (!scenes_dir.empty()) {
    for (size_t i = 0; i < sbv::kStressCaseCount; ++i) {
      std::string name = sbv::kStressCases[i].name;
      for (char& ch : name)
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '-';
      sbv::write_file_atomic(scenes_dir + "/" + name + ".gltf", sbv::kStressCases[i].scene());
    }
  }
  if (!json) std::printf("%-22s %10s %9s %7s  %-19s %10s  %s\n", "case", "worst", "bound", "samples", "planted fault", "its worst", "compared");
  for (size_t i = 0; i < sbv::kStressCaseCount; ++i) {
    const sbv::StressCase& c = sbv::kStressCases[i];
    const sbv::StressResult r = c.run(sbv::Fault::none);
    const sbv::StressResult f = c.run(c.fault);
    const bool pass = r.worst <= c.bound, caught = f.worst > c.bound;
    ok &= pass && caught;
    rows.push_back({{"case", c.name}, {"worst", r.worst}, {"bound", c.bound}, {"samples", r.samples}, {"what", c.what}, {"pass", pass},
                    {"fault", sbv::to_string(c.fault)}, {"fault_worst", f.worst}, {"fault_caught", caught}});
    if (!json)
      std::printf("%-22s %10.3g %9.3g %7zu  %-19s %10.3g  %s%s%s\n", c.name, r.worst, c.bound, r.samples, sbv::to_string(c.fault), f.worst,
                  c.what, pass ? "" : "  EXCEEDED", caught ? "" : "  FAULT NOT CAUGHT");
  }
  if (json) std::printf("%s\n", rows.dump(1).c_str());
  return ok ? kExitOk : kExitFailure;
}

// The density models' table (shade/volume.h) for --help.
std::string density_help() { return sbv::row_help(sbv::density_models()); }

// The depth conventions' table (metrics/check.h) for --help.
std::string depth_help() { return sbv::row_help(sbv::depth_conventions()); }

// The method table (splat/method.h) as text, the README's Markdown table, or JSON.
int run_methods(const std::string& format) {
  if (format == "json") {
    nlohmann::json rows = nlohmann::json::array();
    for (const sbv::SplatMethodInfo& m : sbv::splat_methods()) {
      nlohmann::json absent = nlohmann::json::object();
      for (const sbv::AbsentStage& a : m.absent)
        if (a.stage) absent[a.stage] = a.note;
      rows.push_back({{"name", m.name}, {"quad", sbv::to_string(m.quad)}, {"interval", m.has_interval}, {"coverage", m.coverage},
                      {"help", m.help}, {"source", m.source}, {"expected_error", m.expected}, {"absent_budget_stages", absent}});
    }
    std::printf("%s\n", rows.dump(1).c_str());
  } else if (format == "markdown") {
    auto cell = [](const char* s) {  // a table cell: '|' escaped
      std::string o;
      for (const char* c = s; *c; ++c) o += *c == '|' ? std::string("\\|") : std::string(1, *c);
      return o;
    };
    std::printf("| method | quad | coverage | Δs | per fragment | source | expected to get wrong |\n|---|---|---|---|---|---|---|\n");
    for (const sbv::SplatMethodInfo& m : sbv::splat_methods())
      std::printf("| `%s` | %s | %s | %s | %s | %s | %s |\n", m.name, sbv::to_string(m.quad), cell(m.coverage).c_str(),
                  m.has_interval ? "clipped interval" : "full chord", cell(m.help).c_str(), cell(m.source).c_str(), cell(m.expected).c_str());
  } else {
    for (const sbv::SplatMethodInfo& m : sbv::splat_methods())
      std::printf("%-18s %s\n%-18s quad: %s; coverage: %s; %s\n%-18s source: %s\n%-18s expected error: %s\n", m.name, m.help, "",
                  sbv::to_string(m.quad), m.coverage, m.has_interval ? "clipped interval" : "full chord", "", m.source, "", m.expected);
  }
  return kExitOk;
}

int main(int argc, char** argv) {
  sbv::keep_freed_memory();
  sbv::back_heap_with_huge_pages();
  CLI::App app{"sbv - how wrong is a particle-splatting renderer, where, and at what cost"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("sbv ") + sbv::sbv_build_id());
  // Global options are accepted before or after the subcommand.
  app.fallthrough();

  InfoArgs info;
  CLI::App* info_cmd = app.add_subcommand("info", "Summarise a glTF scene: meshes, particles, cameras, lights, animations");
  info_cmd->add_option("scene", info.scene, "glTF 2.0 scene (.gltf or .glb)")->required();
  info_cmd->add_flag("--json", info.json, "Print JSON instead of text");

  ReferenceArgs ref;
  CLI::App* ref_cmd = app.add_subcommand("reference", "Exact reference (surfaces on Embree, particles in double): writes DIR/reference.exr and DIR/reference.png");
  add_view_options(ref_cmd, &ref.view);
  ref_cmd->add_option("--spp", ref.spp, "N: N x N stratified samples per pixel (default 1: the pixel centre)");
  ref_cmd->add_option("--density", ref.density, "Density model (default article): " + density_help());
  ref_cmd->add_option("--spheres", ref.spheres,
                      "How each ray finds the particles it may meet (default bins; every search, the same bits): " +
                          sbv::row_help(sbv::sphere_searches()));
  ref_cmd->add_option("--out", ref.out, "Output folder (created if missing)")->required();
  ref_cmd->add_flag("--json", ref.json, "Print a JSON summary (time, rays, hits per ray, what was skipped)");

  RenderArgs rnd;
  CLI::App* render_cmd = app.add_subcommand("render", "Splatting renderer: writes DIR/render.exr and .png (or render_NNNN.* per frame)");
  add_view_options(render_cmd, &rnd.view);
  render_cmd->add_option("--frames", rnd.frames, "Render times START:END:STEP (seconds) instead of --time");
  render_cmd->add_option("--method", rnd.splat.method, "Fragment method (default spherical): " + sbv::splat_method_names() + "; `sbv methods` describes them");
  add_splat_options(render_cmd, &rnd);
  render_cmd->add_option("--backend", rnd.backend,
                          "Renderer: cpu (default: sbv's deterministic CPU renderer) or gl (the same pipeline in OpenGL 4.3 with GLSL, headless through EGL"
#ifndef SBV_HAVE_GL
                          "; not built into this sbv"
#endif
                          ")");
  render_cmd->add_option("--out", rnd.out, "Output folder (created if missing)")->required();
  render_cmd->add_flag("--json", rnd.json, "Print JSON statistics per frame");

  ValidateArgs val;
  CLI::App* val_cmd = app.add_subcommand("validate", "Exact reference once per camera and time, every method rendered and measured; results.json, report.html, error images");
  add_view_options(val_cmd, &val.view);
  val_cmd->add_option("--frames", val.frames, "Times START:END:STEP (seconds) instead of --time; popping needs two or more");
  val_cmd->add_option("--methods", val.methods, "Comma-separated methods (default all): " + sbv::splat_method_names());
  val_cmd->add_option("--thresholds", val.thresholds, "Thresholds file (JSON, README: Thresholds); exit 2 if a bound is exceeded, 1 if only a warning bound is");
  val_cmd->add_option("--metrics", val.metrics, "Comma-separated metric groups (default all): " + sbv::metric_group_names());
  val_cmd->add_option("--density", val.density, "Reference density model (default article): " + density_help());
  add_splat_options(val_cmd, &val.render);
  val_cmd->add_option("--ppd", val.ppd, "flip: pixels per degree of the observer (default 67.02: a 0.7 m wide 3840-pixel monitor at 0.7 m)")
      ->check(kFinite & CLI::PositiveNumber);
  val_cmd->add_option("--budget-scale", val.budget_scale,
                      "budget: its renders at 1/S of the output: auto (default: the least S giving at most " +
                          std::to_string(sbv::kBudgetAutoRows) + " rows), 1, 2, 4 or 8");
  val_cmd->add_option("--shard", val.shard,
                      "Measure only shard K of N of the frames (K/N, 1-based, contiguous), starting as many frames early as popping "
                      "and temporal FLIP need; sbv merge joins the shards' results");
  val_cmd->add_option("--reference-cache", val.reference_cache,
                      "Folder of exact reference frames shared between runs and jobs: a frame found there is read, one missing is "
                      "rendered and added (keyed by scene content, camera, time, size, density, sbv version)");
  val_cmd->add_option("--junit", val.junit, "Also write the gates as JUnit XML to this file");
  val_cmd->add_flag("--embed", val.embed, "report.html with its images inlined: one self-contained file");
  val_cmd->add_flag("--json", val.json, "Print a JSON summary on stdout (outputs, gate summary, shard, reference cache hits and misses)");
  val_cmd->add_option("--out", val.out, "Output folder (created if missing)")->required();

  MergeArgs mrg;
  CLI::App* mrg_cmd = app.add_subcommand("merge", "Join the results.json of validate --shard runs into one results.json and report, gates evaluated on the whole");
  mrg_cmd->add_option("results", mrg.inputs, "The shards' results.json files (every shard of one run, any order)")->required()->check(CLI::ExistingFile);
  mrg_cmd->add_option("--thresholds", mrg.thresholds, "Thresholds file (JSON, README: Thresholds), evaluated on the merged results");
  mrg_cmd->add_option("--junit", mrg.junit, "Also write the gates as JUnit XML to this file");
  mrg_cmd->add_flag("--embed", mrg.embed, "report.html with its images inlined: one self-contained file");
  mrg_cmd->add_flag("--json", mrg.json, "Print a JSON summary on stdout");
  mrg_cmd->add_option("--out", mrg.out, "Output folder (created if missing)")->required();

  CheckArgs chk;
  CLI::App* chk_cmd = app.add_subcommand("check", "Check another renderer's EXR (channels A or transmittance; optional tau, distance, R G B) against the exact reference");
  add_view_options(chk_cmd, &chk.view, false);  // the size is the candidate's
  chk_cmd->add_option("--candidate", chk.candidate, "The EXR to check, or a pattern with one %d conversion (dir/frame_%04d.exr, frame 0 first) with --frames")->required();
  chk_cmd->add_option("--frames", chk.frames, "Times START:END:STEP of the candidate's frames (popping and per-frame errors)");
  chk_cmd->add_flag("--flip-y", chk.flip_y, "The candidate's rows are bottom-up (OpenGL read-back order)");
  chk_cmd->add_option("--depth", chk.depth, "How the distance channel is encoded (default euclidean): " + depth_help());
  chk_cmd->add_option("--channel", chk.channels, "CHANNEL=NAME: take sbv's CHANNEL (A, transmittance, tau, distance, R, G, B) from the file's channel NAME; parts of a multi-part EXR are PART.CHANNEL (repeatable)");
  chk_cmd->add_option("--density", chk.density, "Reference density model (default article): " + density_help());
  chk_cmd->add_option("--spp", chk.spp, "Reference samples per pixel: N x N stratified (default 1: the pixel centre)");
  chk_cmd->add_flag("--radiance", chk.radiance, "Also check R G B (they can only match sbv's own shading model; off by default)");
  chk_cmd->add_option("--thresholds", chk.thresholds, "Thresholds file (default bounds: README)");
  chk_cmd->add_option("--junit", chk.junit, "Also write the gates as JUnit XML to this file");
  chk_cmd->add_flag("--embed", chk.embed, "report.html with its images inlined: one self-contained file");
  chk_cmd->add_option("--out", chk.out, "Output folder (created if missing)")->required();

  ParetoArgs par;
  CLI::App* par_cmd = app.add_subcommand("pareto", "Run time against error over a grid of renderer configurations: pareto.json, pareto.html, a plot per error measure with its Pareto front");
  add_view_options(par_cmd, &par.view);
  par_cmd->get_option("--size")->description("Image size WIDTHxHEIGHT (default: 256 rows, width from the camera's aspect ratio)");
  par_cmd->add_option("--frames", par.frames, "Times START:END:STEP (seconds) instead of --time; popping needs two or more");
  par_cmd->add_option("--methods", par.methods, "Comma-separated methods (default all): " + sbv::splat_method_names());
  par_cmd->add_option("--scales", par.scales, "Particle target scales, comma-separated among 1, 2, 4, 8 (default 1,2,4,8)");
  par_cmd->add_option("--upsample", par.upsample, "Upsampling filters: bilinear, nearest-depth (default both)");
  par_cmd->add_option("--target-storage", par.target_storage, "Particle target storages: float, 8bit (default both)");
  par_cmd->add_option("--distance-storage", par.distance_storage, "Distance map storages: float32, float16 (default both)");
  par_cmd->add_option("--measures", par.measures, "Error measures (default all the frames allow, but flip): " + sbv::row_help(sbv::pareto_measures()));
  par_cmd->add_option("--repeats", par.repeats, "Timed renders per configuration after one warm-up (default 5); the median is reported");
  par_cmd->add_option("--density", par.density, "Reference density model (default article): " + density_help());
  par_cmd->add_option("--out", par.out, "Output folder (created if missing)")->required();

  ScalingArgs sca;
  CLI::App* sca_cmd = app.add_subcommand("scaling", "Cost of the reference and the renderer against particle count, pixels and triangles on generated scenes: fitted exponents, peak memory; scaling.json, scaling.html, a plot per axis");
  sca_cmd->add_option("--axes", sca.axes, "Comma-separated axes (default all): " + sbv::row_help(sbv::scaling_axes()));
  sca_cmd->add_flag("--quick", sca.quick, "The smaller sizes only (up to 1e5 particles or triangles, 512^2 pixels)");
  sca_cmd->add_option("--repeats", sca.repeats, "Timed renderer renders per point after one warm-up (default 3); the median is reported");
  sca_cmd->add_option("--out", sca.out, "Output folder (created if missing)")->required();

  CameraArgs cam;
  CLI::App* cam_cmd = app.add_subcommand("camera", "The view as sbv renders it: matrices (OpenGL and zero-to-one), fov, near/far, pixel-centre rule; optionally the visible particles");
  add_view_options(cam_cmd, &cam.view);
  cam_cmd->add_flag("--json", cam.json, "Print JSON (the matrices) instead of a summary");
  cam_cmd->add_option("--particles", cam.particles, "Write the view's particles in camera space to FILE.json, or FILE.bin (binary, layout in README)");

  std::string methods_format = "text";
  CLI::App* methods_cmd = app.add_subcommand("methods", "The splatting methods' table: quad, coverage, interval, source, what each gets wrong");
  methods_cmd->add_option("--format", methods_format, "text (default), markdown (the README's table) or json")
      ->check(CLI::IsMember({"text", "markdown", "json"}));

  bool stress_json = false;
  CLI::App* stress_cmd = app.add_subcommand("stress", "Numerical stress table of the exact reference: worst relative error per case against long double, and its bound; exit 2 if one is exceeded");
  stress_cmd->add_flag("--json", stress_json, "Print JSON rows instead of the table");
  std::string stress_scenes;
  stress_cmd->add_option("--scenes", stress_scenes, "Also write each row's glTF file into this existing folder (for `sbv reference`)")
      ->check(CLI::ExistingDirectory);

  app.add_option("--max-memory", g_max_memory_gib, "Refuse runs estimated to need more than this many GiB (default: 80% of physical memory)")
      ->check(kFinite & CLI::PositiveNumber);
  app.add_flag("--allow-outside-uris", g_load_limits.allow_outside_uris,
               "Let buffer and image URIs name files outside the scene's folder (default: only data: URIs and files below it)");
  int threads = 0;
  app.add_option("--threads", threads, "Worker threads, 1 or more (default: all cores); output is the same for any count")
      ->check(CLI::PositiveNumber);
  std::string progress = "auto";
  bool quiet = false;
  app.add_option("--progress", progress,
                 "Progress of long work on stderr: auto (default: redrawn in place on a terminal, plain lines otherwise), lines, json "
                 "(one object per line) or none")
      ->check(CLI::IsMember({"auto", "lines", "json", "none"}));
  app.add_flag("--quiet", quiet, "No progress (--progress none)");

  for (int i = 0; i < argc; ++i) {
    const std::string arg = argv[i];
    g_command_line += (i ? " " : "") + arg;
    if (arg == "--out" || arg == "--threads" || arg == "--junit" || arg == "--progress" || arg == "--shard" || arg == "--reference-cache") {
      ++i;
      if (i < argc) g_command_line += " " + std::string(argv[i]);
      continue;
    }
    if (arg == "--json" || arg == "--quiet" || arg.rfind("--progress=", 0) == 0 || arg.rfind("--out=", 0) == 0 || arg.rfind("--threads=", 0) == 0 || arg.rfind("--junit=", 0) == 0 ||
        arg.rfind("--shard=", 0) == 0 || arg.rfind("--reference-cache=", 0) == 0)
      continue;
    g_image_options += i == 0 ? std::string("sbv") : " " + arg;  // the same options from any path to sbv
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitBadInput;  // CLI11 printed the usage error
  }
  g_progress = quiet ? sbv::ProgressStyle::quiet : sbv::progress_style(progress, ::isatty(2));
  std::unique_ptr<tbb::global_control> thread_limit;
  if (threads > 0) thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));
  try {
    if (*info_cmd) return run_info(info);
    // Commands that write a folder: staged, moved into place when the run
    // finished (also when a gate failed: the results say which). A folder
    // holding one of the run's inputs is refused, not replaced.
    auto with = [](std::vector<std::string> v, const std::string& s) {
      v.push_back(s);
      return v;
    };
    // Output files beside the folder (--junit) are checked against the
    // inputs and the folder before any work, as the folder is.
    auto staged = [](const std::string& dir, const std::vector<std::string>& inputs, const auto& run,
                     const std::vector<std::pair<std::string, std::string>>& files = {}) {
      sbv::check_output_paths(dir, inputs, files);
      sbv::OutputRun out(dir, inputs, "build: " + std::string(sbv::sbv_build_id()) + "\ncommand: " + g_command_line);
      const int rc = run(out.path());
      if (rc == kExitOk || rc == kExitWarning || rc == kExitFailure) out.commit();
      return rc;
    };
    if (*ref_cmd) return staged(ref.out, {ref.view.scene}, [&](const std::string& o) { return run_reference(ref, o); });
    if (*render_cmd) return staged(rnd.out, {rnd.view.scene}, [&](const std::string& o) { return run_render(rnd, o); });
    if (*val_cmd)
      return staged(val.out, {val.view.scene, val.thresholds, val.reference_cache}, [&](const std::string& o) { return run_validate(val, o); },
                    {{"--junit", val.junit}});
    if (*chk_cmd)
      return staged(chk.out, {chk.view.scene, chk.candidate, chk.thresholds}, [&](const std::string& o) { return run_check(chk, o); },
                    {{"--junit", chk.junit}});
    if (*mrg_cmd)
      return staged(mrg.out, with(mrg.inputs, mrg.thresholds), [&](const std::string& o) { return run_merge(mrg, o); }, {{"--junit", mrg.junit}});
    if (*par_cmd) return staged(par.out, {par.view.scene}, [&](const std::string& o) { return run_pareto(par, o); });
    if (*sca_cmd) return staged(sca.out, {}, [&](const std::string& o) { return run_scaling(sca, o); });
    if (*cam_cmd) {
      sbv::check_output_paths("", {cam.view.scene}, {{"--particles", cam.particles}});
      return run_camera(cam);
    }
    if (*stress_cmd) return run_stress(stress_json, stress_scenes);
    if (*methods_cmd) return run_methods(methods_format);
  } catch (const sbv::Error& e) {
    // Library errors name the field; the front end names the option.
    static const std::pair<const char*, const char*> kOptionOf[] = {
        {"particle_scale", "--particle-scale"}, {"budget_scale", "--budget-scale"}, {"fade", "--fade"}, {"method", "--method"}, {"size", "--size"},
        {"measures", "--measures"}, {"scales", "--scales"}, {"repeats", "--repeats"}, {"axes", "--axes"}, {"shard", "--shard"}};
    std::string msg = e.what();
    if (e.where().file.empty())
      for (const auto& [field, option] : kOptionOf)
        if (e.where().path == field) msg = sbv::format_error({"", option}, e.detail());
    std::fprintf(stderr, "sbv: error: %s\n", sbv::printable(msg).c_str());
    if (e.kind() == sbv::ErrorKind::size) return kExitSize;
    return e.kind() == sbv::ErrorKind::output ? kExitOutput : kExitBadInput;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "sbv: error: out of memory; use a smaller --size, fewer --frames or fewer methods\n");
    return kExitInternal;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sbv: internal error: %s\n", sbv::printable(e.what()).c_str());
    return kExitInternal;
  }
  return kExitOk;
}
