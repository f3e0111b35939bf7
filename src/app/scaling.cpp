#include <sbv/app/scaling.h>

#include <sbv/app/timing.h>
#include <sbv/splat/splat.h>
#include <sbv/trace/reference.h>
#include <sbv/util/error.h>
#include <sbv/util/table.h>
#include <sbv/util/version.h>

#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <malloc.h>
#include <sstream>

namespace sbv {

namespace {

// SplitMix64: the generated scenes are the same on every machine.
struct Rng {
  uint64_t s;
  double uniform() {
    uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return double((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  }
};

// The camera of every generated scene: at the origin looking down -Z,
// yfov 60 degrees, square.
Scene empty_scene() {
  Scene s;
  s.path = "<generated>";
  s.nodes.resize(1);
  s.nodes[0].name = "content";
  s.roots = {0};
  Camera cam;
  cam.name = "generated";
  cam.yfov = pi / 3;
  cam.aspect = 1.0;
  cam.znear = 0.1;
  s.cameras.push_back(cam);
  return s;
}

// n smoke particles filling the view between depths 5 and 25, their radii
// shrinking as 1/sqrt(n) so that a ray meets about as many at every n
// (about 7, the benchmarks' cloud at 10k): the cost per particle shows,
// not a denser cloud's.
Scene particle_cloud(double n_in) {
  const int n = int(n_in);
  Scene s = empty_scene();
  ParticleSystem ps;
  ps.name = "cloud";
  ps.node = 0;
  Rng rng{42};
  const double shrink = std::sqrt(1e4 / double(n));
  for (int i = 0; i < n; ++i) {
    const double z = -5.0 - 20.0 * rng.uniform(), h = -z * std::tan(pi / 6);
    const double x = (2 * rng.uniform() - 1) * h, y = (2 * rng.uniform() - 1) * h;
    ps.positions.push_back(vec3(x, y, z));
    ps.radius.push_back((0.125 + 0.11 * rng.uniform()) * shrink);
    ps.density.push_back(0.5);
    ps.albedo.push_back(0.5);
  }
  s.particles.push_back(std::move(ps));
  return s;
}

// A bumpy n x n heightfield facing the camera at depth 12 (2 n^2
// triangles, n = round(sqrt(size / 2))), wider than the view; no particles.
Scene heightfield(double triangles) {
  const int n = std::max(1, int(std::lround(std::sqrt(triangles / 2.0))));
  Scene s = empty_scene();
  Mesh m;
  m.name = "heightfield";
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = -8.0 + 16.0 * i / n, y = -8.0 + 16.0 * j / n;
      m.positions.push_back(vec3f(float(x), float(y), float(-12.0 + 0.5 * std::sin(1.3 * x) * std::cos(0.9 * y))));
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const uint32_t a = uint32_t(j * (n + 1) + i), b = a + 1, c = a + uint32_t(n + 1), d = c + 1;
      m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
    }
  s.meshes.push_back(std::move(m));
  s.instances.push_back({0, 0});
  return s;
}

Scene cloud_10k(double) { return particle_cloud(1e4); }
int side_256(double) { return 256; }
int side_of_pixels(double pixels) { return int(std::lround(std::sqrt(pixels))); }

const std::vector<ScalingAxis>& table() {
  static const std::vector<ScalingAxis> rows = {
      {"particles", "particle count 1e3 ... 1e6 at 256 x 256 (radii shrinking as 1/sqrt(n): about 7 particles a ray throughout); no meshes",
       {1e3, 1e4, 1e5, 1e6}, {1e3, 1e4, 1e5}, particle_cloud, side_256},
      {"pixels", "image 128^2 ... 2048^2 of the 10k-particle cloud", {128.0 * 128, 256.0 * 256, 512.0 * 512, 1024.0 * 1024, 2048.0 * 2048},
       {128.0 * 128, 256.0 * 256, 512.0 * 512}, cloud_10k, side_of_pixels},
      {"triangles", "a heightfield of 1e3 ... 1e6 triangles at 256 x 256; no particles", {1e3, 1e4, 1e5, 1e6}, {1e3, 1e4, 1e5},
       heightfield, side_256},
  };
  return rows;
}

// The process's peak resident memory since the last reset, from Linux's
// /proc (VmHWM, reset by writing 5 to clear_refs, after the heap's free
// memory went back to the system); -1 where it cannot be had.
bool reset_peak_memory() {
  malloc_trim(0);
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
  return bool(f.flush());
}
long long peak_memory_bytes() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) {
      std::istringstream in(line.substr(6));
      long long kib = -1;
      in >> kib;
      return kib < 0 ? -1 : kib * 1024;
    }
  return -1;
}

nlohmann::json measure_point(const ScalingAxis& axis, double size, int repeats) {
  const bool can_reset = reset_peak_memory();
  const Scene scene = axis.scene(size);
  const int side = axis.side(size);
  ReferenceStats rs;
  const auto t0 = std::chrono::steady_clock::now();
  render_reference(scene, 0, 0.0, side, side, ReferenceOptions{}, &rs);
  const double ref_seconds = seconds_since(t0);
  SplatRenderer r;
  SplatOptions so;  // spherical, full-resolution target
  SplatStats ss;
  auto render = [&] { r.render(scene, 0, 0.0, side, side, so, &ss); };
  render();  // warm-up
  const RepeatTimes rt = time_repeats(repeats, render);
  const long long peak = can_reset ? peak_memory_bytes() : -1;
  size_t triangles = 0;
  for (const Mesh& m : scene.meshes) triangles += triangle_count(m);
  return {{"size", size},
          {"side", side},
          {"particles", particle_count(scene)},
          {"triangles", triangles},
          {"reference",
           {{"seconds", ref_seconds},
            {"triangle_bvh", rs.triangle_bvh},
            {"sphere_bvh", rs.sphere_bvh},
            {"particle_rays", rs.particle_rays},
            {"skipped_rays", rs.skipped_rays},
            {"segments_per_ray", rs.rays ? double(rs.segments) / double(rs.rays) : 0.0}}},
          {"renderer",
           {{"median_seconds", rt.median}, {"min_seconds", rt.min}, {"max_seconds", rt.max}, {"fragments", ss.fragments},
            {"opaque_pass", ss.opaque_pass}}},
          {"peak_memory_bytes", peak >= 0 ? nlohmann::json(peak) : nlohmann::json(nullptr)}};
}

}  // namespace

const std::vector<ScalingAxis>& scaling_axes() { return table(); }
const ScalingAxis* find_scaling_axis(const std::string& name) { return find_row(table(), name); }
std::string scaling_axis_names() { return row_names(table()); }

double fitted_exponent(const std::vector<double>& x, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (size_t i = 0; i < x.size() && i < y.size(); ++i) {
    if (!(x[i] > 0) || !(y[i] > 0) || !std::isfinite(x[i]) || !std::isfinite(y[i])) continue;
    const double lx = std::log(x[i]), ly = std::log(y[i]);
    sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
    ++n;
  }
  const double d = n * sxx - sx * sx;
  if (n < 2 || !(std::abs(d) > 0)) return std::nan("");
  return (n * sxy - sx * sy) / d;
}

nlohmann::json run_scaling(const ScalingOptions& opt) {
  std::vector<const ScalingAxis*> axes;
  for (const std::string& a : opt.axes) {
    const ScalingAxis* row = find_scaling_axis(a);
    if (!row) throw Error({"", "axes"}, "unknown axis \"" + a + "\"; expected " + scaling_axis_names());
    axes.push_back(row);
  }
  if (axes.empty())
    for (const ScalingAxis& a : table()) axes.push_back(&a);
  if (opt.repeats < 1) throw Error({"", "repeats"}, "expected at least 1 timed repeat");
  // Warm-up: the first reference and render of a process pay for thread
  // pools and the ray tracer's start.
  {
    const Scene warm = particle_cloud(1e3);
    render_reference(warm, 0, 0.0, 64, 64, ReferenceOptions{}, nullptr);
    render_splat(warm, 0, 0.0, 64, 64, SplatOptions{}, nullptr);
  }
  nlohmann::json out = nlohmann::json::array();
  size_t done = 0, total = 0;
  for (const ScalingAxis* axis : axes) total += (opt.quick ? axis->quick_sizes : axis->sizes).size();
  for (const ScalingAxis* axis : axes) {
    nlohmann::json points = nlohmann::json::array();
    std::vector<double> xs, ref_t, ren_t;
    for (double size : opt.quick ? axis->quick_sizes : axis->sizes) {
      if (opt.progress) opt.progress({done++, total, std::string(axis->name) + " " + std::to_string((long long)size), ""});
      nlohmann::json p = measure_point(*axis, size, opt.repeats);
      xs.push_back(size);
      ref_t.push_back(p["reference"]["seconds"].get<double>());
      ren_t.push_back(p["renderer"]["median_seconds"].get<double>());
      points.push_back(std::move(p));
    }
    auto exponent = [](double b) { return std::isfinite(b) ? nlohmann::json(b) : nlohmann::json(nullptr); };
    out.push_back({{"axis", axis->name},
                   {"help", axis->help},
                   {"points", points},
                   {"exponent", {{"reference", exponent(fitted_exponent(xs, ref_t))}, {"renderer", exponent(fitted_exponent(xs, ren_t))}}}});
  }
  if (opt.progress) opt.progress({total, total, "", ""});
  return {{"schema", "sbv-scaling/1"},
          {"sbv_version", sbv_version()},
          {"threads", tbb::this_task_arena::max_concurrency()},
          {"repeats", opt.repeats},
          {"quick", opt.quick},
          {"axes", out}};
}

}  // namespace sbv
