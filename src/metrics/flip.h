// ꟻLIP, implemented from the papers: LDR-ꟻLIP (Andersson et al., "FLIP: A
// Difference Evaluator for Alternating Images", HPG 2020) and HDR-ꟻLIP
// (Andersson et al., "Visualizing Errors in Rendered High Dynamic Range
// Images", Eurographics 2021), with NVIDIA's defaults: qc = 0.7, qf = 0.5,
// pc = 0.4, pt = 0.95, replicate padding, ACES tone mapping with
// t_max = t_min = 0.85 for the exposure range taken from the reference.
// Inputs are linear RGB radiance (sbv's R G B).
#pragma once

#include <sbv/util/api.h>

#include <sbv/math/math.h>
#include <sbv/util/plane.h>

#include <nlohmann/json.hpp>

#include <vector>

namespace sbv {
SBV_API_BEGIN

// The observer: pixels per degree of visual angle for a monitor of
// `width_m` metres and `resolution_x` pixels seen from `distance_m`
// (the papers' default: 0.7 m, 0.7 m wide, 3840 px: 67.02 ppd).
struct FlipViewing {
  double distance_m = 0.7, width_m = 0.7, resolution_x = 3840;
  double ppd_override = 0;  // > 0: use this instead (--ppd)
};
double pixels_per_degree(const FlipViewing& v);

// The colour pipeline's transforms (D65, the sRGB primaries), exposed for
// tests: linear RGB <-> YCxCz (the linearised L*a*b* opponent space),
// linear RGB -> L*a*b*, Hunt's adjustment (a, b scaled by 0.01 L), HyAB.
vec3 linrgb_to_ycxcz(const vec3& rgb);
vec3 ycxcz_to_linrgb(const vec3& ycc);
vec3 linrgb_to_lab(const vec3& rgb);
vec3 hunt_adjust(const vec3& lab);
double hyab(const vec3& a, const vec3& b);
// The cube root of L*a*b*, inline: glibc's algorithm (a degree-6 estimate on
// the mantissa, one Halley step, the exponent's third), its operations in
// its order, so that it gives std::cbrt's bits where libm is glibc's, and
// without its calls to frexp and ldexp; std::cbrt for zero, subnormal and
// non-finite x.
double lab_cbrt(double x);
// L*a*b*'s f(t): lab_cbrt(t) above (6/29)^3, the line t / (3 (6/29)^2) + 4/29
// at and below; and f of n values in place, four at a time with AVX2 where
// the CPU has it (the same operations in the same order, no FMA: the same
// bits as lab_f).
double lab_f(double t);
void lab_f_in_place(double* v, size_t n);

// A separable filter: the 2D kernel is sum_k weight_k x(i) y(j).
struct SeparableKernel {
  int radius = 0;
  struct Term {
    double weight;
    std::vector<double> x, y;  // 2 radius + 1 taps each
  };
  std::vector<Term> terms;
  double at(int i, int j) const;  // the 2D kernel's tap (i, j), |i|, |j| <= radius
};
// The contrast-sensitivity filter of channel 0 (achromatic), 1
// (red-green) or 2 (blue-yellow), normalised to sum 1; radius from the
// widest of the three.
SeparableKernel csf_kernel(double ppd, int channel);
// The edge (first derivative of a Gaussian) or point (second derivative)
// detector along x, positive taps summing to 1 and negative to -1; its y
// version is the transpose.
SeparableKernel feature_kernel(double ppd, bool point);

// What LDR-ꟻLIP reads of one image (inputs clamped to [0, 1]): its
// CSF-filtered colour in Hunt-adjusted L*a*b*, and the magnitudes of its
// edge and point features. An image compared with many (the reference
// with every method) is prepared once.
struct FlipSide {
  Plane<vec3f> lab;
  Plane<float> edge, point;
};
FlipSide flip_side(const Plane<vec3f>& img, double ppd);

// Per-pixel ꟻLIP in [0, 1] between reference and test (same size).
// LDR: the inputs clamped to [0, 1]. HDR: the maximum of LDR-ꟻLIP over
// exposures from start to stop (ACES tone-mapped); `exposures` receives
// start, stop and their count.
Plane<float> ldr_flip(const FlipSide& reference, const FlipSide& test);
Plane<float> ldr_flip(const Plane<vec3f>& reference, const Plane<vec3f>& test, double ppd);
struct ExposureRange {
  double start = 0, stop = 0;
  int count = 0;
};
ExposureRange flip_exposures(const Plane<vec3f>& reference);
// The reference prepared once for HDR- and LDR-ꟻLIP against any number of
// test images: its exposure range and its side at each exposure and
// unexposed.
struct FlipReference {
  double ppd = 0;
  ExposureRange exposures;
  std::vector<FlipSide> hdr;
  FlipSide ldr;
};
FlipReference flip_reference(const Plane<vec3f>& reference, double ppd);
Plane<float> hdr_flip(const FlipReference& reference, const Plane<vec3f>& test);
Plane<float> hdr_flip(const Plane<vec3f>& reference, const Plane<vec3f>& test, double ppd, ExposureRange* exposures = nullptr);

// The flip group's results for one frame: ppd, HDR- and LDR-ꟻLIP pooled,
// the exposure range; *hdr_map receives the HDR-ꟻLIP map, and *ldr_side
// (if given) the test image's LDR side.
nlohmann::json flip_metrics(const FlipReference& reference, const Plane<vec3f>& test, Plane<float>* hdr_map, FlipSide* ldr_side = nullptr);
nlohmann::json flip_metrics(const Plane<vec3f>& reference, const Plane<vec3f>& test, double ppd, Plane<float>* hdr_map);

// Pooled like NVIDIA's tool: mean, weighted median and quartiles (each
// pixel weighted by its own error), min, max, and a 20-bin histogram over
// [0, 1] of pixel counts and of error-weighted counts.
struct FlipPool {
  double mean = 0, weighted_median = 0, weighted_q1 = 0, weighted_q3 = 0, min = 0, max = 0;
  std::vector<uint64_t> histogram;
  std::vector<double> weighted_histogram;
};
FlipPool pool_flip(const Plane<float>& flip);
nlohmann::json to_json(const FlipPool& p);

SBV_API_END
}  // namespace sbv
