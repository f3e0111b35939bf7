#include "shade/volume.h"

#include "util/error.h"
#include "util/table.h"

#include <algorithm>
#include <string>

namespace sbv {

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

double constant_depth(double tau, double, const SphereChord&, double a, double b) {
  const double len = b - a;
  return len > 0.0 ? tau * len : 0.0;
}
double constant_extinction(double tau, double, const SphereChord&, double) { return tau; }

double article_depth(double tau, double r, const SphereChord& ch, double a, double b) {
  const double len = b - a;
  return len > 0.0 ? tau * ((r - ch.d) / r) * len : 0.0;
}
double article_extinction(double tau, double r, const SphereChord& ch, double) { return tau * (r - ch.d) / r; }

double linear_depth(double tau, double r, const SphereChord& ch, double a, double b) {
  const double len = b - a;
  if (!(len > 0.0)) return 0.0;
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
double linear_extinction(double tau, double r, const SphereChord& ch, double t) {
  return tau * std::max(0.0, linear_profile(t - ch.tc, ch.d, r));
}

}  // namespace

const std::vector<DensityModelInfo>& density_models() {
  static const std::vector<DensityModelInfo> kDensityModels = {
      {"article", "the article's heuristic: tau (1 - d/r) per unit length, d the ray's distance to the centre", false,
       article_depth, article_extinction},
      {"constant", "tau everywhere inside the sphere", false, constant_depth, constant_extinction},
      {"linear", "true radial falloff rho(x) = tau (1 - |x - P| / r)", true, linear_depth, linear_extinction},
  };
  return kDensityModels;
}

DensityModel find_density_model(const std::string& name) { return find_row(density_models(), name); }

std::string density_model_names() { return row_names(density_models()); }

DensityModel density_model(const std::string& name) {
  if (DensityModel m = find_density_model(name)) return m;
  throw Error({"", "--density"}, "expected " + density_model_names() + "; got \"" + name + "\"");
}

namespace {

// A sum that terms are added to and taken from again: Neumaier's
// compensated summation, so that removing a large term leaves the small
// ones with their digits (a plain running sum would keep an error of
// eps x the largest term ever added).
struct CompensatedSum {
  double s = 0.0, c = 0.0;
  void add(double x) {
    const double t = s + x;
    c += std::abs(s) >= std::abs(x) ? (s - t) + x : (x - t) + s;
    s = t;
  }
  double value() const { return s + c; }
};

// The one-particle ray: its own depth, no sweep.
RayIntegral integrate_one(const RaySegment& s) {
  RayIntegral out;
  out.alpha = -std::expm1(-s.depth);
  out.radiance = s.source * out.alpha;
  out.transmittance = std::exp(-s.depth);
  out.tau = s.depth;
  return out;
}

// Indices of the segments with b > a in order of (a, id) (entries) or of
// (b, id) (exits): the sweep's events, so the order of `segs` does not
// matter. Sorted as compact (key, id, index) records rather than through
// the segments.
void sort_events(const std::vector<RaySegment>& segs, IntegrateScratch* scratch, bool at_exit, std::vector<int>* out) {
  auto& ev = scratch->events;
  // Written field by field in place (push_back of a record built on the
  // stack was half of this function's time in perf).
  ev.resize(segs.size());
  size_t n = 0;
  for (size_t i = 0; i < segs.size(); ++i) {
    const RaySegment& s = segs[i];
    if (!(s.b > s.a)) continue;
    SweepEvent& e = ev[n++];
    e.t = at_exit ? s.b : s.a;
    e.id = s.id;
    e.index = int(i);
  }
  ev.resize(n);
  // The reference lists a ray's particles nearest centre first (its bins;
  // Embree's BVH roughly so), so an insertion sort moves few events; one
  // that has moved more than 8 per event (an order far from sorted, where
  // it would take quadratic time) leaves the rest to std::sort. Either
  // gives the one order of (t, id), a total order.
  auto before = [](const SweepEvent& x, const SweepEvent& y) { return x.t != y.t ? x.t < y.t : x.id < y.id; };
  const size_t budget = 8 * ev.size();
  size_t moves = 0, i = 1;
  for (; i < ev.size() && moves <= budget; ++i) {
    const SweepEvent e = ev[i];
    size_t j = i;
    for (; j > 0 && before(e, ev[j - 1]); --j) ev[j] = ev[j - 1];
    ev[j] = e;
    moves += i - j;
  }
  if (i < ev.size()) std::sort(ev.begin(), ev.end(), before);
  out->resize(ev.size());
  for (size_t k = 0; k < ev.size(); ++k) (*out)[k] = ev[k].index;
}

// Segments in entry order that do not overlap (each ends where or before
// the next begins): each is a piece of its own, so the sweep reduces to
// blending them front to back (the same operations, in the same order, as
// the sweep does for them).
RayIntegral integrate_disjoint(const std::vector<RaySegment>& segs, const std::vector<int>& entry) {
  RayIntegral out;
  double T = 1.0;
  for (int j : entry) {
    const RaySegment& s = segs[size_t(j)];
    out.radiance += T * s.source * -std::expm1(-s.depth);
    T *= std::exp(-s.depth);
    out.tau += s.depth;
  }
  out.transmittance = std::exp(-out.tau);
  out.alpha = -std::expm1(-out.tau);
  return out;
}

// Extinction constant along each chord (a model without varies_along_ray):
// on a piece between two events every active particle keeps its sigma_j,
// so L_out = L_in e^{-sigma l} + S (1 - e^{-sigma l}) with sigma = sum
// sigma_j and S the sigma-weighted mean source. Both sums are kept running
// (added on entry, taken away on exit): O(n log n) per ray, not
// O(n x overlap). Total depth is the sum of each segment's closed form.
RayIntegral integrate_constant_pieces(const std::vector<RaySegment>& segs, DensityModel model, IntegrateScratch* scratch) {
  auto& entry = scratch->order;
  auto& exit = scratch->active;
  sort_events(segs, scratch, false, &entry);
  bool disjoint = true;
  for (size_t k = 1; k < entry.size() && disjoint; ++k) disjoint = segs[size_t(entry[k - 1])].b <= segs[size_t(entry[k])].a;
  if (disjoint) return integrate_disjoint(segs, entry);
  sort_events(segs, scratch, true, &exit);
  auto& sigma = scratch->sigma;
  sigma.resize(segs.size());
  for (int j : entry) {
    const RaySegment& s = segs[size_t(j)];
    sigma[size_t(j)] = extinction_at(model, s.tau, s.r, s.chord, 0.5 * (s.a + s.b));
  }
  CompensatedSum sig, src[3];
  double T = 1.0;
  vec3 L(0.0);
  size_t i = 0, e = 0, active = 0;
  int last = -1;  // the segment entered last
  double t = entry.empty() ? 0.0 : segs[size_t(entry[0])].a;
  while (e < exit.size()) {
    const double next_entry = i < entry.size() ? segs[size_t(entry[i])].a : inf;
    const double next_exit = segs[size_t(exit[e])].b;
    const double t_next = std::min(next_entry, next_exit);
    if (active > 0 && t_next > t) {
      const RaySegment& s = segs[size_t(last)];
      if (active == 1 && s.a == t && s.b == t_next) {  // one particle over its whole extent: its own depth
        L += T * s.source * -std::expm1(-s.depth);
        T *= std::exp(-s.depth);
      } else if (const double sg = sig.value(); sg > 0.0) {
        const double depth = sg * (t_next - t);
        const vec3 mean(src[0].value() / sg, src[1].value() / sg, src[2].value() / sg);
        L += T * mean * -std::expm1(-depth);
        T *= std::exp(-depth);
      }
    }
    t = t_next;
    // Exits first at equal distances: a segment never exits before it enters (a < b).
    const bool leaving = next_exit <= next_entry;
    const int j = leaving ? exit[e++] : entry[i++];
    const double w = leaving ? -sigma[size_t(j)] : sigma[size_t(j)];
    const vec3& S = segs[size_t(j)].source;
    if (leaving && --active == 0) {  // nothing left: start the sums afresh
      sig = CompensatedSum{};
      for (CompensatedSum& c : src) c = CompensatedSum{};
      continue;
    }
    if (!leaving) {
      ++active;
      last = j;
    }
    sig.add(w);
    for (int k = 0; k < 3; ++k) src[k].add(w * S[k]);
  }
  RayIntegral out;
  out.radiance = L;
  for (int j : entry) out.tau += segs[size_t(j)].depth;
  out.transmittance = std::exp(-out.tau);
  out.alpha = -std::expm1(-out.tau);
  return out;
}

// Extinction varying along each chord: the active set kept sorted by (b,
// id); where particles overlap, the source integral T(t) sum_j sigma_j(t)
// S_j is taken by 8-point Gauss-Legendre on sub-pieces split at every active
// closest point (where sigma_j has its kink); depths stay in closed form.
RayIntegral integrate_varying_pieces(const std::vector<RaySegment>& segs, DensityModel model, IntegrateScratch* scratch) {
  auto& order = scratch->order;
  sort_events(segs, scratch, false, &order);
  auto exits_before = [&](int x, int y) {
    if (segs[x].b != segs[y].b) return segs[x].b < segs[y].b;
    return segs[x].id < segs[y].id;
  };
  auto& act = scratch->active;
  act.clear();
  double T = 1.0, tau_sum = 0.0;
  vec3 L(0.0);
  size_t k = 0;
  double t = order.empty() ? 0.0 : segs[size_t(order[0])].a;
  while (k < order.size() || !act.empty()) {
    const double next_entry = k < order.size() ? segs[size_t(order[k])].a : inf;
    const double next_exit = act.empty() ? inf : segs[size_t(act.front())].b;
    const double t_next = std::min(next_entry, next_exit);
    if (!act.empty() && t_next > t) {
      if (act.size() > 1) {
        const vec3& S0 = segs[size_t(act[0])].source;
        // Every active particle with the same source S (one system, one
        // phase on this ray): a sub-piece's source integral is
        // S (1 - e^{-depth}) in closed form, with no quadrature; depths as
        // below.
        const bool one_source = std::all_of(act.begin() + 1, act.end(), [&](int j) { return segs[size_t(j)].source == S0; });
        auto& cuts = scratch->cuts;
        cuts.clear();
        cuts.push_back(t);
        for (int j : act) {
          const double tc = segs[size_t(j)].chord.tc;
          if (tc > t && tc < t_next) cuts.push_back(tc);
        }
        std::sort(cuts.begin() + 1, cuts.end());
        cuts.push_back(t_next);
        const int nc = int(cuts.size());
        for (int c = 0; c + 1 < nc; ++c) {
          const double a = cuts[c], b = cuts[c + 1];
          if (!(b > a)) continue;
          double depth = 0.0;
          for (int j : act) {
            const RaySegment& s = segs[size_t(j)];
            depth += optical_depth(model, s.tau, s.r, s.chord, a, b);
          }
          if (one_source) {
            L += T * S0 * -std::expm1(-depth);
            T *= std::exp(-depth);
            tau_sum += depth;
            continue;
          }
          const double m = 0.5 * (a + b), h = 0.5 * (b - a);
          vec3 sum(0.0);
          for (int q = 0; q < 8; ++q) {
            const double x = q < 4 ? -kGLx[3 - q] : kGLx[q - 4], w = q < 4 ? kGLw[3 - q] : kGLw[q - 4];
            const double tq = m + h * x;
            double depth_to = 0.0;
            vec3 emit(0.0);
            for (int j : act) {
              const RaySegment& s = segs[size_t(j)];
              depth_to += optical_depth(model, s.tau, s.r, s.chord, a, tq);
              emit += extinction_at(model, s.tau, s.r, s.chord, tq) * s.source;
            }
            sum += w * std::exp(-depth_to) * emit;
          }
          L += T * h * sum;
          T *= std::exp(-depth);
          tau_sum += depth;
        }
      } else if (const RaySegment& s = segs[size_t(act[0])]; t == s.a && t_next == s.b) {
        // One particle over its whole extent: its own depth.
        L += T * s.source * -std::expm1(-s.depth);
        T *= std::exp(-s.depth);
        tau_sum += s.depth;
      } else {
        // One particle alone on part of its chord: only its depth there matters.
        const double depth = optical_depth(model, s.tau, s.r, s.chord, t, t_next);
        if (depth > 0.0) {
          L += T * s.source * -std::expm1(-depth);
          T *= std::exp(-depth);
          tau_sum += depth;
        }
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
  RayIntegral out;
  out.radiance = L;
  out.tau = tau_sum;
  out.transmittance = std::exp(-tau_sum);
  out.alpha = -std::expm1(-tau_sum);
  return out;
}

}  // namespace

RayIntegral integrate_exact(const std::vector<RaySegment>& segs, DensityModel model, IntegrateScratch* scratch) {
  if (segs.empty()) return RayIntegral{};
  if (segs.size() == 1) return integrate_one(segs[0]);
  return model->varies_along_ray ? integrate_varying_pieces(segs, model, scratch)
                                 : integrate_constant_pieces(segs, model, scratch);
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
  for (int i : order) {
    const RaySegment& s = segs[size_t(i)];
    L = L * std::exp(-s.depth) + -std::expm1(-s.depth) * s.source;
    out.tau += s.depth;
  }
  out.radiance = L;
  out.transmittance = std::exp(-out.tau);
  out.alpha = -std::expm1(-out.tau);
  return out;
}

}  // namespace sbv
