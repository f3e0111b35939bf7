// The subcommands' shared helpers (cli_common.h).
#include "cli_common.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <filesystem>
#include <iostream>

#include <sbv/app/check.h>
#include <sbv/app/summary.h>
#include <sbv/app/validation.h>
#include "html_report.h"
#include <sbv/util/html.h>
#include <sbv/scene/camera.h>
#include <sbv/scene/camera_export.h>
#include <sbv/util/atomic_file.h>
#include <sbv/util/error.h>
#include <sbv/util/json_path.h>
#include <sbv/util/json_read.h>
#include <sbv/util/run_limits.h>
#include <sbv/util/table.h>
#include <sbv/util/version.h>

#include <tbb/task_arena.h>
#include <unistd.h>

namespace sbv::cli {

const CLI::Validator kFinite(
    [](std::string& s) {
      char* end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      return end != s.c_str() && *end == '\0' && std::isfinite(v) ? std::string() : "expected a finite number, got " + s;
    },
    "FINITE");

void check_memory(const Context& ctx, double bytes, const std::string& option, const std::string& what) {
  sbv::check_memory(bytes, ctx.max_memory_gib, {"", option}, what);
}

void check_scene_memory(const Context& ctx, const Scene& scene, double image_bytes, double renders, const std::string& what) {
  size_t particles = 0, triangles = 0;
  for (const auto& ps : scene.particles) particles += ps.positions.size();
  for (const auto& m : scene.meshes) triangles += m.indices.size() / 3;
  const double scene_bytes = (double(particles) * kBytesPerParticle + double(triangles) * kBytesPerTriangle) * renders;
  if (scene_bytes > image_bytes)
    sbv::check_memory(scene_bytes + image_bytes, ctx.max_memory_gib, {scene.path, ""},
                      what + " with " + std::to_string(particles) + " particles and " + std::to_string(triangles) + " triangles");
}

void add_view_options(CLI::App& cmd, ViewArgs* a, bool with_size) {
  cmd.add_option("scene", a->scene, "glTF 2.0 scene (.gltf or .glb)")->required();
  cmd.add_option("--camera", a->camera, "Camera name or index (default: the first)");
  cmd.add_option("--time", a->time, "Animation time in seconds (default 0)")->check(kFinite);
  if (with_size) cmd.add_option("--size", a->size, "Image size WIDTHxHEIGHT (default: 512 rows, width from the camera's aspect ratio)");
}

ResolvedView resolve_view(const Scene& scene, const ViewArgs& a, int rows) {
  ResolvedView r;
  r.camera = find_camera(scene, a.camera);
  if (a.size.empty())
    default_image_size(scene.cameras[size_t(r.camera)], rows, &r.width, &r.height);
  else
    parse_size(a.size, &r.width, &r.height);
  return r;
}

void parse_size(const std::string& s, int* w, int* h) {
  const auto bad = [&s] {
    return Error({"", "--size"}, "expected WIDTHxHEIGHT with each side 1 to 65536 (for example 512x512), got \"" + printable(s) + "\"");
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

std::vector<double> parse_frames(const std::string& s) {
  double a = 0, b = 0, step = 0;
  char c1 = 0, c2 = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%lf%c%lf%c%lf%c", &a, &c1, &b, &c2, &step, &extra) != 5 || c1 != ':' || c2 != ':' || !(step > 0) ||
      !(b >= a) || !std::isfinite(a) || !std::isfinite(b) || !std::isfinite(step))
    throw Error({"", "--frames"}, "expected START:END:STEP with END >= START and STEP > 0, got \"" + s + "\"");
  const double n = std::floor((b - a) / step + 1e-9) + 1;
  if (n > 100000) throw Error({"", "--frames"}, "more than 100000 frames");
  std::vector<double> t;
  for (int i = 0; i < int(n); ++i) t.push_back(a + i * step);
  return t;
}

std::vector<std::string> split_list(const std::string& s, char sep, bool keep_empty) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t comma = s.find(sep, start);
    const std::string item = s.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (keep_empty || !item.empty()) out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

void add_splat_options(CLI::App& cmd, SplatSettings* s) {
  cmd.add_option("--particle-scale", s->particle_scale, "Particle target at 1/S of the output: 1 (default), 2, 4 or 8");
  cmd.add_option("--upsample", s->upsample, "Particle target upsampling: bilinear (default) or nearest-depth");
  cmd.add_option("--distance-storage", s->distance_storage, "Distance map: float32 (default) or float16");
  cmd.add_option("--target-storage", s->target_storage, "Particle target: float (default), 8bit or half (float16, a GPU's RGBA16F)");
  cmd.add_option("--fade", s->fade, "Fade distance of the fading methods (soft, depth-fade), scene units (default 0.25)")->check(kFinite);
  cmd.add_option("--layers", s->layers,
                 "Particle systems: joint (default: one target, every particle sorted) or separate (one target per system, composited back "
                 "to front, as the article)");
}

std::string density_help() { return row_help(density_models()); }
std::string depth_help() { return row_help(depth_conventions()); }

std::function<void(double)> percent_progress(ProgressPrinter* printer) {
  return [printer](double f) { (*printer)({size_t(f * 100.0 + 0.5), 100, "percent of the rows", ""}); };
}

void write_preview(const std::string& path, const ChannelImage& img) {
  std::vector<float> rgb(size_t(img.width) * size_t(img.height) * 3, 0.0f);
  int ch[3] = {img.channel("R"), img.channel("G"), img.channel("B")};
  if (ch[0] < 0 || ch[1] < 0 || ch[2] < 0) ch[0] = ch[1] = ch[2] = img.channel("A");
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      float* o = &rgb[(size_t(y) * size_t(img.width) + size_t(x)) * 3];
      for (int c = 0; c < 3; ++c) o[c] = ch[c] >= 0 ? img.at(x, y, ch[c]) : 0.0f;
    }
  write_png_srgb(path, img.width, img.height, rgb);
}

nlohmann::json popping_pictures(const std::string& method) {
  return {{"before", method + "/popping_before.png"}, {"after", method + "/popping_after.png"}};
}

nlohmann::json worst_frame_pictures(const std::string& method) { return {{"alpha_error", method + "/worst_alpha_error.png"}}; }

const std::vector<HeldPictures>& held_pictures() {
  static const std::vector<HeldPictures> rows = {{"popping", "where", popping_pictures}, {"pixel", "worst_frame", worst_frame_pictures}};
  return rows;
}

void write_viewer_values(const std::string& out, const ChannelImage& reference, const std::map<std::string, const ChannelImage*>& renders) {
  const size_t n = size_t(reference.width) * size_t(reference.height), images = renders.size() + 1;
  if (n * images > kViewerValuesMax) return;
  // Channels of every image, float32 little-endian, base64; NaN where absent.
  auto channels = [&](const ChannelImage& img, std::initializer_list<const char*> names) {
    std::vector<int> cs;
    for (const char* c : names) cs.push_back(img.width == reference.width && img.height == reference.height ? img.channel(c) : -1);
    std::string bytes(n * cs.size() * sizeof(float), '\0');
    for (size_t p = 0; p < n; ++p)
      for (size_t k = 0; k < cs.size(); ++k) {
        const float v = cs[k] >= 0 ? img.data[p * img.names.size() + size_t(cs[k])] : NAN;
        std::memcpy(&bytes[(p * cs.size() + k) * sizeof(float)], &v, sizeof v);
      }
    return html::base64(bytes);
  };
  nlohmann::json j = {{"width", reference.width}, {"height", reference.height}, {"reference", channels(reference, {"A"})},
                      {"methods", nlohmann::json::object()}};
  for (const auto& [name, img] : renders) j["methods"][name] = channels(*img, {"A"});
  // Linear radiance (R G B interleaved) for the exposure control, where it fits too.
  if (n * images * 4 <= kViewerValuesMax && reference.channel("R") >= 0) {
    j["radiance"] = {{"reference", channels(reference, {"R", "G", "B"})}, {"methods", nlohmann::json::object()}};
    for (const auto& [name, img] : renders) j["radiance"]["methods"][name] = channels(*img, {"R", "G", "B"});
  }
  write_file_atomic(out + "/values.js", "window.sbvValues = " + j.dump() + ";\n");
}

ExrProvenance provenance(const Context& ctx, const Scene& scene, const std::string& scene_hash, int camera, double t, int width,
                         int height) {
  const View v = make_view(scene, camera, t, width, height);
  ExrProvenance p;
  const mat4 ndc = projection_gl(v) * v.camera_from_world;
  // glm's column-major storage is Imath's row-vector row-major layout.
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) {
      p.world_to_camera[4 * c + r] = v.camera_from_world[c][r];
      p.world_to_ndc[4 * c + r] = ndc[c][r];
    }
  p.scene = scene.path;
  p.camera = scene.cameras[size_t(camera)].name;
  p.time = t;
  p.version = sbv_version();
  p.options = ctx.image_options;
  p.build = sbv_build_id();
  p.scene_hash = scene_hash;
  return p;
}

namespace {
constexpr ColourMap kAlphaMap = ColourMap::inferno, kFlipMap = ColourMap::magma;
}  // namespace

double max_abs_alpha_error(const ChannelImage& error) {
  double m = 0;
  const int ca = error.channel("A_error");
  for (int y = 0; y < error.height; ++y)
    for (int x = 0; x < error.width; ++x) {
      const double e = std::abs(error.at(x, y, ca));
      if (std::isfinite(e)) m = std::max(m, e);
    }
  return m;
}

HeatScale own_alpha_scale(const ChannelImage& error) { return HeatScale{std::max(1e-6, max_abs_alpha_error(error)), 4}; }

void add_alpha_scale(HeatScales* s, const std::string& method, const ChannelImage& error) {
  const HeatScale own = own_alpha_scale(error);
  s->alpha_by_method[method] = own;
  s->alpha.max = std::max(s->alpha.max, own.max);
}

nlohmann::json write_heat_legends(const std::string& out, const HeatScales& s, bool flip) {
  auto scale = [](const HeatScale& h, ColourMap m, const std::string& file) {
    return nlohmann::json{{"max", h.max}, {"decades", h.decades}, {"colour_map", to_string(m)}, {"legend", file}};
  };
  nlohmann::json j = {{"alpha_error", scale(s.alpha, kAlphaMap, "legend_inferno.png")}};
  for (const auto& [method, h] : s.alpha_by_method) j["alpha_error_by_method"][method] = {{"max", h.max}, {"decades", h.decades}};
  write_colour_bar_png(out + "/legend_inferno.png", kAlphaMap);
  if (flip) {
    j["flip"] = scale(s.flip, kFlipMap, "legend_magma.png");
    write_colour_bar_png(out + "/legend_magma.png", kFlipMap);
  }
  return j;
}

namespace {
// |A_error| of every pixel, row-major: what the |alpha error| maps show.
std::vector<double> abs_alpha_error(const ChannelImage& error) {
  std::vector<double> ae(size_t(error.width) * size_t(error.height));
  const int ca = error.channel("A_error");
  for (int y = 0; y < error.height; ++y)
    for (int x = 0; x < error.width; ++x) ae[size_t(y) * size_t(error.width) + size_t(x)] = std::abs(error.at(x, y, ca));
  return ae;
}

void write_alpha_heatmap(const std::string& path, const std::vector<double>& ae, int w, int h, const HeatScale& sc) {
  char desc[160];
  std::snprintf(desc, sizeof desc, "|alpha error|, log scale from %.3g to %.3g (%d decades), inferno", sc.max * std::pow(10.0, -sc.decades),
                sc.max, sc.decades);
  write_heatmap_png(path, ae, w, h, sc, kAlphaMap, desc);
}
}  // namespace

void write_own_alpha_heatmap(const std::string& path, const ChannelImage& error) {
  write_alpha_heatmap(path, abs_alpha_error(error), error.width, error.height, own_alpha_scale(error));
}

void write_method_images(const std::string& dir, const std::string& method, const ChannelImage& render, ChannelImage error,
                         const ExrProvenance& prov, const HeatScales& scales, const Plane<float>& flip) {
  make_dirs(dir);
  write_exr(dir + "/render.exr", render, &prov);
  write_preview(dir + "/render.png", render);
  if (flip.size() == size_t(error.width) * size_t(error.height) && flip.size() > 0) {
    // HDR-FLIP: a channel of error.exr and a magma map.
    ChannelImage e = error;
    e.names.push_back("flip");
    e.data.resize(0);
    for (size_t p = 0; p < flip.size(); ++p) {
      for (size_t c = 0; c < error.names.size(); ++c) e.data.push_back(error.data[p * error.names.size() + c]);
      e.data.push_back(flip.data[p]);
    }
    error = std::move(e);
    const std::vector<double> fv(flip.data.begin(), flip.data.end());
    write_heatmap_png(dir + "/flip.png", fv, flip.width, flip.height, scales.flip, kFlipMap, "HDR-FLIP, 0 to 1 linear, magma");
  }
  write_exr(dir + "/error.exr", error, &prov);
  const std::vector<double> ae = abs_alpha_error(error);
  const auto own = scales.alpha_by_method.find(method);
  const HeatScale& mine = own == scales.alpha_by_method.end() ? scales.alpha : own->second;
  write_alpha_heatmap(dir + "/alpha_error.png", ae, error.width, error.height, mine);
  if (mine.max != scales.alpha.max || mine.decades != scales.alpha.decades)
    write_alpha_heatmap(dir + "/alpha_error_shared.png", ae, error.width, error.height, scales.alpha);
}

ThresholdsFile thresholds_of(const std::string& path, const GateCatalog& catalog) {
  return path.empty() ? ThresholdsFile{} : load_thresholds(path, catalog);
}

std::string results_file(const std::string& path) {
  return std::filesystem::is_directory(path) ? path + "/results.json" : path;
}

void add_report_files(CLI::App& cmd, ReportArgs* report) {
  cmd.add_option("--junit", report->junit, "Also write the gates as JUnit XML to this file");
  cmd.add_option("--summary", report->summary,
                 "Also write the verdict and the gates as markdown to this file (GitHub's $GITHUB_STEP_SUMMARY, a pull-request comment)");
  cmd.add_option("--csv", report->csv, "Also write every gated value as CSV to this file (full precision, worst frame and pixel)");
}

std::vector<std::pair<std::string, std::string>> report_files(const ReportArgs& report) {
  return {{"--junit", report.junit}, {"--summary", report.summary}, {"--csv", report.csv}};
}

void add_gate_option(CLI::App& cmd, std::vector<std::string>* gates) {
  cmd.add_option("--gate", *gates,
                 "A gate on the command line, added to the thresholds file's (repeatable): [METHOD:]METRIC<=BOUND, "
                 "[METHOD:]METRIC>=BOUND, or [METHOD:]STAT>EPS<=P% / <=Npx (at most P percent / N pixels above EPS); "
                 "e.g. spherical:pixel.alpha.rmse<=0.02, pixel.alpha>0.05<=1%")
      ->take_all();
}

ThresholdsFile with_gates(ThresholdsFile t, const std::vector<std::string>& gates, const GateCatalog& catalog) {
  for (const std::string& g : gates) t.thresholds.push_back(parse_gate(g, catalog));
  return t;
}

namespace {
// When, where and how long: the page's header, never compared between runs
// (results.json's "run"; the outputs test drops it, as it drops *seconds).
nlohmann::json run_record(const Context& ctx) {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", &utc);
  char host[256] = "";
  if (gethostname(host, sizeof host - 1) != 0) host[0] = 0;
  std::string cpu;
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; cpu.empty() && std::getline(info, line);)
    if (line.rfind("model name", 0) == 0 && line.find(':') != std::string::npos) cpu = line.substr(line.find(':') + 2);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - ctx.start).count();
  return {{"date", date}, {"host", host}, {"cpu", cpu}, {"threads", tbb::this_task_arena::max_concurrency()}, {"wall_seconds", seconds}};
}
}  // namespace

Outcome finish_run(const Context& ctx, nlohmann::json results, const ThresholdsFile& thresholds, const std::string& out,
                   const std::string& shown, const ReportArgs& report) {
  const std::string& junit = report.junit;
  const bool embed = report.embed, json = report.json;
  // --json: stdout carries one JSON summary; the text goes to stderr.
  std::FILE* text = json ? stderr : stdout;
  results["sbv_version"] = sbv_version();
  results["command_line"] = ctx.command_line;
  results["run"] = run_record(ctx);
  const GateSummary sum = add_verdict(results, thresholds);
  const std::vector<std::string> diffs = results["run_differences"];
  for (const auto& g : results["gates"]) {
    const std::string st = g.value("status", "failed");
    if (st != "failed" && st != "warned") continue;
    std::fprintf(
        text, "%s  %s  %s = %s, bound %s %s (%s)%s%s\n", st == "failed" ? "FAIL" : "WARN", g["method"].get<std::string>().c_str(),
        g["metric"].get<std::string>().c_str(), short_number(g.value("value", nlohmann::json(nullptr))).c_str(),
        g["kind"] == "min" ? ">=" : "<=", short_number(st == "warned" && g.contains("warn") ? g["warn"] : g["bound"]).c_str(),
        g["reason"].get<std::string>().c_str(), g.contains("why") ? ("; " + g["why"].get<std::string>()).c_str() : "",
        g.contains("worst") ? ("; worst at t = " +
                               (g["worst"].contains("previous_time") ? short_number(g["worst"]["previous_time"], 6) + " -> " : std::string()) +
                               short_number(g["worst"]["time"], 6) + ", pixel " + g["worst"]["pixel"].dump())
                                  .c_str()
                            : "");
  }
  for (const std::string& d : diffs) std::fprintf(text, "WARN  run differs from the thresholds' run: %s\n", d.c_str());
  if (results.contains("warnings"))
    for (const auto& w : results["warnings"]) std::fprintf(text, "WARN  %s\n", w.get<std::string>().c_str());
  // --embed: every image inlined as a data: URI, one file to mail or attach.
  ImageSource src;
  if (embed)
    src = [&out](const std::string& rel) {
      const bool js = rel.size() > 3 && rel.compare(rel.size() - 3, 3, ".js") == 0;
      if (js && !std::filesystem::exists(out + "/" + rel)) return std::string("data:text/javascript,");  // values.js left out: too large
      return std::string(js ? "data:text/javascript;base64," : "data:image/png;base64,") + html::base64(read_file(out + "/" + rel));
    };
  write_file_atomic(out + "/report.html", html_report(results, src, report_sections()));
  if (!junit.empty()) write_file_atomic(junit, junit_xml(results));
  if (!report.summary.empty()) write_file_atomic(report.summary, gates_markdown(results));
  if (!report.csv.empty()) write_file_atomic(report.csv, gates_csv(results));
  write_file_atomic(out + "/results.json", results.dump(1) + "\n");
  std::fprintf(text, "%zu gates: %d held, %d failed, %d warned, %d skipped; wrote %s/results.json and %s/report.html\n",
               results["gates"].size(), sum.held, sum.failed, sum.warned, sum.skipped, shown.c_str(), shown.c_str());
  if (json) {
    nlohmann::json j = {{"results", shown + "/results.json"},
                        {"report", shown + "/report.html"},
                        {"pass", results["pass"]},
                        {"gate_summary", results["gate_summary"]},
                        {"times", results["times"].size()}};
    if (results.contains("reference") && results["reference"].contains("cache")) j["reference_cache"] = results["reference"]["cache"];
    if (results.contains("shard")) j["shard"] = results["shard"];
    std::cout << j.dump(2) << "\n";
  }
  if (sum.failed) return Outcome::failure;
  return sum.warned || !diffs.empty() ? Outcome::warning : Outcome::ok;
}

void print_summary(const nlohmann::json& results, const std::vector<SplatMethod>& methods, std::FILE* text) {
  std::vector<const ConsoleColumn*> cols;
  for (const MetricGroup& g : metric_groups())
    for (const ConsoleColumn& c : g.columns) cols.push_back(&c);
  std::fprintf(text, "%-18s", "method");
  for (const ConsoleColumn* c : cols) std::fprintf(text, " %10s", c->label);
  std::fprintf(text, "\n");
  for (const SplatMethod m : methods) {
    const nlohmann::json& r = results["results"][m->name];
    std::fprintf(text, "%-18s", m->name);
    for (const ConsoleColumn* c : cols) {
      const nlohmann::json* v = json_at(c->method_level ? r : r["frames"][0], c->path);
      char b[32] = "-";
      if (v && v->is_number()) std::snprintf(b, sizeof b, v->is_number_integer() ? "%.0f" : "%.4g", v->get<double>());
      std::fprintf(text, " %10s", b);
    }
    std::fprintf(text, "\n");
  }
  // The per-frame columns show one frame: say which.
  const size_t frames = results.value("times", nlohmann::json::array()).size();
  if (frames > 1)
    std::fprintf(text, "(per-frame columns: the first frame, t = %s, of %zu; results.json and the gates have every frame)\n",
                 short_number(results["times"][0], 6).c_str(), frames);
}

}  // namespace sbv::cli
