// Exact per-ray optics against closed forms, long double and adaptive
// quadrature.
#include <sbv/shade/cie1931.h>
#include <sbv/shade/shade.h>
#include <sbv/shade/volume.h>
#include <sbv/util/error.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

namespace sbv {
namespace {

constexpr double kTight = 1e-12;  // double path vs closed form, relative

// Adaptive Simpson quadrature of f on [a, b] to absolute tolerance eps.
double adaptive_simpson(const std::function<double(double)>& f, double a, double b, double eps, int depth = 40) {
  std::function<double(double, double, double, double, double, double, int)> rec =
      [&](double a0, double b0, double fa, double fm, double fb, double whole, int d) {
        const double m = 0.5 * (a0 + b0), lm = 0.5 * (a0 + m), rm = 0.5 * (m + b0);
        const double flm = f(lm), frm = f(rm);
        const double left = (m - a0) / 6 * (fa + 4 * flm + fm), right = (b0 - m) / 6 * (fm + 4 * frm + fb);
        if (d <= 0 || std::abs(left + right - whole) <= 15 * eps) return left + right + (left + right - whole) / 15;
        return rec(a0, m, fa, flm, fm, left, d - 1) + rec(m, b0, fm, frm, fb, right, d - 1);
      };
  const double fa = f(a), fb = f(b), fm = f(0.5 * (a + b));
  return rec(a, b, fa, fm, fb, (b - a) / 6 * (fa + 4 * fm + fb), depth);
}

// Closed form in long double of the chord of a sphere at distance L on the
// axis, seen along direction (x, y, -1)/n.
struct LongChord {
  long double d, tc, w;
};
LongChord axis_chord(long double L, long double r, long double x, long double y) {
  const long double n = std::sqrt(x * x + y * y + 1.0L);
  const long double sin_t = std::sqrt(x * x + y * y) / n, cos_t = 1.0L / n;
  LongChord c;
  c.d = L * sin_t;
  c.tc = L * cos_t;
  c.w = std::sqrt(r * r - c.d * c.d);
  return c;
}

TEST(Chord, SingleSphereEveryPixelMatchesClosedForm) {
  // The single-sphere scene: r = 1 at the origin, eye at distance 5, yfov 0.5.
  const double L = 5.0, r = 1.0, th = std::tan(0.25);
  const int n = 64;
  int hits = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double x = (2.0 * (i + 0.5) / n - 1.0) * th, y = (1.0 - 2.0 * (j + 0.5) / n) * th;
      const vec3 v = glm::normalize(vec3(x, y, -1.0));
      const LongChord e = axis_chord(L, r, x, y);
      SphereChord ch;
      const bool hit = (ch = ray_sphere_chord(vec3(0, 0, -L), r, v)).hit;
      ASSERT_EQ(hit, e.d < r) << i << "," << j;
      if (!hit) continue;
      ++hits;
      EXPECT_NEAR(ch.d, double(e.d), kTight * double(e.d) + 1e-15) << i << "," << j;
      EXPECT_NEAR(ch.tc, double(e.tc), kTight * double(e.tc));
      EXPECT_NEAR(2 * ch.w, double(2 * e.w), kTight * double(2 * e.w)) << "delta s at " << i << "," << j;
      EXPECT_NEAR(ch.tc - ch.w, double(e.tc - e.w), kTight * L);
      EXPECT_NEAR(ch.tc + ch.w, double(e.tc + e.w), kTight * L);
    }
  EXPECT_GT(hits, 1000);
}

TEST(Chord, TangentRaysKeepRelativePrecision) {
  // d = r (1 - eps): w = sqrt((r - d)(r + d)) must stay accurate.
  for (double eps : {1e-4, 1e-8, 1e-12}) {
    const double r = 1.0, L = 5.0;
    const long double d = (1.0L - eps) * r;
    // Direction at angle asin(d / L) from the axis.
    const long double s = d / L, c = std::sqrt(1.0L - s * s);
    const vec3 v(double(s), 0.0, double(-c));
    SphereChord ch;
    ASSERT_TRUE((ch = ray_sphere_chord(vec3(0, 0, -L), r, v)).hit) << eps;
    const long double w = std::sqrt(r * r - d * d);
    // The direction itself is rounded to double: d carries ~L * 1e-16 of
    // absolute error, so w's relative error is about L * 1e-16 / (r - d).
    EXPECT_NEAR(ch.w, double(w), double(w) * (1e-12 + 5.0 * L * 2.3e-16 / eps)) << eps;
  }
  SphereChord ch;
  EXPECT_FALSE((ch = ray_sphere_chord(vec3(0, 0, -5), 1.0, glm::normalize(vec3(0.21, 0, -1)))).hit);  // d = 1.02...
}

TEST(Chord, TinySphereFarFromTheOrigin) {
  // r = 0.01 at 1e5 units along the view axis, rays across it.
  const double L = 1e5, r = 0.01;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.99, 0.99);
  for (int k = 0; k < 1000; ++k) {
    const double x = u(rng) * r / L, y = u(rng) * r / L * 0.5;
    const vec3 v = glm::normalize(vec3(x, y, -1.0));
    const LongChord e = axis_chord(L, r, x, y);
    if (!(e.d < r * 0.999)) continue;
    SphereChord ch;
    ASSERT_TRUE((ch = ray_sphere_chord(vec3(0, 0, -L), r, v)).hit);
    // The unit direction is rounded to double (~1e-16 rad, i.e. 1e-11 units
    // at 1e5): that bounds d, and so w, near the rim.
    EXPECT_NEAR(2 * ch.w, double(2 * e.w), 1e-9 * double(2 * e.w)) << k;
  }
}

TEST(Chord, HugeSphereAroundTheCamera) {
  // r = 1e4 with the eye 5 units from its centre: every ray starts inside;
  // entry is behind the eye and exit near 1e4, both to double precision.
  const double r = 1e4;
  const vec3 P(0.0, 0.0, -5.0);
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 1000; ++k) {
    const vec3 v = glm::normalize(vec3(u(rng), u(rng), -1.0));
    SphereChord ch;
    ASSERT_TRUE((ch = ray_sphere_chord(P, r, v)).hit);
    const long double tc = (long double)P.z * v.z;  // P.x = P.y = 0
    const long double d2 = 25.0L - tc * tc;
    const long double exit = tc + std::sqrt((long double)r * r - d2);
    EXPECT_NEAR(ch.tc + ch.w, double(exit), 1e-12 * r) << k;
    EXPECT_LT(ch.tc - ch.w, 0.0);  // the entry is behind the eye
    EXPECT_NEAR(clip_chord(ch, 0.1 / -v.z, inf).length, double(exit) - 0.1 / -v.z, 1e-12 * r);
  }
}

TEST(Chord, ClippedLength) {
  SphereChord ch{10.0, 0.0, 2.0};  // [8, 12]
  EXPECT_DOUBLE_EQ(clip_chord(ch, 0.1, inf).length, 4.0);
  EXPECT_DOUBLE_EQ(clip_chord(ch, 9.0, inf).length, 3.0);  // near plane inside
  EXPECT_DOUBLE_EQ(clip_chord(ch, 9.0, inf).a, 9.0);
  EXPECT_DOUBLE_EQ(clip_chord(ch, 0.1, 11.5).length, 3.5);  // surface inside
  EXPECT_DOUBLE_EQ(clip_chord(ch, 0.1, 11.5).b, 11.5);
  EXPECT_DOUBLE_EQ(clip_chord(ch, 0.1, 7.0).length, 0.0);   // surface in front of the sphere
  EXPECT_DOUBLE_EQ(clip_chord(ch, 13.0, inf).length, 0.0);  // sphere in front of the near plane
}

TEST(OpticalDepth, ModelsAgainstClosedFormsAndQuadrature) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    const double r = 0.1 + 3.0 * u(rng), tau = 0.2 + 2.0 * u(rng);
    const double d = r * u(rng) * (k % 10 == 0 ? 1e-6 : 1.0);
    SphereChord ch{7.0, d, std::sqrt((r - d) * (r + d))};
    // Random clip inside the chord (sometimes the full chord).
    double a = ch.tc - ch.w, b = ch.tc + ch.w;
    if (k % 3) {
      const double p = u(rng), q = u(rng);
      a = ch.tc - ch.w + 2 * ch.w * std::min(p, q);
      b = ch.tc - ch.w + 2 * ch.w * std::max(p, q);
    }
    if (!(b > a)) continue;
    EXPECT_NEAR(optical_depth(density_model("constant"), tau, r, ch, a, b), tau * (b - a), 1e-14 * tau * r);
    EXPECT_NEAR(optical_depth(density_model("article"), tau, r, ch, a, b), tau * (1 - d / r) * (b - a), 1e-14 * tau * r);
    const double lin = optical_depth(density_model("linear"), tau, r, ch, a, b);
    const double quad = adaptive_simpson(
        [&](double t) {
          const double s = t - ch.tc;
          return tau * std::max(0.0, 1.0 - std::sqrt(s * s + d * d) / r);
        },
        a, b, 1e-15 * tau * r);
    EXPECT_NEAR(lin, quad, 1e-9 * std::max(quad, 1e-300) + 1e-14 * tau * r) << "r " << r << " d " << d << " [" << a << ", " << b << "]";
  }
}

TEST(OpticalDepth, LinearFullChordClosedFormAndArticleRatio) {
  for (double f : {1e-9, 0.01, 0.2, 0.5, 0.8, 0.99, 0.999999}) {
    const double r = 2.0, tau = 1.3, d = f * r;
    const double w = std::sqrt((r - d) * (r + d));
    SphereChord ch{5.0, d, w};
    const double lin = optical_depth(density_model("linear"), tau, r, ch, 5.0 - w, 5.0 + w);
    // docs/design.md, "Optical depth along a chord": tau (w - (d^2 / r) ln((r + w) / d)), in long double (it
    // cancels near tangency).
    const long double dl = (long double)d, rl = r, wl = std::sqrt((rl - dl) * (rl + dl));
    const double closed = double(tau * (wl - dl * dl / rl * std::log((rl + wl) / dl)));
    EXPECT_NEAR(lin, closed, 1e-10 * closed) << f;
    // The article's form is 1.5-2x larger.
    const double art = optical_depth(density_model("article"), tau, r, ch, 5.0 - w, 5.0 + w);
    EXPECT_GE(art / lin, 1.5 - 1e-6) << f;
    EXPECT_LE(art / lin, 2.0 + 1e-6) << f;
  }
}

RaySegment segment(double a, double b, double sigma, vec3 source, double key) {
  RaySegment s;
  s.a = a;
  s.b = b;
  s.tau = sigma;
  s.r = 1e9;  // constant model ignores the geometry
  s.chord = SphereChord{0.5 * (a + b), 0.0, 0.5 * (b - a)};
  s.depth = sigma * (b - a);
  s.source = source;
  s.sort_key = key;
  return s;
}

TEST(Integrate, DisjointEqualsSortedBlend) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  IntegrateScratch scratch;
  for (int k = 0; k < 500; ++k) {
    std::vector<RaySegment> segs;
    double t = 0.5;
    const int n = 1 + int(u(rng) * 6);
    for (int i = 0; i < n; ++i) {
      const double a = t + u(rng), b = a + 0.1 + u(rng);
      segs.push_back(segment(a, b, 3.0 * u(rng), vec3(u(rng), u(rng), u(rng)), 0.5 * (a + b)));
      segs.back().id = i;
      t = b;
    }
    std::shuffle(segs.begin(), segs.end(), rng);
    const RayIntegral e = integrate_exact(segs, density_model("constant"), &scratch);
    const RayIntegral s = blend_sorted(segs, &scratch);
    EXPECT_NEAR(glm::length(e.radiance - s.radiance), 0.0, 1e-12);
    EXPECT_NEAR(e.transmittance, s.transmittance, 1e-12);
    EXPECT_NEAR(e.tau, s.tau, 1e-12);
  }
}

TEST(Integrate, TwoOverlappingParticlesByHand) {
  // A on [1, 3] sigma 1 source a; B on [2, 4] sigma 2 source b.
  const vec3 a(1, 0, 0), b(0, 1, 0);
  std::vector<RaySegment> segs = {segment(2, 4, 2.0, b, 3.0), segment(1, 3, 1.0, a, 2.0)};
  segs[1].id = 1;
  IntegrateScratch scratch;
  const RayIntegral e = integrate_exact(segs, density_model("constant"), &scratch);
  // [1,2]: A alone; [2,3]: sigma 3, mean source (a + 2b)/3; [3,4]: B alone.
  double T = 1.0;
  vec3 L = a * (1 - std::exp(-1.0));
  T *= std::exp(-1.0);
  L += T * (a + 2.0 * b) / 3.0 * (1 - std::exp(-3.0));
  T *= std::exp(-3.0);
  L += T * b * (1 - std::exp(-2.0));
  T *= std::exp(-2.0);
  EXPECT_NEAR(glm::length(e.radiance - L), 0.0, 1e-14);
  EXPECT_NEAR(e.transmittance, T, 1e-15);
  EXPECT_NEAR(e.tau, 6.0, 1e-14);
  // The sorted blend differs (B is wholly "behind" A): compositing error.
  const RayIntegral s = blend_sorted(segs, &scratch);
  EXPECT_GT(glm::length(s.radiance - e.radiance), 1e-3);
  EXPECT_NEAR(s.transmittance, T, 1e-15);  // transmittance is order independent
}

TEST(Integrate, OrderIndependentBitForBit) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  IntegrateScratch scratch;
  for (int k = 0; k < 200; ++k) {
    std::vector<RaySegment> segs;
    for (int i = 0; i < 8; ++i) {  // heavily overlapping
      const double a = 1 + 3 * u(rng), b = a + 0.2 + 2 * u(rng);
      segs.push_back(segment(a, b, 2 * u(rng), vec3(u(rng), u(rng), u(rng)), a));
      segs.back().id = i;
    }
    const RayIntegral first = integrate_exact(segs, density_model("constant"), &scratch);
    std::shuffle(segs.begin(), segs.end(), rng);
    const RayIntegral second = integrate_exact(segs, density_model("constant"), &scratch);
    EXPECT_EQ(first.radiance, second.radiance);
    EXPECT_EQ(first.transmittance, second.transmittance);
  }
}

// The sweep's events are sorted by insertion while they arrive nearly in
// order and by std::sort past 8 moves per event: far from sorted (reversed,
// shuffled) and with equal distances (ties by id), every order of the same
// segments gives the bits of the sorted one, for a sweep of each kind.
TEST(Integrate, OrderIndependentFarFromSortedAndWithTies) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  IntegrateScratch scratch;
  std::vector<RaySegment> segs;
  for (int i = 0; i < 300; ++i) {
    const double a = 1 + std::floor(40 * u(rng)) / 8, b = a + 0.25 + std::floor(16 * u(rng)) / 8;  // many equal ends
    segs.push_back(segment(a, b, 0.5 * u(rng), vec3(u(rng), u(rng), u(rng)), a));
    segs.back().id = i;
  }
  for (const char* model : {"constant", "linear"}) {
    std::vector<RaySegment> order = segs;
    std::sort(order.begin(), order.end(), [](const RaySegment& x, const RaySegment& y) { return x.a != y.a ? x.a < y.a : x.id < y.id; });
    const RayIntegral sorted = integrate_exact(order, density_model(model), &scratch);
    std::reverse(order.begin(), order.end());
    const RayIntegral reversed = integrate_exact(order, density_model(model), &scratch);
    std::shuffle(order.begin(), order.end(), rng);
    const RayIntegral shuffled = integrate_exact(order, density_model(model), &scratch);
    EXPECT_GT(sorted.tau, 1.0) << model;
    for (const RayIntegral& r : {reversed, shuffled}) {
      EXPECT_EQ(r.radiance, sorted.radiance) << model;
      EXPECT_EQ(r.transmittance, sorted.transmittance) << model;
      EXPECT_EQ(r.tau, sorted.tau) << model;
    }
  }
}

// Piece by piece from scratch: every end point a cut, each piece's sigma
// and sigma-weighted source summed over the segments that cover it (no
// sweep, no running sums). `running` instead keeps plain running sums over
// the same pieces, the shortcut a compensated sum must beat.
RayIntegral pieces_from_scratch(const std::vector<RaySegment>& segs, bool running) {
  std::vector<double> cuts;
  for (const RaySegment& s : segs) cuts.insert(cuts.end(), {s.a, s.b});
  std::sort(cuts.begin(), cuts.end());
  double T = 1.0, sig_run = 0.0;
  vec3 L(0.0), ws_run(0.0);
  for (size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double a = cuts[k], b = cuts[k + 1];
    double sig = 0.0;
    vec3 ws(0.0);
    for (const RaySegment& s : segs) {
      if (running) {  // add on entry, take away on exit
        if (s.a == a) sig_run += s.tau, ws_run += s.tau * s.source;
        if (s.b == a) sig_run -= s.tau, ws_run -= s.tau * s.source;
      } else if (s.a <= a && s.b >= b) {
        sig += s.tau;
        ws += s.tau * s.source;
      }
    }
    if (running) sig = sig_run, ws = ws_run;
    if (!(b > a) || !(sig > 0.0)) continue;
    L += T * (ws / sig) * -std::expm1(-sig * (b - a));
    T *= std::exp(-sig * (b - a));
  }
  RayIntegral out;
  out.radiance = L;
  out.transmittance = T;
  return out;
}

TEST(Integrate, RunningSumsKeepThinParticlesBesideDenseOnes) {
  // Dense, thin particles (sigma up to 1e8 over lengths of 1e-8: depth
  // about 1) ahead of and among faint ones (sigma down to 1e-3): once a
  // dense one has left, a plain running sum keeps an error of eps x 1e8 in
  // the faint ones' sigma. The sweep must agree with pieces summed from
  // scratch to 1e-12, and the plain running sum must not (the case is
  // hostile enough to tell them apart).
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  IntegrateScratch scratch;
  double worst_sweep = 0.0, worst_plain = 0.0;
  for (int k = 0; k < 300; ++k) {
    std::vector<RaySegment> segs;
    const int n = 4 + int(u(rng) * 12);
    for (int i = 0; i < n; ++i) {
      const bool dense = u(rng) < 0.3;
      const double a = 1 + 2 * u(rng);
      const double len = dense ? 1e-8 * (0.5 + u(rng)) : 0.5 + 2 * u(rng);
      const double sigma = dense ? 1e8 * (0.5 + u(rng)) : 1e-3 * (1 + u(rng));
      segs.push_back(segment(a, a + len, sigma, vec3(u(rng), u(rng), u(rng)), a));
      segs.back().id = i;
    }
    const RayIntegral e = integrate_exact(segs, density_model("constant"), &scratch);
    const RayIntegral ref = pieces_from_scratch(segs, false);
    const RayIntegral plain = pieces_from_scratch(segs, true);
    const double scale = std::max(1e-300, glm::length(ref.radiance));
    worst_sweep = std::max(worst_sweep, glm::length(e.radiance - ref.radiance) / scale);
    worst_plain = std::max(worst_plain, glm::length(plain.radiance - ref.radiance) / scale);
    EXPECT_NEAR(e.transmittance / ref.transmittance, 1.0, 1e-12);
  }
  EXPECT_LT(worst_sweep, 1e-12) << "compensated running sums";
  EXPECT_GT(worst_plain, 1e-9) << "negative control: plain running sums should lose digits here";
}

// A whole-chord segment of a linear-falloff particle along the ray.
RaySegment linear_segment(double tc, double d, double r, double tau, vec3 src, int id) {
  RaySegment s;
  s.chord = SphereChord{tc, d, std::sqrt((r - d) * (r + d))};
  s.a = tc - s.chord.w;
  s.b = tc + s.chord.w;
  s.tau = tau;
  s.r = r;
  s.source = src;
  s.id = id;
  s.depth = optical_depth(density_model("linear"), tau, r, s.chord, s.a, s.b);
  return s;
}

// Reference for overlapping particles: the transfer equation
// dL/dt = -sigma(t) (L - S(t)) marched front to back in n midpoint steps.
RayIntegral march(const std::vector<RaySegment>& segs, DensityModel model, double t0, double t1, int n) {
  const double dt = (t1 - t0) / n;
  double T = 1.0;
  vec3 L(0.0);
  for (int i = 0; i < n; ++i) {
    const double t = t0 + (i + 0.5) * dt;
    double sigma = 0;
    vec3 ws(0.0);
    for (const auto& s : segs) {
      if (t < s.a || t > s.b) continue;
      const double x = extinction_at(model, s.tau, s.r, s.chord, t);
      sigma += x;
      ws += x * s.source;
    }
    if (sigma <= 0) continue;
    const double Ti = std::exp(-sigma * dt);
    L += T * ws / sigma * (1 - Ti);
    T *= Ti;
  }
  RayIntegral out;
  out.radiance = L;
  out.transmittance = T;
  return out;
}

TEST(Integrate, LinearOverlapConvergesToTheTransferEquation) {
  const std::vector<RaySegment> segs = {linear_segment(5.0, 0.3, 1.0, 1.5, vec3(1, 0, 0), 0),
                                        linear_segment(5.8, 0.1, 0.8, 2.5, vec3(0, 1, 0), 1)};
  IntegrateScratch scratch;
  const RayIntegral e = integrate_exact(segs, density_model("linear"), &scratch);
  const RayIntegral m = march(segs, density_model("linear"), 3.5, 7.0, 2000000);
  EXPECT_NEAR(e.transmittance, m.transmittance, 1e-9);
  // The march itself is good to about 1e-7; 16 uniform sub-pieces with
  // depth-weighted mixing were off by 4e-4.
  EXPECT_NEAR(glm::length(e.radiance - m.radiance), 0.0, 1e-6) << "quadrature of overlapping linear particles";
}

// Overlapping linear particles that share one source (one system on one
// ray) take the closed form S (1 - e^{-depth}); the same particles with one
// source one ulp off take the quadrature. Both agree with each other and
// with the transfer equation.
TEST(Integrate, LinearOverlapWithOneSourceIsTheQuadrature) {
  const vec3 S(0.3, 0.5, 0.7);
  std::vector<RaySegment> segs;
  for (int k = 0; k < 12; ++k) segs.push_back(linear_segment(5.0 + 0.15 * k, 0.07 * (k % 5), 0.8 + 0.05 * k, 0.4 + 0.1 * k, S, k));
  IntegrateScratch scratch;
  const RayIntegral closed = integrate_exact(segs, density_model("linear"), &scratch);
  segs[3].source.y = std::nextafter(S.y, 1.0);
  const RayIntegral quad = integrate_exact(segs, density_model("linear"), &scratch);
  const RayIntegral m = march(segs, density_model("linear"), 3.5, 8.5, 1000000);
  EXPECT_GT(closed.tau, 2.0);
  EXPECT_NEAR(closed.transmittance, quad.transmittance, 1e-13);
  EXPECT_NEAR(closed.tau, quad.tau, 1e-12);
  EXPECT_NEAR(glm::length(closed.radiance - quad.radiance), 0.0, 1e-12);
  EXPECT_NEAR(glm::length(closed.radiance - m.radiance), 0.0, 1e-6);
  EXPECT_NEAR(closed.transmittance, m.transmittance, 1e-9);
}

TEST(Integrate, ManyOverlappingParticlesHaveNoCapOnCuts) {
  // 100 particles whose chords all overlap [9.9, 10.1], each with its kink
  // (closest point) inside it: every one must split the quadrature.
  std::vector<RaySegment> segs;
  for (int k = 0; k < 100; ++k)
    segs.push_back(linear_segment(9.9 + 0.002 * k, 0.05 * (k % 7), 1.0, 0.02, vec3(k % 3 == 0, k % 3 == 1, k % 3 == 2), k));
  IntegrateScratch scratch;
  const RayIntegral e = integrate_exact(segs, density_model("linear"), &scratch);
  const RayIntegral m = march(segs, density_model("linear"), 8.5, 11.5, 1000000);
  EXPECT_NEAR(e.transmittance, m.transmittance, 1e-9);
  EXPECT_NEAR(glm::length(e.radiance - m.radiance), 0.0, 1e-6);
}

TEST(Density, TheTableSaysWhichModelsVaryAlongTheRay) {
  // A chord with d = 0.4 of r = 1: extinction sampled along it is constant
  // exactly for the rows that say so, and integrates to the row's depth.
  const SphereChord ch{5.0, 0.4, std::sqrt(1.0 - 0.16)};
  for (const DensityModelInfo& m : density_models()) {
    double lo = inf, hi = -inf;
    for (int i = 0; i <= 20; ++i) {
      const double x = m.extinction(2.0, 1.0, ch, ch.tc - ch.w + 2 * ch.w * i / 20.0);
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    EXPECT_EQ(hi > lo, m.varies_along_ray) << m.name;
    const double q = adaptive_simpson([&](double t) { return m.extinction(2.0, 1.0, ch, t); }, ch.tc - ch.w, ch.tc + ch.w, 1e-13);
    EXPECT_NEAR(m.depth(2.0, 1.0, ch, ch.tc - ch.w, ch.tc + ch.w), q, 1e-10) << m.name;
    EXPECT_EQ(find_density_model(m.name), &m);
  }
  EXPECT_EQ(find_density_model("gaussian"), nullptr);
  EXPECT_THROW(density_model("gaussian"), Error);
}

TEST(Phase, NormalisedForwardPeakAndMeanCosine) {
  for (double g : {-0.6, 0.0, 0.3, 0.8}) {
    // Integral over the sphere: 2 pi int p(c) dc = 1; mean cosine.
    const double norm = 2 * pi * adaptive_simpson([&](double c) { return phase_cornette_shanks(c, g); }, -1, 1, 1e-13);
    const double mean = 2 * pi * adaptive_simpson([&](double c) { return c * phase_cornette_shanks(c, g); }, -1, 1, 1e-13);
    EXPECT_NEAR(norm, 1.0, 1e-9) << g;
    EXPECT_NEAR(mean, 3 * g * (4 + g * g) / (5 * (2 + g * g)), 1e-9) << g;
    if (g > 0) {
      EXPECT_GT(phase_cornette_shanks(1.0, g), phase_cornette_shanks(-1.0, g));
    }
  }
  // g = 0 is Rayleigh-like: 3/(16 pi) (1 + c^2).
  EXPECT_NEAR(phase_cornette_shanks(0.5, 0.0), 3.0 / (16 * pi) * 1.25, 1e-15);
}

TEST(Phase, SourceTermPeaksWhenLookingIntoTheLight) {
  Lighting L;
  L.light_dir = vec3(0, 0, 1);  // light travels towards +Z
  L.ambient = vec3(0.0);
  // Looking along -Z (towards the light): scattered direction +Z = forward.
  const vec3 towards = particle_source(L, 1.0, 0.5, vec3(0.0), vec3(0, 0, -1));
  const vec3 away = particle_source(L, 1.0, 0.5, vec3(0.0), vec3(0, 0, 1));
  EXPECT_GT(towards.x, 3 * away.x);
  EXPECT_NEAR(towards.x, phase_cornette_shanks(1.0, 0.5), 1e-15);
  // Fire emits (1 - a) Le; smoke and dust do not.
  const vec3 le = particle_emission(L, ParticleKind::fire, 1500.0);
  EXPECT_EQ(le, blackbody_rgb(1500.0));
  EXPECT_EQ(particle_emission(L, ParticleKind::smoke, 1500.0), vec3(0.0));
  const vec3 fire = particle_source(L, 0.0, 0.0, le, vec3(0, 0, -1));
  EXPECT_EQ(fire, le);
}

TEST(Blackbody, PlanckAndColour) {
  // Wien's displacement law: the peak of B(lambda, T) is at b / T.
  const double T = 3000.0, b = 2.897771955e-3;
  double best = 0, arg = 0;
  for (double l = 500e-9; l < 2000e-9; l += 0.1e-9)
    if (planck(l, T) > best) { best = planck(l, T); arg = l; }
  EXPECT_NEAR(arg, b / T, 0.2e-9);
  // Cold: no overflow or NaN, tends to 0.
  EXPECT_EQ(planck(500e-9, 10.0), 0.0);
  EXPECT_FALSE(std::isnan(planck(500e-9, 1.0)));
  // Fire is red-orange; hotter is whiter and brighter.
  const vec3 c1 = blackbody_rgb(1500.0), c2 = blackbody_rgb(6500.0);
  EXPECT_GT(c1.x, c1.y);
  EXPECT_GT(c1.y, c1.z);
  EXPECT_NEAR(c2.y / c2.x, 1.0, 0.15);  // 6500 K is near the D65 white
  EXPECT_GT(c2.y, c1.y);
  EXPECT_NEAR(blackbody_xyz(1800.0).y, 1.0, 1e-12);  // normalised
}

// Chromaticity x, y of a black body.
vec2 chromaticity(const vec3& xyz) { return vec2(xyz.x, xyz.y) / (xyz.x + xyz.y + xyz.z); }

// The black body's chromaticity is Planck against the CIE 1931 table: the
// test sums the table itself in long double at 1000, 1800, 3000 and 6500 K
// and must agree to 1e-4 (the old analytic fit was off by 0.015 at 1000 K);
// CIE standard illuminant A (a 2856 K Planckian radiator) lands on its
// published chromaticity (0.44757, 0.40745); out-of-gamut blue is clamped.
TEST(Shade, BlackBodyChromaticityFromTheCie1931Table) {
  for (double T : {1000.0, 1800.0, 2856.0, 3000.0, 6500.0}) {
    long double X = 0, Y = 0, Z = 0;
    for (int i = 0; i < kCie1931Count; ++i) {
      const long double l = (360 + 5 * i) * 1e-9L;
      const long double b = 1.0L / (l * l * l * l * l * std::expm1(1.438776877e-2L / (l * T)));
      X += b * kCie1931[i][0];
      Y += b * kCie1931[i][1];
      Z += b * kCie1931[i][2];
    }
    const vec2 want(double(X / (X + Y + Z)), double(Y / (X + Y + Z)));
    const vec2 got = chromaticity(blackbody_xyz(T));
    EXPECT_NEAR(got.x, want.x, 1e-4) << T;
    EXPECT_NEAR(got.y, want.y, 1e-4) << T;
    RecordProperty("x_" + std::to_string(int(T)), std::to_string(got.x));
    RecordProperty("y_" + std::to_string(int(T)), std::to_string(got.y));
  }
  const vec2 a = chromaticity(blackbody_xyz(2856.0));
  EXPECT_NEAR(a.x, 0.44757, 1e-4);
  EXPECT_NEAR(a.y, 0.40745, 1e-4);
  const vec3 cold = blackbody_rgb(1000.0);
  EXPECT_EQ(cold.z, 0.0);  // negative in linear sRGB, clamped
  EXPECT_GT(cold.x, cold.y);
}

}  // namespace
}  // namespace sbv

// The shader's exp against double over the whole float range it serves:
// under 1.2e-7 relative (one float ulp), exact at 0 (a fragment of zero
// depth has alpha exactly 0), saturating at the ends, NaN kept.
TEST(ShaderExp, WithinAnUlpOfDoubleEverywhere) {
  double worst = 0.0;
  for (int i = 0; i <= 2000000; ++i) {
    const float x = -87.3f + 175.3f * float(i) / 2000000.0f;
    const double e = std::exp(double(x));
    worst = std::max(worst, std::abs(double(sbv::shader_exp(x)) - e) / e);
  }
  EXPECT_LT(worst, 1.2e-7);
  EXPECT_GT(worst, 0.0);  // it is an approximation: this loop measures it
  EXPECT_EQ(sbv::shader_exp(0.0f), 1.0f);
  EXPECT_NEAR(sbv::shader_exp(-std::numeric_limits<float>::infinity()) / std::numeric_limits<float>::min(), 1.0, 1e-5);
  EXPECT_NEAR(sbv::shader_exp(std::numeric_limits<float>::infinity()) / std::exp(88.0), 1.0, 1e-6);
  EXPECT_TRUE(std::isnan(sbv::shader_exp(std::nanf(""))));
  // Monotone where an opacity reads it: exp(-depth), depth in [0, 20].
  float last = 2.0f;
  for (int i = 0; i <= 200000; ++i) {
    const float v = sbv::shader_exp(-20.0f * float(i) / 200000.0f);
    ASSERT_LE(v, last);
    last = v;
  }
}

TEST(ShaderExp2, WithinAnUlpOfDoubleEverywhere) {
  double worst = 0.0;
  for (int i = 0; i <= 2000000; ++i) {
    const float x = -126.0f + 253.4f * float(i) / 2000000.0f;
    const double e = std::exp2(double(x));
    worst = std::max(worst, std::abs(double(sbv::shader_exp2(x)) - e) / e);
  }
  EXPECT_LT(worst, 1.2e-7);
  EXPECT_GT(worst, 0.0);
  for (int n = -126; n <= 127; ++n) ASSERT_EQ(sbv::shader_exp2(float(n)), std::ldexp(1.0f, n)) << n;
  EXPECT_EQ(sbv::shader_exp2(-std::numeric_limits<float>::infinity()), std::numeric_limits<float>::min());
  EXPECT_TRUE(std::isnan(sbv::shader_exp2(std::nanf(""))));
}

TEST(ShaderLog1p, WithinThreeUlpsOfDoubleEverywhere) {
  // Where depth_of reads it, x in [-0.999999, 0], and beyond: up to 1e6,
  // and tiny |x| (where u = 1 + x rounds to 1 and x is the answer).
  double worst = 0.0;
  auto check = [&](float x) {
    const double e = std::log1p(double(x));
    const double got = double(sbv::shader_log1p(x));
    if (e != 0.0) worst = std::max(worst, std::abs(got - e) / std::abs(e));
    else EXPECT_EQ(got, 0.0);
  };
  for (int i = 0; i <= 2000000; ++i) check(-0.999999f + 0.999999f * float(i) / 2000000.0f);
  for (int i = 0; i <= 200000; ++i) check(std::pow(10.0f, -30.0f + 36.0f * float(i) / 200000.0f));
  for (int i = 0; i <= 200000; ++i) check(-std::pow(10.0f, -30.0f + 29.9f * float(i) / 200000.0f));
  EXPECT_LT(worst, 3e-7);
  EXPECT_GT(worst, 0.0);
  EXPECT_EQ(sbv::shader_log1p(0.0f), 0.0f);
  EXPECT_EQ(sbv::shader_log1p(1e-30f), 1e-30f);
  EXPECT_EQ(sbv::shader_log1p(std::numeric_limits<float>::infinity()), std::numeric_limits<float>::infinity());
  EXPECT_TRUE(std::isnan(sbv::shader_log1p(std::nanf(""))));
  // Monotone where depth_of reads it.
  float last = -std::numeric_limits<float>::infinity();
  for (int i = 0; i <= 200000; ++i) {
    const float v = sbv::shader_log1p(-0.999999f + 0.999999f * float(i) / 200000.0f);
    ASSERT_GE(v, last) << i;
    last = v;
  }
}
