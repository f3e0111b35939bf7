#include "shade/volume.h"

#include <algorithm>
#include <string>

namespace sbv {

const char* to_string(DensityModel m) {
  switch (m) {
    case DensityModel::article: return "article";
    case DensityModel::constant: return "constant";
    case DensityModel::linear: return "linear";
  }
  return "?";
}

bool parse_density_model(const std::string& s, DensityModel* out) {
  if (s == "article") *out = DensityModel::article;
  else if (s == "constant") *out = DensityModel::constant;
  else if (s == "linear") *out = DensityModel::linear;
  else return false;
  return true;
}

namespace {

// G(s) = (s sqrt(s^2 + d^2) + d^2 asinh(s / d)) / 2, an antiderivative of
// sqrt(s^2 + d^2); at d = 0 it is s |s| / 2.
double G(double s, double d) {
  const double h = std::sqrt(s * s + d * d);
  const double as = d > 0.0 ? d * d * std::asinh(s / d) : 0.0;
  return 0.5 * (s * h + as);
}

// 1 - sqrt(s^2 + d^2) / r written as (r^2 - s^2 - d^2) / (r (r + h)), free
// of cancellation where it is small.
double linear_profile(double s, double d, double r) {
  const double h = std::sqrt(s * s + d * d);
  return (r - h) * (r + h) / (r * (r + h));
}

// 8-point Gauss-Legendre nodes and weights on [-1, 1].
constexpr double kGLx[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267, 0.9602898564975363};
constexpr double kGLw[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};

}  // namespace

double optical_depth(DensityModel model, double tau, double r, const SphereChord& ch, double a, double b) {
  const double len = b - a;
  if (!(len > 0.0)) return 0.0;
  switch (model) {
    case DensityModel::constant: return tau * len;
    case DensityModel::article: return tau * ((r - ch.d) / r) * len;
    case DensityModel::linear: {
      const double s1 = a - ch.tc, s2 = b - ch.tc;
      // Short pieces (near tangency, or thin clips): the closed form loses
      // digits to cancellation; the integrand is smooth there and 8-point
      // Gauss-Legendre is exact to rounding.
      if (len < 0.125 * r) {
        const double m = 0.5 * (s1 + s2), h = 0.5 * len;
        double sum = 0.0;
        for (int i = 0; i < 4; ++i)
          sum += kGLw[i] * (linear_profile(m - h * kGLx[i], ch.d, r) + linear_profile(m + h * kGLx[i], ch.d, r));
        return tau * h * sum;
      }
      return tau * (len - (G(s2, ch.d) - G(s1, ch.d)) / r);
    }
  }
  return 0.0;
}

double extinction_at(DensityModel model, double tau, double r, const SphereChord& ch, double t) {
  switch (model) {
    case DensityModel::constant: return tau;
    case DensityModel::article: return tau * (r - ch.d) / r;
    case DensityModel::linear: return tau * std::max(0.0, linear_profile(t - ch.tc, ch.d, r));
  }
  return 0.0;
}

RayIntegral integrate_exact(const std::vector<RaySegment>& segs, DensityModel model, IntegrateScratch* scratch,
                            int linear_subdivisions) {
  RayIntegral out;
  if (segs.empty()) return out;
  if (segs.size() == 1) {  // the common case: one particle, no sweep
    const RaySegment& s = segs[0];
    out.radiance = s.source * -s.em1;
    out.transmittance = 1.0 + s.em1;
    out.tau = s.depth;
    return out;
  }
  // Entries in order of (a, id); the active set kept sorted by (b, id), so
  // the next event is either the next entry or the first active exit.
  auto& order = scratch->order;
  order.resize(segs.size());
  for (size_t i = 0; i < segs.size(); ++i) order[i] = int(i);
  std::sort(order.begin(), order.end(), [&](int x, int y) {
    if (segs[x].a != segs[y].a) return segs[x].a < segs[y].a;
    return segs[x].id < segs[y].id;
  });
  auto exits_before = [&](int x, int y) {
    if (segs[x].b != segs[y].b) return segs[x].b < segs[y].b;
    return segs[x].id < segs[y].id;
  };
  auto& act = scratch->active;
  act.clear();
  double T = 1.0, tau_sum = 0.0;
  vec3 L(0.0);
  size_t k = 0;
  double t = segs[order[0]].a;
  while (k < order.size() || !act.empty()) {
    const double next_entry = k < order.size() ? segs[order[k]].a : inf;
    const double next_exit = act.empty() ? inf : segs[act.front()].b;
    const double t_next = std::min(next_entry, next_exit);
    if (!act.empty() && t_next > t) {
      // Integrate [t, t_next] with the active set fixed.
      const int pieces = (model == DensityModel::linear && act.size() > 1) ? linear_subdivisions : 1;
      for (int p = 0; p < pieces; ++p) {
        const double a = p == 0 ? t : t + (t_next - t) * p / pieces;
        const double b = p + 1 == pieces ? t_next : t + (t_next - t) * (p + 1) / pieces;
        if (act.size() == 1 && pieces == 1) {  // one particle over the piece
          const RaySegment& s = segs[size_t(act[0])];
          if (a == s.a && b == s.b) {  // ... and over its whole extent: cached
            L += T * s.source * -s.em1;
            T *= 1.0 + s.em1;
            tau_sum += s.depth;
            continue;
          }
        }
        double depth = 0.0;
        vec3 weighted(0.0);
        for (int j : act) {
          const RaySegment& s = segs[size_t(j)];
          const double dj = (a == s.a && b == s.b) ? s.depth : optical_depth(model, s.tau, s.r, s.chord, a, b);
          depth += dj;
          weighted += dj * s.source;
        }
        if (!(depth > 0.0)) continue;
        const double Tp = std::exp(-depth);
        L += T * (weighted / depth) * (1.0 - Tp);
        T *= Tp;
        tau_sum += depth;
      }
    }
    t = t_next;
    if (next_exit <= next_entry) {
      act.erase(act.begin());
    } else {
      const int j = order[k++];
      act.insert(std::upper_bound(act.begin(), act.end(), j, exits_before), j);
    }
  }
  out.radiance = L;
  out.transmittance = T;
  out.tau = tau_sum;
  return out;
}

RayIntegral blend_sorted(const std::vector<RaySegment>& segs, IntegrateScratch* scratch) {
  // Far to near by sort_key; ties by entry distance, then id: a total order.
  auto& order = scratch->order;
  order.resize(segs.size());
  for (size_t i = 0; i < segs.size(); ++i) order[i] = int(i);
  std::sort(order.begin(), order.end(), [&](int x, int y) {
    const RaySegment &p = segs[x], &q = segs[y];
    if (p.sort_key != q.sort_key) return p.sort_key > q.sort_key;
    if (p.a != q.a) return p.a > q.a;
    return p.id > q.id;
  });
  RayIntegral out;
  vec3 L(0.0);
  double T = 1.0;
  for (int i : order) {
    const RaySegment& s = segs[size_t(i)];
    const double alpha = -s.em1;
    L = L * (1.0 - alpha) + alpha * s.source;
    T *= 1.0 - alpha;
    out.tau += s.depth;
  }
  out.radiance = L;
  out.transmittance = T;
  return out;
}

}  // namespace sbv
