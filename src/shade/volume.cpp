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

RayIntegral integrate_exact(const std::vector<RaySegment>& segs, DensityModel model, std::vector<double>* scratch,
                            int linear_subdivisions) {
  RayIntegral out;
  if (segs.empty()) return out;
  if (segs.size() == 1) {  // the common case: one particle, no sweep
    const RaySegment& s = segs[0];
    const double T = std::exp(-s.depth);
    out.radiance = s.source * (1.0 - T);
    out.transmittance = T;
    out.tau = s.depth;
    return out;
  }
  // Sorted end points of all segments.
  std::vector<double>& ev = *scratch;
  ev.clear();
  for (const auto& s : segs) {
    ev.push_back(s.a);
    ev.push_back(s.b);
  }
  std::sort(ev.begin(), ev.end());
  double T = 1.0;
  vec3 L(0.0);
  double tau_sum = 0.0;
  for (size_t k = 0; k + 1 < ev.size(); ++k) {
    const double e0 = ev[k], e1 = ev[k + 1];
    if (!(e1 > e0)) continue;
    int active = 0;
    for (const auto& s : segs) active += (s.a < e1 && s.b > e0) ? 1 : 0;
    if (active == 0) continue;
    const int pieces = (model == DensityModel::linear && active > 1) ? linear_subdivisions : 1;
    for (int p = 0; p < pieces; ++p) {
      const double a = e0 + (e1 - e0) * p / pieces;
      const double b = p + 1 == pieces ? e1 : e0 + (e1 - e0) * (p + 1) / pieces;
      double depth = 0.0;
      vec3 weighted(0.0);
      for (const auto& s : segs) {
        if (!(s.a < e1 && s.b > e0)) continue;
        // Each active segment covers the whole piece [a, b].
        const double dj = optical_depth(model, s.tau, s.r, s.chord, a, b);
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
  out.radiance = L;
  out.transmittance = T;
  out.tau = tau_sum;
  return out;
}

RayIntegral blend_sorted(std::vector<RaySegment>& segs) {
  // Far to near; ties broken by entry distance so the order is total.
  std::sort(segs.begin(), segs.end(), [](const RaySegment& x, const RaySegment& y) {
    if (x.sort_key != y.sort_key) return x.sort_key > y.sort_key;
    return x.a > y.a;
  });
  RayIntegral out;
  vec3 L(0.0);
  double T = 1.0;
  for (const auto& s : segs) {
    const double alpha = -std::expm1(-s.depth);
    L = L * (1.0 - alpha) + alpha * s.source;
    T *= 1.0 - alpha;
    out.tau += s.depth;
  }
  out.radiance = L;
  out.transmittance = T;
  return out;
}

}  // namespace sbv
