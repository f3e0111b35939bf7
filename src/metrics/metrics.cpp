#include "metrics/metrics.h"

#include "scene/animation.h"
#include "shade/volume.h"
#include "util/error.h"

#include <algorithm>
#include <cmath>

namespace sbv {

ErrorStats error_stats(const std::vector<double>& values, int width, const std::vector<int>* where) {
  ErrorStats s;
  std::vector<double> finite;
  finite.reserve(values.size());
  double sum = 0, sum2 = 0;
  for (size_t i = 0; i < values.size(); ++i) {
    const double v = values[i];
    if (std::isnan(v)) { ++s.nan; continue; }
    if (std::isinf(v)) { ++s.inf; continue; }
    finite.push_back(v);
    sum += v;
    sum2 += v * v;
    if (v > s.max || s.max_x < 0) {
      s.max = v;
      if (where) { s.max_x = (*where)[2 * i]; s.max_y = (*where)[2 * i + 1]; }
      else if (width > 0) { s.max_x = int(i % size_t(width)); s.max_y = int(i / size_t(width)); }
      else { s.max_x = 0; s.max_y = 0; }
    }
  }
  s.count = finite.size();
  if (s.count == 0) { s.max_x = s.max_y = -1; return s; }
  s.mean = sum / double(s.count);
  s.rmse = std::sqrt(sum2 / double(s.count));
  auto pct = [&](double p) {
    const size_t k = std::min(finite.size() - 1, size_t(std::floor(p * double(finite.size() - 1) + 0.5)));
    std::nth_element(finite.begin(), finite.begin() + ptrdiff_t(k), finite.end());
    return finite[k];
  };
  s.p50 = pct(0.50);
  s.p95 = pct(0.95);
  s.p99 = pct(0.99);
  return s;
}

nlohmann::json to_json(const ErrorStats& s) {
  return {{"count", s.count}, {"nan", s.nan}, {"inf", s.inf}, {"nonfinite", s.nan + s.inf}, {"mean", s.mean},
          {"rmse", s.rmse}, {"max", s.max}, {"max_pixel", {s.max_x, s.max_y}}, {"p50", s.p50}, {"p95", s.p95}, {"p99", s.p99}};
}

namespace {
int need_channel(const ChannelImage& img, const char* name) {
  const int c = img.channel(name);
  if (c < 0) throw Error({"", name}, std::string("image lacks channel ") + name);
  return c;
}
}  // namespace

std::vector<double> channel_error(const ChannelImage& m, const char* name, const ChannelImage& ref, const char* ref_name) {
  const int cm = need_channel(m, name), cr = need_channel(ref, ref_name);
  std::vector<double> e(size_t(m.width) * size_t(m.height));
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      const double a = m.at(x, y, cm), b = ref.at(x, y, cr);
      // Both infinite the same way (no surface in either) is agreement.
      e[size_t(y) * size_t(m.width) + size_t(x)] = (std::isinf(a) && a == b) ? 0.0 : std::abs(a - b);
    }
  return e;
}

std::vector<double> radiance_error(const ChannelImage& m, const ChannelImage& ref, const char* ref_prefix) {
  const std::string p(ref_prefix);
  const int r = need_channel(m, "R"), g = need_channel(m, "G"), b = need_channel(m, "B");
  const int rr = need_channel(ref, (p + "R").c_str()), rg = need_channel(ref, (p + "G").c_str()), rb = need_channel(ref, (p + "B").c_str());
  std::vector<double> e(size_t(m.width) * size_t(m.height));
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      const double dr = m.at(x, y, r) - ref.at(x, y, rr), dg = m.at(x, y, g) - ref.at(x, y, rg), db = m.at(x, y, b) - ref.at(x, y, rb);
      e[size_t(y) * size_t(m.width) + size_t(x)] = std::sqrt((dr * dr + dg * dg + db * db) / 3.0);
    }
  return e;
}

double psnr(double rmse, double peak) { return rmse > 0 ? 20.0 * std::log10(peak / rmse) : inf; }

int flat_particle_id(const Scene& scene, int system, int index) {
  int off = 0;
  for (int s = 0; s < system; ++s) off += int(scene.particles[size_t(s)].positions.size());
  return off + index;
}

std::vector<ExactPair> exact_pairs(const Scene& scene, const View& view, double t, const std::vector<float>& distance) {
  const auto ps = view_particles(scene, world_from_nodes(scene, t), view, nullptr);
  std::vector<ExactPair> out;
  for (const ViewParticle& p : ps) {
    const PixelRect bounds = sphere_raster_bounds(view, p.p, p.r);
    const int id = flat_particle_id(scene, p.system, p.index);
    for (int y = bounds.y0; y < bounds.y1; ++y)
      for (int x = bounds.x0; x < bounds.x1; ++x) {
        const vec3 v = camera_ray_direction(view, x + 0.5, y + 0.5);
        SphereChord ch;
        if (!ray_sphere_chord(p.p, p.r, v, &ch)) continue;
        const double t_near = view.znear / -v.z;
        if (!(ch.tc + ch.w > t_near)) continue;  // wholly in front of the near plane on this ray
        double a, b;
        const double D = distance[size_t(y) * size_t(view.width) + size_t(x)];
        const double ds = clipped_length(ch, t_near, std::isfinite(D) ? D : inf, &a, &b);
        out.push_back(ExactPair{x, y, id, ds, -std::expm1(-p.tau * (p.r - ch.d) / p.r * ds), ch.d, ch.tc - ch.w, ch.tc + ch.w});
      }
  }
  std::sort(out.begin(), out.end(), [](const ExactPair& a, const ExactPair& b) {
    if (a.y != b.y) return a.y < b.y;
    if (a.x != b.x) return a.x < b.x;
    return a.particle < b.particle;
  });
  return out;
}

FragmentMetrics fragment_metrics(const Scene& scene, const View& view, const std::vector<SplatFragment>& log,
                                 const std::vector<ExactPair>& exact) {
  FragmentMetrics fm;
  fm.fragments = log.size();
  auto key = [&](int x, int y, int id) { return (uint64_t(uint32_t(y)) * uint64_t(view.width) + uint64_t(uint32_t(x))) * 0x100000000ull + uint64_t(uint32_t(id)); };
  std::vector<std::pair<uint64_t, size_t>> logged;
  logged.reserve(log.size());
  for (size_t i = 0; i < log.size(); ++i) logged.push_back({key(log[i].x, log[i].y, flat_particle_id(scene, log[i].system, log[i].index)), i});
  std::sort(logged.begin(), logged.end());
  std::vector<double> ds_abs, ds_rel, al;
  std::vector<int> w_abs, w_rel, w_al;
  std::vector<char> matched(log.size(), 0);
  int last_missed_x = -1, last_missed_y = -1;
  for (const ExactPair& e : exact) {
    const uint64_t k = key(e.x, e.y, e.particle);
    auto it = std::lower_bound(logged.begin(), logged.end(), std::make_pair(k, size_t(0)));
    const bool found = it != logged.end() && it->first == k;
    if (e.ds > 0) ++fm.exact_pairs;
    if (!found) {
      if (e.ds > 0) {
        ++fm.missed_pairs;
        if (e.x != last_missed_x || e.y != last_missed_y) ++fm.missed_pixels;
        last_missed_x = e.x;
        last_missed_y = e.y;
      }
      continue;
    }
    const SplatFragment& f = log[it->second];
    matched[it->second] = 1;
    ds_abs.push_back(std::abs(double(f.ds) - e.ds));
    w_abs.insert(w_abs.end(), {e.x, e.y});
    if (e.ds > 0) {
      ds_rel.push_back(std::abs(double(f.ds) - e.ds) / e.ds);
      w_rel.insert(w_rel.end(), {e.x, e.y});
    }
    al.push_back(std::abs(double(f.alpha) - e.alpha));
    w_al.insert(w_al.end(), {e.x, e.y});
  }
  for (size_t i = 0; i < log.size(); ++i) {
    if (log[i].alpha < 0) ++fm.negative_alpha;
    if (!matched[i] && log[i].alpha != 0.0f) ++fm.extra_fragments;  // the exact ray misses this sphere
  }
  fm.ds_abs = error_stats(ds_abs, 0, &w_abs);
  fm.ds_rel = error_stats(ds_rel, 0, &w_rel);
  fm.alpha = error_stats(al, 0, &w_al);
  return fm;
}

nlohmann::json to_json(const FragmentMetrics& f) {
  return {{"fragments", f.fragments}, {"ds_abs", to_json(f.ds_abs)}, {"ds_rel", to_json(f.ds_rel)}, {"alpha", to_json(f.alpha)},
          {"negative_alpha", f.negative_alpha}, {"coverage_missed_pairs", f.missed_pairs},
          {"coverage_missed_pixels", f.missed_pixels}, {"exact_pairs", f.exact_pairs},
          {"coverage_missed_fraction", f.exact_pairs ? double(f.missed_pairs) / double(f.exact_pairs) : 0.0},
          {"extra_fragments", f.extra_fragments}};
}

std::vector<char> surface_cut_mask(const std::vector<ExactPair>& exact, int width, int height, const std::vector<float>& distance) {
  // A pair's chord is cut by the surface where D lies inside it.
  std::vector<char> mask(size_t(width) * size_t(height), 0);
  for (const ExactPair& e : exact) {
    const size_t px = size_t(e.y) * size_t(width) + size_t(e.x);
    const double D = distance[px];
    if (std::isfinite(D) && e.t0 < D && D < e.t1) mask[px] = 1;
  }
  return mask;
}

double clipping_score(const ChannelImage& m, const ChannelImage& ref, const std::vector<char>& mask, int* wx, int* wy) {
  const int cm = need_channel(m, "A"), cr = need_channel(ref, "A");
  double worst = 0;
  *wx = *wy = -1;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x)
      for (int k = 0; k < 2; ++k) {
        const int x2 = x + (k == 0), y2 = y + (k == 1);
        if (x2 >= m.width || y2 >= m.height) continue;
        if (!mask[size_t(y) * size_t(m.width) + size_t(x)] || !mask[size_t(y2) * size_t(m.width) + size_t(x2)]) continue;
        const double jm = std::abs(double(m.at(x, y, cm)) - m.at(x2, y2, cm));
        const double jr = std::abs(double(ref.at(x, y, cr)) - ref.at(x2, y2, cr));
        if (jm - jr > worst) { worst = jm - jr; *wx = x; *wy = y; }
      }
  return worst;
}

double popping_score(const ChannelImage& m0, const ChannelImage& m1, const ChannelImage& r0, const ChannelImage& r1, int* wx,
                     int* wy) {
  const int cm = need_channel(m0, "A"), cr = need_channel(r0, "A");
  double worst = 0;
  *wx = *wy = -1;
  for (int y = 0; y < m0.height; ++y)
    for (int x = 0; x < m0.width; ++x) {
      const double e = std::abs(double(m1.at(x, y, cm)) - m0.at(x, y, cm)) - std::abs(double(r1.at(x, y, cr)) - r0.at(x, y, cr));
      if (e > worst) { worst = e; *wx = x; *wy = y; }
    }
  return worst;
}

}  // namespace sbv
