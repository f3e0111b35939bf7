#include <sbv/metrics/flip.h>

#include <sbv/util/parallel.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include <immintrin.h>

namespace sbv {

namespace {

constexpr double kQc = 0.7, kQf = 0.5, kPc = 0.4, kPt = 0.95;
const vec3 kD65(0.950428545, 1.0, 1.088900371);  // XYZ of linear RGB (1, 1, 1)

vec3 linrgb_to_xyz(const vec3& c) {
  return vec3(10135552.0 / 24577794 * c.x + 8788810.0 / 24577794 * c.y + 4435075.0 / 24577794 * c.z,
              2613072.0 / 12288897 * c.x + 8788810.0 / 12288897 * c.y + 887015.0 / 12288897 * c.z,
              1425312.0 / 73733382 * c.x + 8788810.0 / 73733382 * c.y + 70074185.0 / 73733382 * c.z);
}

vec3 xyz_to_linrgb(const vec3& c) {
  return vec3(3.241003275 * c.x - 1.537398934 * c.y - 0.498615861 * c.z,
              -0.969224334 * c.x + 1.875930071 * c.y + 0.041554224 * c.z,
              0.055639423 * c.x - 0.204011202 * c.y + 1.057148933 * c.z);
}

// One channel of an image, as floats (NVIDIA's implementations filter in
// float; the per-pixel colour transforms are computed in double).
using Channel = Plane<float>;

// Separable convolution with replicate padding. Each output is the sum
// over taps in tap order, s = 0 then s += w_i v_i (i = -r..r), then
// weighted into the output term by term; the loops run over x innermost
// (a padded row, whole rows of the first pass) so that they vectorise,
// with every sum in that order. The two passes are functions of their own
// so that kernels with the same horizontal taps share the first.

// acc[x] += w src[x] for x < n: the inner loop of both passes, in AVX2 where
// the CPU has it (8 floats a step instead of SSE2's 4). Without FMA (not
// part of the avx2 target), each lane does the same product and sum, so
// the bits are the same on any CPU.
__attribute__((target_clones("avx2", "default"))) void add_scaled(float* __restrict acc, const float* __restrict src, float w,
                                                                   int n) {
  for (int x = 0; x < n; ++x) acc[x] += w * src[x];
}

// The horizontal pass: taps along x.
Channel convolve_rows(const Channel& in, const std::vector<double>& taps_d, int r) {
  const int W = in.width, H = in.height;
  const std::vector<float> taps(taps_d.begin(), taps_d.end());
  Channel tmp(W, H, 0.0f);
  parallel_rows(H, 16, [&](int y0, int y1) {
    std::vector<float> pad(size_t(W + 2 * r));
    for (int y = y0; y < y1; ++y) {
      const float* row = in.row(y);
      for (int i = 0; i < W + 2 * r; ++i) pad[size_t(i)] = row[std::clamp(i - r, 0, W - 1)];
      float* acc = tmp.row(y);
      for (int i = 0; i <= 2 * r; ++i) add_scaled(acc, pad.data() + i, taps[size_t(i)], W);
    }
  });
  return tmp;
}

// The vertical pass over the horizontal one's output, weighted into out.
void convolve_columns(const Channel& tmp, const std::vector<double>& taps_d, int r, double weight_d, Channel& out) {
  const int W = tmp.width, H = tmp.height;
  const std::vector<float> taps(taps_d.begin(), taps_d.end());
  const float weight = float(weight_d);
  parallel_rows(H, 16, [&](int y0, int y1) {
    std::vector<float> acc(static_cast<size_t>(W));
    for (int y = y0; y < y1; ++y) {
      std::fill(acc.begin(), acc.end(), 0.0f);
      for (int j = 0; j <= 2 * r; ++j) add_scaled(acc.data(), tmp.row(std::clamp(y + j - r, 0, H - 1)), taps[size_t(j)], W);
      add_scaled(out.row(y), acc.data(), weight, W);
    }
  });
}

Channel convolve(const Channel& in, const SeparableKernel& k) {
  Channel out(in.width, in.height, 0.0f);
  for (const SeparableKernel::Term& t : k.terms) convolve_columns(convolve_rows(in, t.x, k.radius), t.y, k.radius, t.weight, out);
  return out;
}

// The error remap of the colour pipeline: [0, pc cmax) to [0, pt), the
// rest to [pt, 1].
double redistribute(double e, double cmax) {
  const double pccmax = kPc * cmax;
  return e < pccmax ? (kPt / pccmax) * e : kPt + ((e - pccmax) / (cmax - pccmax)) * (1.0 - kPt);
}

double cmax() {
  static const double c =
      std::pow(hyab(hunt_adjust(linrgb_to_lab(vec3(0, 1, 0))), hunt_adjust(linrgb_to_lab(vec3(0, 0, 1)))), kQc);
  return c;
}

// The ACES fit (Narkowicz) with the 0.6 pre-exposure folded in.
constexpr double kAces[6] = {0.6 * 0.6 * 2.51, 0.6 * 0.03, 0.0, 0.6 * 0.6 * 2.43, 0.6 * 0.59, 0.14};

double aces(double x) {
  const double n = kAces[0] * x * x + kAces[1] * x + kAces[2], d = kAces[3] * x * x + kAces[4] * x + kAces[5];
  if (std::isinf(d)) return 1.0;
  return std::clamp(n / d, 0.0, 1.0);
}

// The x at which the tone curve reaches t.
double aces_inverse(double t) {
  const double c0 = (kAces[1] - kAces[4] * t) / (kAces[0] - kAces[3] * t), c1 = (kAces[2] - kAces[5] * t) / (kAces[0] - kAces[3] * t);
  return -0.5 * c0 + std::sqrt(0.25 * c0 * c0 - c1);
}

}  // namespace

double pixels_per_degree(const FlipViewing& v) {
  if (v.ppd_override > 0) return v.ppd_override;
  return v.distance_m * (v.resolution_x / v.width_m) * (pi / 180.0);
}

namespace {

// X / Xn, Y / Yn and Z / Zn of linear sRGB (the D65 white).
vec3 xyz_over_white(const vec3& rgb) { return linrgb_to_xyz(rgb) / kD65; }

// The linear map of YCxCz from those, and of L*a*b* from their f().
vec3 lab_of_f(double fx, double fy, double fz) { return vec3(116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)); }

}  // namespace

vec3 linrgb_to_ycxcz(const vec3& rgb) {
  const vec3 n = xyz_over_white(rgb);
  return lab_of_f(n.x, n.y, n.z);
}

vec3 ycxcz_to_linrgb(const vec3& c) {
  const double y = (c.x + 16.0) / 116.0;
  return xyz_to_linrgb(vec3(y + c.y / 500.0, y, y - c.z / 200.0) * kD65);
}

namespace {

// glibc's cbrt: the degree-6 estimate on the mantissa xm in [0.5, 1),
// u = c0 + (c1 + (c2 + (c3 + (c4 + (c5 - c6 xm) xm) xm) xm) xm) xm, and the
// cube roots of 2^(xe mod 3) (lab_cbrt and lab_f_avx2 share them).
constexpr double kCbrtPoly[7] = {0.354895765043919860, 1.50819193781584896,  -2.11499494167371287, 2.44693122563534430,
                                 -1.83469277483613086, 0.784932344976639262, 0.145263899385486377};
constexpr double kCbrtFactor[5] = {1.0 / 1.5874010519681994748, 1.0 / 1.2599210498948731648, 1.0, 1.2599210498948731648,
                                   1.5874010519681994748};

}  // namespace

double lab_cbrt(double x) {
  uint64_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  const int biased = int((bits >> 52) & 0x7ff);
  if (biased == 0 || biased == 0x7ff) return std::cbrt(x);
  // frexp: x = xm 2^xe with xm in [0.5, 1).
  const int xe = biased - 1022;
  const uint64_t mbits = (bits & 0x000fffffffffffffull) | (uint64_t(1022) << 52);
  double xm;
  std::memcpy(&xm, &mbits, sizeof xm);
  const double* const c = kCbrtPoly;
  const double u = (c[0] + ((c[1] + ((c[2] + ((c[3] + ((c[4] + (c[5] - c[6] * xm) * xm) * xm)) * xm)) * xm)) * xm));
  const double t2 = u * u * u;
  const double ym = u * (t2 + 2.0 * xm) / (2.0 * t2 + xm) * kCbrtFactor[2 + xe % 3];
  // ldexp by xe / 3 (|xe / 3| <= 341): a product with an exact power of two,
  // the result normal.
  const uint64_t pbits = uint64_t(1023 + xe / 3) << 52;
  double p;
  std::memcpy(&p, &pbits, sizeof p);
  return (x > 0.0 ? ym : -ym) * p;
}

namespace {

constexpr double kLabD = 6.0 / 29.0;
constexpr double kLabD3 = kLabD * kLabD * kLabD, kLabSlope = 3.0 * kLabD * kLabD, kLabOffset = 4.0 / 29.0;

// lab_f on four lanes: lab_cbrt's operations on each (its frexp and ldexp
// as bit operations, the exponent's third and remainder in doubles, exact
// for these small integers), the line where t <= (6/29)^3. Lanes on the
// root's side that are infinite go to lab_f (lab_cbrt's std::cbrt).
__attribute__((target("avx2"))) void lab_f_avx2(double* v, size_t n) {
  const __m256d d3 = _mm256_set1_pd(kLabD3), slope = _mm256_set1_pd(kLabSlope), offset = _mm256_set1_pd(kLabOffset);
  const __m256d two = _mm256_set1_pd(2.0), three = _mm256_set1_pd(3.0);
  const __m256i exp_mask = _mm256_set1_epi64x(0x7ff), mant_mask = _mm256_set1_epi64x(0x000fffffffffffffll);
  const __m256i half_exp = _mm256_set1_epi64x(int64_t(1022) << 52), magic = _mm256_set1_epi64x(0x4330000000000000ll);
  const __m256d magic_d = _mm256_set1_pd(0x1p52);
  size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    const __m256d x = _mm256_loadu_pd(v + i);
    const __m256i bits = _mm256_castpd_si256(x);
    const __m256i biased = _mm256_and_si256(_mm256_srli_epi64(bits, 52), exp_mask);
    const __m256d root = _mm256_cmp_pd(x, d3, _CMP_GT_OQ);
    if (_mm256_movemask_pd(_mm256_and_pd(root, _mm256_castsi256_pd(_mm256_cmpeq_epi64(biased, exp_mask))))) {
      for (size_t k = i; k < i + 4; ++k) v[k] = lab_f(v[k]);
      continue;
    }
    // frexp: x = xm 2^xe, xm in [0.5, 1).
    const __m256d xm = _mm256_castsi256_pd(_mm256_or_si256(_mm256_and_si256(bits, mant_mask), half_exp));
    __m256d u = _mm256_sub_pd(_mm256_set1_pd(kCbrtPoly[5]), _mm256_mul_pd(_mm256_set1_pd(kCbrtPoly[6]), xm));
    for (int k = 4; k >= 0; --k) u = _mm256_add_pd(_mm256_set1_pd(kCbrtPoly[k]), _mm256_mul_pd(u, xm));
    const __m256d t2 = _mm256_mul_pd(_mm256_mul_pd(u, u), u);
    // xe = biased - 1022 exactly, its third q truncated, the remainder r.
    const __m256d xe = _mm256_sub_pd(_mm256_sub_pd(_mm256_castsi256_pd(_mm256_or_si256(biased, magic)), magic_d), _mm256_set1_pd(1022.0));
    const __m256d q = _mm256_round_pd(_mm256_div_pd(xe, three), _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC);
    const __m256d r = _mm256_sub_pd(xe, _mm256_mul_pd(q, three));
    __m256d factor = _mm256_set1_pd(kCbrtFactor[0]);
    for (int k = 1; k < 5; ++k) factor = _mm256_blendv_pd(factor, _mm256_set1_pd(kCbrtFactor[k]), _mm256_cmp_pd(r, _mm256_set1_pd(k - 2), _CMP_EQ_OQ));
    const __m256d ym = _mm256_mul_pd(
        _mm256_div_pd(_mm256_mul_pd(u, _mm256_add_pd(t2, _mm256_mul_pd(two, xm))), _mm256_add_pd(_mm256_mul_pd(two, t2), xm)), factor);
    // ldexp by q: 2^q from (q + 1023) in the exponent field.
    const __m256i qk = _mm256_sub_epi64(_mm256_castpd_si256(_mm256_add_pd(_mm256_add_pd(q, _mm256_set1_pd(1023.0)), magic_d)), magic);
    const __m256d cube = _mm256_mul_pd(ym, _mm256_castsi256_pd(_mm256_slli_epi64(qk, 52)));
    const __m256d line = _mm256_add_pd(_mm256_div_pd(x, slope), offset);
    _mm256_storeu_pd(v + i, _mm256_blendv_pd(line, cube, root));
  }
  for (; i < n; ++i) v[i] = lab_f(v[i]);
}

const bool kHaveAvx2 = __builtin_cpu_supports("avx2");

}  // namespace

double lab_f(double t) { return t > kLabD3 ? lab_cbrt(t) : t / kLabSlope + kLabOffset; }

void lab_f_in_place(double* v, size_t n) {
  if (kHaveAvx2) {
    lab_f_avx2(v, n);
    return;
  }
  for (size_t i = 0; i < n; ++i) v[i] = lab_f(v[i]);
}

vec3 linrgb_to_lab(const vec3& rgb) {
  const vec3 n = xyz_over_white(rgb);
  return lab_of_f(lab_f(n.x), lab_f(n.y), lab_f(n.z));
}

vec3 hunt_adjust(const vec3& lab) { return vec3(lab.x, 0.01 * lab.x * lab.y, 0.01 * lab.x * lab.z); }

double hyab(const vec3& a, const vec3& b) { return std::abs(a.x - b.x) + std::hypot(a.y - b.y, a.z - b.z); }

double SeparableKernel::at(int i, int j) const {
  double s = 0;
  for (const Term& t : terms) s += t.weight * t.x[size_t(i + radius)] * t.y[size_t(j + radius)];
  return s;
}

SeparableKernel csf_kernel(double ppd, int channel) {
  // (a1, b1, a2, b2) of the achromatic, red-green and blue-yellow CSFs.
  static const double kCsf[3][4] = {{1, 0.0047, 0, 1e-5}, {1, 0.0053, 0, 1e-5}, {34.1, 0.04, 13.5, 0.025}};
  SeparableKernel k;
  k.radius = int(std::ceil(3.0 * std::sqrt(0.04 / (2.0 * pi * pi)) * ppd));
  const double dx = 1.0 / ppd;
  double total = 0;
  for (int g = 0; g < 2; ++g) {
    const double a = kCsf[channel][2 * g], b = kCsf[channel][2 * g + 1];
    if (a == 0) continue;
    SeparableKernel::Term t;
    double s1 = 0;
    for (int i = -k.radius; i <= k.radius; ++i) {
      const double v = std::exp(-pi * pi * (i * dx) * (i * dx) / b);
      t.x.push_back(v);
      s1 += v;
    }
    t.y = t.x;
    t.weight = a * std::sqrt(pi / b);
    total += t.weight * s1 * s1;
    k.terms.push_back(t);
  }
  for (auto& t : k.terms) t.weight /= total;
  return k;
}

SeparableKernel feature_kernel(double ppd, bool point) {
  const double sd = 0.5 * 0.082 * ppd;
  SeparableKernel k;
  k.radius = int(std::ceil(3.0 * sd));
  SeparableKernel::Term t;
  t.weight = 1.0;
  double gsum = 0, pos = 0, neg = 0;
  for (int i = -k.radius; i <= k.radius; ++i) {
    const double g = std::exp(-(i * i) / (2.0 * sd * sd));
    const double h = point ? (i * i / (sd * sd) - 1.0) * g : -i * g;
    t.x.push_back(h);
    t.y.push_back(g);
    gsum += g;
    (h > 0 ? pos : neg) += std::abs(h);
  }
  for (double& h : t.x) h /= (h > 0 ? pos : neg) * gsum;
  k.terms.push_back(t);
  return k;
}

FlipSide flip_side(const Plane<vec3f>& img, double ppd) {
  const int W = img.width, H = img.height;
  // Opponent space, and the normalised achromatic channel for features.
  Channel o[3];
  for (int c = 0; c < 3; ++c) o[c] = Channel(W, H);
  parallel_rows(H, 16, [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < W; ++x) {
        const vec3 v = linrgb_to_ycxcz(glm::clamp(vec3(img(x, y)), 0.0, 1.0));
        for (int c = 0; c < 3; ++c) o[c](x, y) = float(v[c]);
      }
  });
  FlipSide side;
  side.lab = Plane<vec3f>(W, H);
  side.edge = Channel(W, H);
  side.point = Channel(W, H);
  // Colour: CSF filtering, back to linear RGB clamped to the unit cube,
  // Hunt-adjusted L*a*b*.
  Channel f[3];
  for (int c = 0; c < 3; ++c) f[c] = convolve(o[c], csf_kernel(ppd, c));
  // A row at a time: its XYZ / D65 values, lab_f on all of them at once
  // (vectorised), then L*a*b* as linrgb_to_lab makes it.
  parallel_rows(H, 16, [&](int y0, int y1) {
    std::vector<double> n(3 * size_t(W));
    for (int y = y0; y < y1; ++y) {
      const size_t row = side.lab.index(0, y);
      for (size_t x = 0; x < size_t(W); ++x) {
        const size_t i = row + x;
        const vec3 v = xyz_over_white(glm::clamp(ycxcz_to_linrgb(vec3(f[0].data[i], f[1].data[i], f[2].data[i])), 0.0, 1.0));
        n[3 * x] = v.x;
        n[3 * x + 1] = v.y;
        n[3 * x + 2] = v.z;
      }
      lab_f_in_place(n.data(), n.size());
      for (size_t x = 0; x < size_t(W); ++x) side.lab.data[row + x] = vec3f(hunt_adjust(lab_of_f(n[3 * x], n[3 * x + 1], n[3 * x + 2])));
    }
  });
  // Features on (Y + 16) / 116 of the unfiltered image: the edge and point
  // detectors' magnitudes.
  Channel y(W, H);
  for (size_t i = 0; i < y.size(); ++i) y.data[i] = float((double(o[0].data[i]) + 16.0) / 116.0);
  const SeparableKernel edge = feature_kernel(ppd, false), point = feature_kernel(ppd, true);
  // The vertical detectors (the kernels transposed) share their first
  // pass: the Gaussian along x.
  const Channel ex = convolve(y, edge), px = convolve(y, point);
  Channel ey(W, H, 0.0f), py(W, H, 0.0f);
  const SeparableKernel::Term &e = edge.terms[0], &pt = point.terms[0];
  const Channel gauss_rows = convolve_rows(y, e.y, edge.radius);
  convolve_columns(gauss_rows, e.x, edge.radius, e.weight, ey);
  convolve_columns(gauss_rows, pt.x, point.radius, pt.weight, py);
  parallel_rows(H, 16, [&](int y0, int y1) {
    for (size_t i = y.index(0, y0); i < y.index(0, y1); ++i) {
      side.edge.data[i] = std::hypot(ex.data[i], ey.data[i]);
      side.point.data[i] = std::hypot(px.data[i], py.data[i]);
    }
  });
  return side;
}

Plane<float> ldr_flip(const FlipSide& reference, const FlipSide& test) {
  const int W = reference.lab.width, H = reference.lab.height;
  const double c_max = cmax();
  Plane<float> out(W, H, 0.0f);
  parallel_rows(H, 16, [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < W; ++x) {
        const size_t i = out.index(x, y);
        const double dc = redistribute(std::pow(hyab(reference.lab.data[i], test.lab.data[i]), kQc), c_max);
        const double de = std::abs(reference.edge.data[i] - test.edge.data[i]);
        const double dp = std::abs(test.point.data[i] - reference.point.data[i]);
        static_assert(kQf == 0.5, "the feature exponent qf is taken as a square root");
        const double df = std::sqrt(std::clamp(std::max(de, dp), 0.0, 1.0) / std::sqrt(2.0));
        out.data[i] = float(std::pow(dc, 1.0 - df));
      }
  });
  return out;
}

Plane<float> ldr_flip(const Plane<vec3f>& reference, const Plane<vec3f>& test, double ppd) {
  return ldr_flip(flip_side(reference, ppd), flip_side(test, ppd));
}

ExposureRange flip_exposures(const Plane<vec3f>& reference) {
  std::vector<double> lum;
  lum.reserve(reference.size());
  double hi = 0;
  for (const vec3f& c : reference.data) {
    const double y = std::max(0.0, 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z);
    hi = std::max(hi, y);
    if (y > 0) lum.push_back(y);
  }
  ExposureRange e;
  if (!(hi > 0)) {  // black: one exposure is as good as any
    e.count = 2;
    return e;
  }
  // The median over lit pixels: a median of 0 (a mostly black image)
  // would put the stop exposure at infinity.
  std::nth_element(lum.begin(), lum.begin() + ptrdiff_t((lum.size() - 1) / 2), lum.end());
  const double lo = lum[(lum.size() - 1) / 2];
  const double x = aces_inverse(0.85);
  e.start = std::log2(x / hi);
  e.stop = std::log2(x / lo);
  e.count = std::max(2, int(std::ceil(e.stop - e.start)));
  return e;
}

namespace {

// The image tone-mapped at exposure k of e.
Plane<vec3f> tone_mapped(const Plane<vec3f>& img, const ExposureRange& e, int k) {
  const double step = e.count > 1 ? (e.stop - e.start) / (e.count - 1) : 0.0;
  const double scale = std::exp2(e.start + k * step);
  Plane<vec3f> o(img.width, img.height);
  parallel_rows(img.height, 16, [&](int y0, int y1) {
    for (size_t i = img.index(0, y0); i < img.index(0, y1); ++i)
      for (int c = 0; c < 3; ++c) o.data[i][c] = float(aces(scale * std::max(0.0f, img.data[i][c])));
  });
  return o;
}

}  // namespace

FlipReference flip_reference(const Plane<vec3f>& reference, double ppd) {
  FlipReference f;
  f.ppd = ppd;
  f.exposures = flip_exposures(reference);
  for (int k = 0; k < f.exposures.count; ++k) f.hdr.push_back(flip_side(tone_mapped(reference, f.exposures, k), ppd));
  f.ldr = flip_side(reference, ppd);
  return f;
}

Plane<float> hdr_flip(const FlipReference& reference, const Plane<vec3f>& test) {
  Plane<float> out(test.width, test.height, 0.0f);
  for (int k = 0; k < reference.exposures.count; ++k) {
    const Plane<float> f = ldr_flip(reference.hdr[size_t(k)], flip_side(tone_mapped(test, reference.exposures, k), reference.ppd));
    for (size_t i = 0; i < out.size(); ++i) out.data[i] = std::max(out.data[i], f.data[i]);
  }
  return out;
}

Plane<float> hdr_flip(const Plane<vec3f>& reference, const Plane<vec3f>& test, double ppd, ExposureRange* used) {
  const FlipReference f = flip_reference(reference, ppd);
  if (used) *used = f.exposures;
  return hdr_flip(f, test);
}

namespace {

// The values in increasing order (the order a sort gives; both zeros one
// key), by a radix sort on order-preserving 32-bit keys: three passes of
// 11 bits, stable.
std::vector<float> sorted_values(const std::vector<float>& in) {
  auto key = [](float f) {
    f += 0.0f;
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u ^ (uint32_t(int32_t(u) >> 31) | 0x80000000u);
  };
  std::vector<uint32_t> a(in.size()), b(in.size());
  for (size_t i = 0; i < in.size(); ++i) a[i] = key(in[i]);
  for (int shift = 0; shift < 32; shift += 11) {
    std::vector<size_t> count(2049, 0);
    for (uint32_t k : a) ++count[((k >> shift) & 2047u) + 1];
    for (size_t d = 1; d < count.size(); ++d) count[d] += count[d - 1];
    for (uint32_t k : a) b[count[(k >> shift) & 2047u]++] = k;
    a.swap(b);
  }
  std::vector<float> out(in.size());
  for (size_t i = 0; i < a.size(); ++i) {
    const uint32_t k = a[i], u = (k & 0x80000000u) ? k ^ 0x80000000u : ~k;
    std::memcpy(&out[i], &u, sizeof u);
  }
  return out;
}

}  // namespace

FlipPool pool_flip(const Plane<float>& flip) {
  FlipPool p;
  p.histogram.assign(20, 0);
  p.weighted_histogram.assign(20, 0.0);
  if (flip.size() == 0) return p;
  const std::vector<float> v = sorted_values(flip.data);
  double sum = 0;
  for (double x : v) {
    sum += x;
    const size_t bin = std::min<size_t>(19, size_t(std::max(0.0, x) * 20.0));
    ++p.histogram[bin];
    p.weighted_histogram[bin] += x;
  }
  p.mean = sum / double(v.size());
  p.min = v.front();
  p.max = v.back();
  // Weighted percentiles: the error below which a fraction q of the total
  // error lies (each pixel weighted by its error).
  auto weighted = [&](double q) {
    if (!(sum > 0)) return 0.0;
    double acc = 0;
    for (double x : v) {
      acc += x;
      if (acc >= q * sum) return x;
    }
    return double(v.back());
  };
  p.weighted_q1 = weighted(0.25);
  p.weighted_median = weighted(0.5);
  p.weighted_q3 = weighted(0.75);
  return p;
}

nlohmann::json flip_metrics(const FlipReference& reference, const Plane<vec3f>& test, Plane<float>* hdr_map, FlipSide* ldr_side) {
  *hdr_map = hdr_flip(reference, test);
  FlipSide side = flip_side(test, reference.ppd);
  const nlohmann::json j = {{"ppd", reference.ppd},
                            {"hdr", to_json(pool_flip(*hdr_map))},
                            {"ldr", to_json(pool_flip(ldr_flip(reference.ldr, side)))},
                            {"exposures", {{"start", reference.exposures.start}, {"stop", reference.exposures.stop}, {"count", reference.exposures.count}}}};
  if (ldr_side) *ldr_side = std::move(side);
  return j;
}

nlohmann::json flip_metrics(const Plane<vec3f>& reference, const Plane<vec3f>& test, double ppd, Plane<float>* hdr_map) {
  return flip_metrics(flip_reference(reference, ppd), test, hdr_map);
}

nlohmann::json to_json(const FlipPool& p) {
  return {{"mean", p.mean}, {"weighted_median", p.weighted_median}, {"weighted_q1", p.weighted_q1}, {"weighted_q3", p.weighted_q3},
          {"min", p.min}, {"max", p.max}, {"histogram", p.histogram}, {"weighted_histogram", p.weighted_histogram}};
}

}  // namespace sbv
