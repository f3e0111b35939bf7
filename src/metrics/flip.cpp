#include "metrics/flip.h"

#include <algorithm>
#include <cmath>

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

// One channel of an image, as doubles.
using Channel = Plane<double>;

// Separable convolution with replicate padding.
Channel convolve(const Channel& in, const SeparableKernel& k) {
  const int W = in.width, H = in.height, r = k.radius;
  Channel out(W, H, 0.0);
  for (const SeparableKernel::Term& t : k.terms) {
    Channel tmp(W, H, 0.0);
    parallel_rows(H, 16, [&](int y0, int y1) {
      for (int y = y0; y < y1; ++y)
        for (int x = 0; x < W; ++x) {
          double s = 0;
          for (int i = -r; i <= r; ++i) s += t.x[size_t(i + r)] * in(std::clamp(x + i, 0, W - 1), y);
          tmp(x, y) = s;
        }
    });
    parallel_rows(H, 16, [&](int y0, int y1) {
      for (int y = y0; y < y1; ++y)
        for (int x = 0; x < W; ++x) {
          double s = 0;
          for (int j = -r; j <= r; ++j) s += t.y[size_t(j + r)] * tmp(x, std::clamp(y + j, 0, H - 1));
          out(x, y) += t.weight * s;
        }
    });
  }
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

vec3 linrgb_to_ycxcz(const vec3& rgb) {
  const vec3 n = linrgb_to_xyz(rgb) / kD65;
  return vec3(116.0 * n.y - 16.0, 500.0 * (n.x - n.y), 200.0 * (n.y - n.z));
}

vec3 ycxcz_to_linrgb(const vec3& c) {
  const double y = (c.x + 16.0) / 116.0;
  return xyz_to_linrgb(vec3(y + c.y / 500.0, y, y - c.z / 200.0) * kD65);
}

vec3 linrgb_to_lab(const vec3& rgb) {
  const vec3 n = linrgb_to_xyz(rgb) / kD65;
  const double d = 6.0 / 29.0;
  auto f = [&](double t) { return t > d * d * d ? std::cbrt(t) : t / (3.0 * d * d) + 4.0 / 29.0; };
  return vec3(116.0 * f(n.y) - 16.0, 500.0 * (f(n.x) - f(n.y)), 200.0 * (f(n.y) - f(n.z)));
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

Plane<float> ldr_flip(const Plane<vec3f>& reference, const Plane<vec3f>& test, double ppd) {
  const int W = reference.width, H = reference.height;
  // Opponent space, and the normalised achromatic channel for features.
  auto opponent = [&](const Plane<vec3f>& img, Channel* ch) {
    for (int c = 0; c < 3; ++c) ch[c] = Channel(W, H);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const vec3 o = linrgb_to_ycxcz(glm::clamp(vec3(img(x, y)), 0.0, 1.0));
        for (int c = 0; c < 3; ++c) ch[c](x, y) = o[c];
      }
  };
  Channel r[3], t[3];
  opponent(reference, r);
  opponent(test, t);
  // Colour pipeline: CSF filtering, back to linear RGB clamped to the unit
  // cube, Hunt-adjusted L*a*b*, HyAB, compressed and redistributed.
  Channel rf[3], tf[3];
  for (int c = 0; c < 3; ++c) {
    const SeparableKernel k = csf_kernel(ppd, c);
    rf[c] = convolve(r[c], k);
    tf[c] = convolve(t[c], k);
  }
  // Feature pipeline on (Y + 16) / 116 of the unfiltered images.
  Channel ry(W, H), ty(W, H);
  for (size_t i = 0; i < ry.size(); ++i) {
    ry.data[i] = (r[0].data[i] + 16.0) / 116.0;
    ty.data[i] = (t[0].data[i] + 16.0) / 116.0;
  }
  const SeparableKernel edge = feature_kernel(ppd, false), point = feature_kernel(ppd, true);
  auto transposed = [](SeparableKernel k) {
    for (auto& term : k.terms) std::swap(term.x, term.y);
    return k;
  };
  const SeparableKernel edge_y = transposed(edge), point_y = transposed(point);
  const Channel rex = convolve(ry, edge), rey = convolve(ry, edge_y), rpx = convolve(ry, point), rpy = convolve(ry, point_y);
  const Channel tex = convolve(ty, edge), tey = convolve(ty, edge_y), tpx = convolve(ty, point), tpy = convolve(ty, point_y);
  const double c_max = cmax();
  Plane<float> out(W, H, 0.0f);
  parallel_rows(H, 16, [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < W; ++x) {
        const size_t i = out.index(x, y);
        const vec3 a = hunt_adjust(linrgb_to_lab(glm::clamp(ycxcz_to_linrgb(vec3(rf[0].data[i], rf[1].data[i], rf[2].data[i])), 0.0, 1.0)));
        const vec3 b = hunt_adjust(linrgb_to_lab(glm::clamp(ycxcz_to_linrgb(vec3(tf[0].data[i], tf[1].data[i], tf[2].data[i])), 0.0, 1.0)));
        const double dc = redistribute(std::pow(hyab(a, b), kQc), c_max);
        const double de = std::abs(std::hypot(rex.data[i], rey.data[i]) - std::hypot(tex.data[i], tey.data[i]));
        const double dp = std::abs(std::hypot(tpx.data[i], tpy.data[i]) - std::hypot(rpx.data[i], rpy.data[i]));
        const double df = std::pow(std::clamp(std::max(de, dp), 0.0, 1.0) / std::sqrt(2.0), kQf);
        out.data[i] = float(std::pow(dc, 1.0 - df));
      }
  });
  return out;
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

Plane<float> hdr_flip(const Plane<vec3f>& reference, const Plane<vec3f>& test, double ppd, ExposureRange* used) {
  const ExposureRange e = flip_exposures(reference);
  if (used) *used = e;
  Plane<float> out(reference.width, reference.height, 0.0f);
  const double step = e.count > 1 ? (e.stop - e.start) / (e.count - 1) : 0.0;
  for (int k = 0; k < e.count; ++k) {
    const double scale = std::exp2(e.start + k * step);
    auto tone_map = [&](const Plane<vec3f>& img) {
      Plane<vec3f> o(img.width, img.height);
      for (size_t i = 0; i < img.size(); ++i)
        for (int c = 0; c < 3; ++c) o.data[i][c] = float(aces(scale * std::max(0.0f, img.data[i][c])));
      return o;
    };
    const Plane<float> f = ldr_flip(tone_map(reference), tone_map(test), ppd);
    for (size_t i = 0; i < out.size(); ++i) out.data[i] = std::max(out.data[i], f.data[i]);
  }
  return out;
}

FlipPool pool_flip(const Plane<float>& flip) {
  FlipPool p;
  p.histogram.assign(20, 0);
  p.weighted_histogram.assign(20, 0.0);
  if (flip.size() == 0) return p;
  std::vector<double> v(flip.data.begin(), flip.data.end());
  std::sort(v.begin(), v.end());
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
    return v.back();
  };
  p.weighted_q1 = weighted(0.25);
  p.weighted_median = weighted(0.5);
  p.weighted_q3 = weighted(0.75);
  return p;
}

nlohmann::json flip_metrics(const Plane<vec3f>& reference, const Plane<vec3f>& test, double ppd, Plane<float>* hdr_map) {
  ExposureRange e;
  *hdr_map = hdr_flip(reference, test, ppd, &e);
  return {{"ppd", ppd},
          {"hdr", to_json(pool_flip(*hdr_map))},
          {"ldr", to_json(pool_flip(ldr_flip(reference, test, ppd)))},
          {"exposures", {{"start", e.start}, {"stop", e.stop}, {"count", e.count}}}};
}

nlohmann::json to_json(const FlipPool& p) {
  return {{"mean", p.mean}, {"weighted_median", p.weighted_median}, {"weighted_q1", p.weighted_q1}, {"weighted_q3", p.weighted_q3},
          {"min", p.min}, {"max", p.max}, {"histogram", p.histogram}, {"weighted_histogram", p.weighted_histogram}};
}

}  // namespace sbv
