#include <sbv/app/pareto.h>

#include <sbv/app/timing.h>
#include <sbv/util/error.h>
#include <sbv/util/json_path.h>
#include <sbv/util/table.h>
#include <sbv/util/version.h>

#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>

namespace sbv {

namespace {

const std::vector<ParetoMeasure>& table() {
  static const std::vector<ParetoMeasure> rows = {
      {"alpha_rmse", "alpha RMSE", "RMSE of opacity against the exact reference (pixel group), mean over frames", "pixel",
       "pixel.alpha.rmse", false, false, true, 1},
      {"radiance_psnr", "radiance PSNR (dB)", "PSNR of R G B against the reference (pixel group), mean over frames", "pixel",
       "pixel.radiance.psnr", false, true, false, 1},
      {"clipping", "clipping score", "the seam where surfaces cut particles (clipping group), mean over frames", "clipping",
       "clipping.score", false, false, true, 1},
      {"popping", "popping score", "frame-to-frame change not in the reference (popping group); needs 2 frames", "popping",
       "popping.score", true, false, true, 2},
      {"coverage_missed", "coverage missed", "fraction of exact (pixel, particle) pairs no fragment covers (coverage group), mean over frames",
       "coverage", "coverage.missed_fraction", false, false, true, 1},
      {"flip", "HDR-FLIP mean", "mean HDR-FLIP of the radiance (flip group), mean over frames; only when asked for (--measures)", "flip",
       "flip.hdr.mean", false, false, true, 1},
  };
  return rows;
}

// The article's Fig. 5.1.8: frame rate per particle target at 512^2 output.
double article_fps(int scale) {
  switch (scale) {
    case 1: return 30.0;
    case 2: return 40.0;
    case 4: return 50.0;
    case 8: return 60.0;
  }
  return 0.0;
}

// The measures this run gives: those asked for, or every one its frames
// allow except FLIP (dear; only on request).
std::vector<const ParetoMeasure*> measures_of(const ParetoOptions& opt) {
  std::vector<const ParetoMeasure*> out;
  if (opt.measures.empty()) {
    for (const ParetoMeasure& m : table())
      if (int(opt.times.size()) >= m.min_frames && std::string(m.name) != "flip") out.push_back(&m);
    return out;
  }
  for (const std::string& n : opt.measures) {
    const ParetoMeasure* m = find_row(table(), n);
    if (!m) throw Error({"", "measures"}, "unknown measure \"" + n + "\"; expected " + row_names(table()));
    if (int(opt.times.size()) < m->min_frames)
      throw Error({"", "measures"}, std::string(m->name) + " needs " + std::to_string(m->min_frames) + " or more frames");
    out.push_back(m);
  }
  return out;
}

void check_grid(const ParetoOptions& opt) {
  if (opt.scales.empty() || opt.upsample.empty() || opt.target_8bit.empty() || opt.distance_half.empty())
    throw Error({"", "grid"}, "every axis of the grid needs at least one value");
  for (int s : opt.scales)
    if (s != 1 && s != 2 && s != 4 && s != 8) throw Error({"", "scales"}, "expected particle scales among 1, 2, 4, 8; got " + std::to_string(s));
  if (opt.repeats < 1) throw Error({"", "repeats"}, "expected at least 1 timed repeat");
}

// The median, min and max of the repeats' wall-clock seconds of one
// configuration's render of the first frame, after one untimed warm-up,
// with its targets kept from render to render (as a real-time renderer
// keeps them).
struct Timing {
  RepeatTimes seconds;
  SplatStats stats;
};
Timing time_renders(const Scene& scene, const ParetoOptions& opt, const SplatOptions& so) {
  SplatRenderer r;
  Timing t;
  auto render = [&] { r.render(scene, opt.camera, opt.times.front(), opt.width, opt.height, so, &t.stats); };
  render();  // warm-up
  t.seconds = time_repeats(opt.repeats, render);
  return t;
}

// One measure's value for a method from its validation results.
double measure_value(const ParetoMeasure& m, const nlohmann::json& method_results) {
  if (m.method_level) {
    const nlohmann::json* v = json_at(method_results, m.path);
    return v && v->is_number() ? v->get<double>() : std::nan("");
  }
  double sum = 0;
  int n = 0;
  for (const nlohmann::json& f : method_results["frames"]) {
    const nlohmann::json* v = json_at(f, m.path);
    if (!v || !v->is_number()) return std::nan("");
    sum += v->get<double>();
    ++n;
  }
  return n ? sum / n : std::nan("");
}

// A JSON number, or null where it is not finite (PSNR of an exact render).
nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

const std::vector<ParetoMeasure>& pareto_measures() { return table(); }
const ParetoMeasure* find_pareto_measure(const std::string& name) { return find_row(table(), name); }
std::string pareto_measure_names() { return row_names(table()); }

std::vector<bool> pareto_front(const std::vector<std::pair<double, double>>& p) {
  std::vector<bool> front(p.size(), false);
  auto finite = [&](size_t i) { return std::isfinite(p[i].first) && std::isfinite(p[i].second); };
  for (size_t i = 0; i < p.size(); ++i) {
    if (!finite(i)) continue;
    bool dominated = false;
    for (size_t j = 0; j < p.size() && !dominated; ++j)
      dominated = j != i && finite(j) && p[j].first <= p[i].first && p[j].second <= p[i].second &&
                  (p[j].first < p[i].first || p[j].second < p[i].second);
    front[i] = !dominated;
  }
  return front;
}

namespace {

// One point of the grid of non-method options: one validation run each
// (every method at once), all against the same references.
struct GridPoint {
  int scale;
  Upsample up;
  bool t8, dh;
};

// The grid; a full-resolution target is not upsampled: one filter there.
std::vector<GridPoint> grid_of(const ParetoOptions& opt) {
  std::vector<GridPoint> grid;
  for (int s : opt.scales)
    for (size_t ui = 0; ui < (s == 1 ? 1 : opt.upsample.size()); ++ui)
      for (bool t8 : opt.target_8bit)
        for (bool dh : opt.distance_half) grid.push_back({s, opt.upsample[ui], t8, dh});
  return grid;
}

// Every (grid point, method): validated (per grid point) and timed.
nlohmann::json measure_points(const Scene& scene, const ParetoOptions& opt, const std::vector<GridPoint>& grid,
                              const std::vector<const ParetoMeasure*>& measures, const std::set<std::string>& groups,
                              double* validate_seconds_out) {
  ReferenceCache cache;
  nlohmann::json points = nlohmann::json::array();
  double& validate_seconds = *validate_seconds_out;
  const size_t total = grid.size() * opt.methods.size();
  for (size_t gi = 0; gi < grid.size(); ++gi) {
    const GridPoint& g = grid[gi];
    ValidateOptions vo;
    vo.camera = opt.camera;
    vo.times = opt.times;
    vo.width = opt.width;
    vo.height = opt.height;
    vo.methods = opt.methods;
    vo.metrics = groups;
    vo.density = opt.density;
    vo.base.particle_scale = g.scale;
    vo.base.upsample = g.up;
    vo.base.target_8bit = g.t8;
    vo.base.distance_half = g.dh;
    vo.reference_cache = &cache;
    const auto v0 = std::chrono::steady_clock::now();
    const ValidateOutput vr = run_validation(scene, vo);
    validate_seconds += seconds_since(v0);
    for (size_t mi = 0; mi < opt.methods.size(); ++mi) {
      SplatOptions so = vo.base;
      so.method = opt.methods[mi];
      const std::string label = std::string(so.method->name) + " 1/" + std::to_string(g.scale) +
                                (g.scale == 1 ? "" : std::string(" ") + to_string(g.up)) + (g.t8 ? " 8bit" : "") +
                                (g.dh ? " half-depth" : "");
      if (opt.progress) opt.progress({points.size(), size_t(total), label, "timing"});
      const Timing t = time_renders(scene, opt, so);
      nlohmann::json errors = nlohmann::json::object();
      const nlohmann::json& mr = vr.results["results"][so.method->name];
      for (const ParetoMeasure* m : measures) errors[m->name] = finite_or_null(measure_value(*m, mr));
      points.push_back({{"label", label},
                        {"method", so.method->name},
                        {"particle_scale", g.scale},
                        {"upsample", to_string(g.up)},
                        {"target_storage", g.t8 ? "8bit" : "float"},
                        {"distance_storage", g.dh ? "float16" : "float32"},
                        {"target", {t.stats.target_width, t.stats.target_height}},
                        {"seconds", {{"median", t.seconds.median}, {"min", t.seconds.min}, {"max", t.seconds.max}}},
                        {"fps", 1.0 / t.seconds.median},
                        {"fragments", t.stats.fragments},
                        {"fragments_per_second", double(t.stats.fragments) / t.seconds.median},
                        {"errors", errors}});
    }
  }
  if (opt.progress) opt.progress({size_t(total), size_t(total), "", ""});

  return points;
}

// The front per measure, over (median time, error): PSNR is maximised.
// Returns the fronts; `measures_out` gets the measures' descriptions.
nlohmann::json fronts_of(const std::vector<const ParetoMeasure*>& measures, const nlohmann::json& points, nlohmann::json* measures_out) {
  nlohmann::json fronts = nlohmann::json::object();
  nlohmann::json& mj = *measures_out;
  mj = nlohmann::json::array();
  for (const ParetoMeasure* m : measures) {
    std::vector<std::pair<double, double>> xy;
    for (const nlohmann::json& p : points) {
      const nlohmann::json& e = p["errors"][m->name];
      const double err = e.is_number() ? e.get<double>() : std::nan("");
      xy.push_back({p["seconds"]["median"].get<double>(), m->higher_is_better ? -err : err});
    }
    const std::vector<bool> f = pareto_front(xy);
    nlohmann::json idx = nlohmann::json::array();
    for (size_t i = 0; i < f.size(); ++i)
      if (f[i]) idx.push_back(i);
    fronts[m->name] = idx;
    mj.push_back({{"name", m->name}, {"label", m->label}, {"help", m->help}, {"higher_is_better", m->higher_is_better},
                  {"log_axis", m->log_axis}});
  }

  return fronts;
}

  // Fig. 5.1.8: per method, at the grid's first upsampling and storage, the
  // frame rate per particle target against full resolution, beside the
  // article's 30 : 40 : 50 : 60 fps for 512, 256, 128, 64.
nlohmann::json figure_5_1_8(const ParetoOptions& opt, const nlohmann::json& points) {
  nlohmann::json fig = nlohmann::json::array();
  for (SplatMethod sm : opt.methods) {
    nlohmann::json rows = nlohmann::json::array();
    double full_fps = 0;
    for (const nlohmann::json& p : points) {
      if (p["method"] != sm->name || p["upsample"] != to_string(opt.upsample.front()) ||
          p["target_storage"] != (opt.target_8bit.front() ? "8bit" : "float") ||
          p["distance_storage"] != (opt.distance_half.front() ? "float16" : "float32"))
        continue;
      const int s = p["particle_scale"];
      if (s == 1) full_fps = p["fps"];
      rows.push_back({{"particle_scale", s}, {"target", p["target"]}, {"fps", p["fps"]}, {"article_fps", article_fps(s)},
                      {"article_ratio", article_fps(s) / 30.0}, {"errors", p["errors"]}});
    }
    if (full_fps > 0)
      for (nlohmann::json& r : rows) r["ratio"] = r["fps"].get<double>() / full_fps;
    fig.push_back({{"method", sm->name}, {"targets", rows}});
  }

  return fig;
}

}  // namespace

nlohmann::json run_pareto(const Scene& scene, const ParetoOptions& opt_in) {
  ParetoOptions opt = opt_in;
  if (opt.methods.empty())
    for (const SplatMethodInfo& m : splat_methods()) opt.methods.push_back(&m);
  check_grid(opt);
  const std::vector<const ParetoMeasure*> measures = measures_of(opt);
  std::set<std::string> groups;
  for (const ParetoMeasure* m : measures) groups.insert(m->group);
  double validate_seconds = 0;
  const nlohmann::json points = measure_points(scene, opt, grid_of(opt), measures, groups, &validate_seconds);
  nlohmann::json mj;
  const nlohmann::json fronts = fronts_of(measures, points, &mj);
  const nlohmann::json fig = figure_5_1_8(opt, points);
  nlohmann::json methods = nlohmann::json::array(), scales = opt.scales, ups = nlohmann::json::array(),
                 t8 = nlohmann::json::array(), dh = nlohmann::json::array();
  for (SplatMethod m : opt.methods) methods.push_back(m->name);
  for (Upsample u : opt.upsample) ups.push_back(to_string(u));
  for (bool b : opt.target_8bit) t8.push_back(b ? "8bit" : "float");
  for (bool b : opt.distance_half) dh.push_back(b ? "float16" : "float32");
  return {{"schema", "sbv-pareto/1"},
          {"sbv_version", sbv_version()},
          {"scene", scene.path},
          {"camera", scene.cameras[size_t(opt.camera)].name},
          {"size", {opt.width, opt.height}},
          {"times", opt.times},
          {"density", opt.density->name},
          {"threads", tbb::this_task_arena::max_concurrency()},
          {"repeats", opt.repeats},
          {"grid", {{"methods", methods}, {"particle_scales", scales}, {"upsample", ups}, {"target_storage", t8}, {"distance_storage", dh}}},
          {"measures", mj},
          {"points", points},
          {"fronts", fronts},
          {"article_fig_5_1_8", fig},
          {"validate_seconds", validate_seconds}};
}

}  // namespace sbv
