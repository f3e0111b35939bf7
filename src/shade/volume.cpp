#include <sbv/shade/volume.h>

#include <sbv/util/error.h>
#include <sbv/util/table.h>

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

// 1 - sqrt(s^2 + d^2) / r written as ((r - d)(r + d) - s^2) / (r (r + h)):
// its error is a few ulps of w^2 = r^2 - d^2, where (r - h)(r + h) would
// lose a few ulps of r^2, (r / w)^2 times more on a near-tangent chord.
double linear_profile(double s, const SphereChord& ch, double r) {
  const double h = std::sqrt(s * s + ch.d * ch.d);
  return ((r - ch.d) * (r + ch.d) - s * s) / (r * (r + h));
}

// 8-point Gauss-Legendre nodes and weights on [-1, 1].
constexpr double kGLx[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267, 0.9602898564975363};
constexpr double kGLw[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};

// Gauss-Kronrod 7-15 (QUADPACK's qk15): Kronrod nodes, their weights, and
// the Gauss weights of the odd-indexed nodes (the last is the centre).
constexpr double kXgk[8] = {0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
                            0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
                            0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
                            0.207784955007898467600689403773245, 0.0};
constexpr double kWgk[8] = {0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
                            0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
                            0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
                            0.204432940075298892414161999234649, 0.209482141084727828012999174891714};
constexpr double kWg[4] = {0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
                           0.381830050505118944950369775488975, 0.417959183673469387755102040816327};

double max_abs(const vec3& v) { return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}); }
double max_abs(double v) { return std::abs(v); }

// The 15-point Kronrod estimate on [lo, hi] and |K15 - G7| (QUADPACK's raw
// error estimate, before its heuristic rescaling) in *err.
template <class F>
auto kronrod15(const F& f, double lo, double hi, double* err) {
  const double m = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
  const auto fc = f(m);
  auto k = kWgk[7] * fc, g = kWg[3] * fc;
  for (int i = 0; i < 7; ++i) {
    const auto f1 = f(m - h * kXgk[i]), f2 = f(m + h * kXgk[i]);
    k += kWgk[i] * (f1 + f2);
    if (i % 2 == 1) g += kWg[i / 2] * (f1 + f2);
  }
  *err = max_abs(h * (k - g));
  return decltype(fc)(h * k);
}

// Adaptive Gauss-Kronrod (scalar or vec3 integrands): a piece is halved
// until each part's |K15 - G7| is below kSourceTolerance of the whole
// piece's estimate times the part's share of the length (so the parts'
// estimates sum under the tolerance), at most 20 halvings deep. For smooth integrands |K15 - G7| bounds the error
// of G7 and K15 is far closer still: the bound stated for the radiance is
// kSourceTolerance relative (tests/test_certified.cpp measures it against
// 50 digits).
constexpr double kSourceTolerance = 1e-13;
template <class F>
auto adaptive_kronrod(const F& f, double a, double b) {
  double err = 0.0;
  const auto whole = kronrod15(f, a, b, &err);
  const double scale = max_abs(whole);
  if (err <= kSourceTolerance * scale || !(scale > 0.0)) return whole;
  struct Part {
    double lo, hi;
    int depth;
  };
  Part stack[64];
  int n = 0;
  stack[n++] = {a, b, 0};
  auto total = decltype(whole)(0.0);
  const double length = b - a;
  while (n > 0) {
    const Part p = stack[--n];
    const auto est = kronrod15(f, p.lo, p.hi, &err);
    const double mid = 0.5 * (p.lo + p.hi);
    if (err <= kSourceTolerance * scale * ((p.hi - p.lo) / length) || p.depth >= 20 || !(mid > p.lo && mid < p.hi) || n + 2 > 64) {
      total += est;
      continue;
    }
    stack[n++] = {mid, p.hi, p.depth + 1};
    stack[n++] = {p.lo, mid, p.depth + 1};
  }
  return total;
}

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
  // digits to cancellation; the profile is integrated directly, by
  // adaptive Gauss-Kronrod, which also resolves its near-kink where a
  // piece starts at the closest point of a chord with d << len.
  if (len < 0.125 * r) return tau * adaptive_kronrod([&](double s) { return linear_profile(s, ch, r); }, s1, s2);
  return tau * (len - (G(s2, ch.d) - G(s1, ch.d)) / r);
}
double linear_extinction(double tau, double r, const SphereChord& ch, double t) {
  return tau * std::max(0.0, linear_profile(t - ch.tc, ch, r));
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
  throw Error({"", "density"}, "expected " + density_model_names() + "; got \"" + name + "\"");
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

// The fixed 8-point Gauss-Legendre rule sbv used before (3.9e-7 relative
// on overlapping linear particles): SourceQuadrature::gauss8, kept as the
// negative control of tests/test_certified.cpp.
template <class F>
vec3 gauss8(const F& f, double a, double b) {
  const double m = 0.5 * (a + b), h = 0.5 * (b - a);
  vec3 sum(0.0);
  for (int q = 0; q < 4; ++q) sum += kGLw[q] * (f(m - h * kGLx[q]) + f(m + h * kGLx[q]));
  return h * sum;
}

// Extinction varying along each chord: the active set kept sorted by (b,
// id); where particles overlap, the source integral T(t) sum_j sigma_j(t)
// S_j is taken by adaptive Gauss-Kronrod on sub-pieces split at every
// active closest point (where sigma_j has its kink); depths stay in closed
// form.
RayIntegral integrate_varying_pieces(const std::vector<RaySegment>& segs, DensityModel model, IntegrateScratch* scratch,
                                     SourceQuadrature quadrature) {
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
          // The source integral from the piece's start a: e^{-depth(a, t)}
          // sum_j sigma_j(t) S_j, by adaptive Gauss-Kronrod (or the old
          // fixed rule, the stress suite's fault).
          auto integrand = [&](double tq) {
            double depth_to = 0.0;
            vec3 emit(0.0);
            for (int j : act) {
              const RaySegment& s = segs[size_t(j)];
              depth_to += optical_depth(model, s.tau, s.r, s.chord, a, tq);
              emit += extinction_at(model, s.tau, s.r, s.chord, tq) * s.source;
            }
            return std::exp(-depth_to) * emit;
          };
          const vec3 sum = quadrature == SourceQuadrature::gauss8 ? gauss8(integrand, a, b) : adaptive_kronrod(integrand, a, b);
          L += T * sum;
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

RayIntegral integrate_exact(const std::vector<RaySegment>& segs, DensityModel model, IntegrateScratch* scratch,
                            SourceQuadrature quadrature) {
  if (segs.empty()) return RayIntegral{};
  if (segs.size() == 1) return integrate_one(segs[0]);
  return model->varies_along_ray ? integrate_varying_pieces(segs, model, scratch, quadrature)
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
