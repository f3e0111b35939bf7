#include "metrics/validation.h"

#include "trace/reference.h"
#include "util/error.h"

#include <tbb/parallel_for.h>

#include <chrono>
#include <mutex>

namespace sbv {

const char* const kMetricGroups[] = {"pixel", "fragment", "coverage", "budget", "clipping", "popping"};

bool is_metric_group(const std::string& g) {
  for (const char* m : kMetricGroups)
    if (g == m) return true;
  return false;
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<float> channel_plane(const ChannelImage& img, const char* name) {
  const int c = img.channel(name);
  std::vector<float> v(size_t(img.width) * size_t(img.height));
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) v[size_t(y) * size_t(img.width) + size_t(x)] = img.at(x, y, c);
  return v;
}

double rmse_of(const std::vector<double>& e) { return error_stats(e, 0).rmse; }

// The reference of one frame with what every method shares.
struct Frame {
  double t = 0;
  ChannelImage ref;              // chosen density model
  std::vector<float> distance;   // exact distance map
  std::vector<ExactPair> exact;  // exact (pixel, particle) pairs, output resolution
  std::vector<char> cut_mask;    // pixels where the surface cuts a chord
};

}  // namespace

ChannelImage error_image(const ChannelImage& m, const ChannelImage& ref) {
  ChannelImage e;
  e.width = m.width;
  e.height = m.height;
  e.names = {"A_error", "tau_error", "radiance_error"};
  e.data.assign(size_t(m.width) * size_t(m.height) * 3, 0.0f);
  const int ma = m.channel("A"), ra = ref.channel("A"), mt = m.channel("tau"), rt = ref.channel("tau");
  const bool rgb = m.channel("R") >= 0;
  const std::vector<double> rad = rgb ? radiance_error(m, ref) : std::vector<double>();
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      float* o = &e.data[(size_t(y) * size_t(m.width) + size_t(x)) * 3];
      o[0] = ma >= 0 ? m.at(x, y, ma) - ref.at(x, y, ra) : 0.0f;
      o[1] = mt >= 0 ? m.at(x, y, mt) - ref.at(x, y, rt) : 0.0f;
      o[2] = rgb ? float(rad[size_t(y) * size_t(m.width) + size_t(x)]) : 0.0f;
    }
  return e;
}

nlohmann::json candidate_metrics(const ChannelImage& c, const ChannelImage& ref, const std::string& file) {
  const bool has_a = c.channel("A") >= 0, has_t = c.channel("transmittance") >= 0;
  if (!has_a && !has_t) throw Error({file, "channels"}, "the candidate needs an A or a transmittance channel");
  for (size_t k = 0; k < c.names.size(); ++k) {
    const std::string& n = c.names[k];
    if (n == "distance") continue;  // +inf means "no surface"
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x)
        if (!std::isfinite(c.at(x, y, int(k))))
          throw Error({file, "channel " + n}, "non-finite value at pixel (" + std::to_string(x) + ", " + std::to_string(y) + ")");
  }
  ChannelImage a = c;  // make sure both A and transmittance exist
  if (!has_a || !has_t) {
    a.names.push_back(has_a ? "transmittance" : "A");
    const int src = has_a ? c.channel("A") : c.channel("transmittance");
    const size_t n0 = c.names.size();
    a.data.assign(size_t(c.width) * size_t(c.height) * (n0 + 1), 0.0f);
    for (size_t p = 0; p < size_t(c.width) * size_t(c.height); ++p) {
      for (size_t k = 0; k < n0; ++k) a.data[p * (n0 + 1) + k] = c.data[p * n0 + k];
      a.data[p * (n0 + 1) + n0] = 1.0f - c.data[p * n0 + size_t(src)];
    }
  }
  nlohmann::json px;
  px["alpha"] = to_json(error_stats(channel_error(a, "A", ref, "A"), a.width));
  px["transmittance"] = to_json(error_stats(channel_error(a, "transmittance", ref, "transmittance"), a.width));
  if (a.channel("tau") >= 0) px["tau"] = to_json(error_stats(channel_error(a, "tau", ref, "tau"), a.width));
  if (a.channel("R") >= 0 && a.channel("G") >= 0 && a.channel("B") >= 0) {
    const ErrorStats rs = error_stats(radiance_error(a, ref), a.width);
    px["radiance"] = to_json(rs);
    px["radiance"]["psnr"] = std::isfinite(psnr(rs.rmse)) ? nlohmann::json(psnr(rs.rmse)) : nlohmann::json(999.0);
  }
  if (a.channel("distance") >= 0) {
    std::vector<double> rel = channel_error(a, "distance", ref, "distance");
    const int cd = ref.channel("distance");
    for (int y = 0; y < a.height; ++y)
      for (int x = 0; x < a.width; ++x) {
        const double d = ref.at(x, y, cd);
        double& e = rel[size_t(y) * size_t(a.width) + size_t(x)];
        if (std::isfinite(d) && d > 0) e /= d;
      }
    px["distance_rel"] = to_json(error_stats(rel, a.width));
  }
  return px;
}

ValidateOutput run_validation(const Scene& scene, const ValidateOptions& opt) {
  auto want = [&](const char* g) { return opt.metrics.empty() || opt.metrics.count(g) > 0; };
  auto say = [&](const std::string& s) {
    if (opt.progress) opt.progress(s);
  };
  const int W = opt.width, H = opt.height;
  ValidateOutput out;
  nlohmann::json& res = out.results;
  res["schema"] = "sbv-results/1";
  res["scene"] = scene.path;
  res["camera"] = scene.cameras[size_t(opt.camera)].name;
  res["size"] = {W, H};
  res["times"] = opt.times;
  res["density"] = to_string(opt.density);
  res["particle_scale"] = opt.base.particle_scale;
  nlohmann::json metrics = nlohmann::json::array();
  for (const char* g : kMetricGroups)
    if (want(g) && !(std::string(g) == "popping" && opt.times.size() < 2)) metrics.push_back(g);
  res["metrics"] = metrics;

  // 1. The exact reference, once per time, shared by all methods.
  const auto t_ref = std::chrono::steady_clock::now();
  std::vector<Frame> frames;
  ReferenceOptions ro;
  ro.density = opt.density;
  ro.blend = want("budget");  // only the compositing stage reads blend.*
  nlohmann::json ref_frames = nlohmann::json::array();
  const bool need_pairs = want("fragment") || want("coverage") || want("clipping");
  for (double t : opt.times) {
    say("reference t=" + std::to_string(t));
    Frame f;
    f.t = t;
    f.ref = render_reference(scene, opt.camera, t, W, H, ro, nullptr);
    f.distance = channel_plane(f.ref, "distance");
    const View view = make_view(scene, opt.camera, t, W, H);
    if (need_pairs) f.exact = exact_pairs(scene, view, t, f.distance);
    if (want("clipping")) f.cut_mask = surface_cut_mask(f.exact, W, H, f.distance);
    nlohmann::json rf = {{"time", t}};
    if (want("budget")) {
      // Method-independent stages: the density model (article heuristic
      // against the true linear falloff) and compositing (sorted blend of
      // exact alphas against exact integration).
      ReferenceOptions lin = ro;
      lin.density = DensityModel::linear;
      lin.blend = false;
      ReferenceOptions art = ro;
      art.density = DensityModel::article;
      const ChannelImage a = opt.density == DensityModel::article ? f.ref : render_reference(scene, opt.camera, t, W, H, art, nullptr);
      const ChannelImage l = opt.density == DensityModel::linear ? f.ref : render_reference(scene, opt.camera, t, W, H, lin, nullptr);
      rf["density_model"] = {{"alpha", to_json(error_stats(channel_error(a, "A", l, "A"), W))},
                             {"tau", to_json(error_stats(channel_error(a, "tau", l, "tau"), W))}};
      rf["compositing"] = {{"radiance", to_json(error_stats(radiance_error(f.ref, f.ref, "blend."), W))}};
    }
    ref_frames.push_back(rf);
    frames.push_back(std::move(f));
  }
  res["reference"] = {{"seconds", seconds_since(t_ref)}, {"frames", ref_frames}};
  out.reference = frames.front().ref;

  // 2. Each method, as parallel tasks (their renders nest their own
  // parallelism); results are kept by method index, so the output does not
  // depend on the schedule.
  std::vector<nlohmann::json> method_results(opt.methods.size());
  std::vector<MethodImages> method_images(opt.methods.size());
  std::mutex say_mutex;
  tbb::parallel_for(size_t(0), opt.methods.size(), [&](size_t mi) {
    const SplatMethod method = opt.methods[mi];
    const std::string name = to_string(method);
    {
      std::lock_guard<std::mutex> lock(say_mutex);
      say(name + " (" + std::to_string(mi + 1) + "/" + std::to_string(opt.methods.size()) + ")");
    }
    SplatOptions so = opt.base;
    so.method = method;
    nlohmann::json mj = {{"frames", nlohmann::json::array()}};
    double render_seconds = 0;
    ChannelImage prev_cov;
    double pop = 0;
    nlohmann::json pop_where = nullptr;
    for (size_t fi = 0; fi < frames.size(); ++fi) {
      const Frame& f = frames[fi];
      const auto t0 = std::chrono::steady_clock::now();
      std::vector<SplatFragment> log;
      SplatStats st;
      const ChannelImage img = render_splat(scene, opt.camera, f.t, W, H, so, &st, (want("fragment") || want("coverage")) ? &log : nullptr);
      render_seconds += seconds_since(t0);
      nlohmann::json fj = {{"time", f.t}, {"render_seconds", st.seconds}, {"fragments", st.fragments}};
      if (want("pixel")) {
        nlohmann::json px;
        px["tau"] = to_json(error_stats(channel_error(img, "tau", f.ref, "tau"), W));
        px["transmittance"] = to_json(error_stats(channel_error(img, "transmittance", f.ref, "transmittance"), W));
        px["alpha"] = to_json(error_stats(channel_error(img, "A", f.ref, "A"), W));
        const ErrorStats rs = error_stats(radiance_error(img, f.ref), W);
        px["radiance"] = to_json(rs);
        px["radiance"]["psnr"] = std::isfinite(psnr(rs.rmse)) ? nlohmann::json(psnr(rs.rmse)) : nlohmann::json(999.0);
        std::vector<double> drel = channel_error(img, "distance", f.ref, "distance");
        for (size_t p = 0; p < drel.size(); ++p)
          if (std::isfinite(f.distance[p]) && f.distance[p] > 0) drel[p] /= f.distance[p];
        px["distance_rel"] = to_json(error_stats(drel, W));
        fj["pixel"] = px;
      }
      if (want("fragment") || want("coverage")) {
        // Per-fragment figures at the particle target's resolution.
        int tw, th;
        particle_target_size(W, H, so.particle_scale, &tw, &th);
        const View tview = make_view(scene, opt.camera, f.t, tw, th);
        std::vector<ExactPair> texact;
        if (tw == W && th == H) {
          texact = f.exact;
        } else {
          const ChannelImage tref = render_reference(scene, opt.camera, f.t, tw, th, ro, nullptr);
          texact = exact_pairs(scene, tview, f.t, channel_plane(tref, "distance"));
        }
        const FragmentMetrics fm = fragment_metrics(scene, tview, log, texact);
        const nlohmann::json all = to_json(fm);
        if (want("fragment"))
          fj["fragment"] = {{"fragments", all["fragments"]}, {"ds_abs", all["ds_abs"]}, {"ds_rel", all["ds_rel"]},
                            {"alpha", all["alpha"]}, {"negative_alpha", all["negative_alpha"]}};
        if (want("coverage"))
          fj["coverage"] = {{"missed_pairs", all["coverage_missed_pairs"]}, {"missed_pixels", all["coverage_missed_pixels"]},
                            {"missed_fraction", all["coverage_missed_fraction"]}, {"exact_pairs", all["exact_pairs"]},
                            {"extra_fragments", all["extra_fragments"]}};
      }
      // The coverage-exact render: the budget's coverage stage, and the
      // artifact scores are taken on it so that quad-edge coverage error
      // (scored on its own) does not count as clipping or popping.
      ChannelImage cov;
      if (want("clipping") || (want("popping") && frames.size() > 1) || want("budget")) {
        SplatOptions s2 = so;
        s2.exact_coverage = true;
        cov = render_splat(scene, opt.camera, f.t, W, H, s2, nullptr);
      }
      if (want("budget")) {
        // Replace one approximation at a time by its exact counterpart.
        const double total_a = rmse_of(channel_error(img, "A", f.ref, "A"));
        const double total_r = rmse_of(radiance_error(img, f.ref));
        nlohmann::json stages = nlohmann::json::array();
        auto stage = [&](const char* label, SplatOptions s2, const char* note, const ChannelImage* done = nullptr) {
          const ChannelImage e = done ? *done : render_splat(scene, opt.camera, f.t, W, H, s2, nullptr);
          const double a = rmse_of(channel_error(e, "A", f.ref, "A")), r = rmse_of(radiance_error(e, f.ref));
          nlohmann::json sj = {{"stage", label}, {"alpha_rmse", a}, {"radiance_rmse", r},
                               {"share", total_a > 0 ? (total_a - a) / total_a : 0.0}};
          if (note) sj["note"] = note;
          stages.push_back(sj);
        };
        // A stage the method does not have changes nothing: reported, not rendered.
        auto same = [&](const char* label, const char* note) {
          stages.push_back({{"stage", label}, {"alpha_rmse", total_a}, {"radiance_rmse", total_r}, {"share", 0.0}, {"note", note}});
        };
        const bool exact_geometry = method == SplatMethod::spherical_exact;
        const bool full_chord = method == SplatMethod::planar || method == SplatMethod::soft;
        SplatOptions s2 = so;
        s2.exact_d = true;
        if (exact_geometry) same("ray-centre distance", "exact already: d from the pixel ray");
        else stage("ray-centre distance", s2, nullptr);
        s2 = so;
        s2.exact_centre = true;
        if (exact_geometry) same("interval centre", "exact already: the closest point t_c");
        else if (full_chord) same("interval centre", "planar methods use the full chord: no interval");
        else stage("interval centre", s2, nullptr);
        same("near clip", "exact already: Fmin = f |Q| / -Q.z with Q on the pixel ray is f / -v.z");
        s2 = so;
        s2.distance_map = &f.distance;
        stage("distance map", s2, nullptr);
        if (exact_geometry) same("coverage", "exact already: quads cover the silhouette");
        else stage("coverage", so, nullptr, &cov);  // the coverage-exact render made above
        if (so.particle_scale > 1) {
          s2 = so;
          s2.particle_scale = 1;
          stage("particle target", s2, nullptr);
        }
        if (so.distance_half || so.target_8bit) {
          s2 = so;
          s2.distance_half = false;
          s2.target_8bit = false;
          stage("storage", s2, nullptr);
        }
        s2 = so;
        s2.phase_table = false;
        stage("tables", s2, nullptr);
        s2 = so;
        s2.exact_d = s2.exact_centre = s2.exact_coverage = true;
        s2.distance_map = &f.distance;
        s2.particle_scale = 1;
        s2.distance_half = s2.target_8bit = false;
        s2.phase_table = false;
        stage("all of the above", s2, nullptr);
        fj["budget"] = {{"alpha_rmse", total_a}, {"radiance_rmse", total_r}, {"stages", stages},
                        {"reference_stages", ref_frames[fi]}};
      }
      if (want("clipping")) {
        int x, y;
        const double c = clipping_score(cov, f.ref, f.cut_mask, &x, &y);
        fj["clipping"] = {{"score", c}, {"pixel", {x, y}}};
      }
      if (want("popping") && frames.size() > 1) {
        if (fi > 0) {
          int x, y;
          const double p = popping_score(prev_cov, cov, frames[fi - 1].ref, f.ref, &x, &y);
          if (pop_where.is_null() || p > pop) {
            pop = p;
            pop_where = {{"time", f.t}, {"pixel", {x, y}}};
          }
        }
        prev_cov = std::move(cov);
      }
      if (fi == 0) method_images[mi] = MethodImages{img, error_image(img, f.ref)};
      mj["frames"].push_back(fj);
    }
    if (want("popping") && frames.size() > 1) mj["popping"] = {{"score", pop}, {"where", pop_where}};
    mj["render_seconds"] = render_seconds;
    method_results[mi] = std::move(mj);
  });
  nlohmann::json per_method = nlohmann::json::object();
  for (size_t mi = 0; mi < opt.methods.size(); ++mi) {
    per_method[to_string(opt.methods[mi])] = std::move(method_results[mi]);
    out.images[to_string(opt.methods[mi])] = std::move(method_images[mi]);
  }
  res["results"] = per_method;
  return out;
}

}  // namespace sbv
