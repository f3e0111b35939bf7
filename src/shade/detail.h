// Detail textures (article, "Rendering Explosions"): each particle reads a
// small square of an animated greyscale texture at the point where the
// pixel ray meets its billboard plane, from its own offset and start time.
// The value perturbs the particle's density, and a fire particle's
// temperature: T = T0 + T1 detail. One definition for both renderers: the
// splatting renderer instantiates it in float, the reference in double, so
// a difference between them measures precision, not two textures.
#pragma once

#include <sbv/math/math.h>
#include <sbv/scene/camera.h>
#include <sbv/scene/scene.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace sbv {

// The billboard plane of a particle is the plane through its centre P
// parallel to the image plane (normal: the view axis), the plane of a
// camera-facing quad. The pixel ray t (sx, sy, -1) meets it at
// Q = -P.z (sx, sy, -1); the point's offset from the centre in units of the
// radius, x right and y up, lies in the unit disc where the ray can meet
// the sphere's silhouette.
template <class T>
struct BillboardPoint {
  T x, y;
};
template <class T>
BillboardPoint<T> billboard_point(T px, T py, T pz, T inv_r, T sx, T sy) {
  return {(-pz * sx - px) * inv_r, (-pz * sy - py) * inv_r};
}

// The detail value in [0, 1] of a particle at billboard point b and scene
// time `time`: texture coordinates u = offset.u + scale (0.5 + 0.5 b.x),
// v = offset.v + scale (0.5 - 0.5 b.y) in tiles (the texture repeats), the
// frame (start + time) fps, looping; bilinear within a frame between texel
// centres, linear between frames (the article's volume texture, trilinear).
// Non-finite coordinates give 1/2.
template <class T>
T detail_value(const DetailTexture& tex, const ParticleDetail& pd, T offset_u, T offset_v, T start, BillboardPoint<T> b, T time) {
  const int W = tex.width, H = tex.height, F = tex.frames;
  const T u = offset_u + T(pd.scale) * (T(0.5) + T(0.5) * b.x);
  const T v = offset_v + T(pd.scale) * (T(0.5) - T(0.5) * b.y);
  const T fx = u * T(W) - T(0.5), fy = v * T(H) - T(0.5), ff = (start + time) * T(tex.fps);
  // Coordinates beyond what the type holds (a time near its largest value
  // times fps): the neutral value, not a NaN.
  if (!std::isfinite(fx) || !std::isfinite(fy) || !std::isfinite(ff)) return T(0.5);
  const T x0f = std::floor(fx), y0f = std::floor(fy), f0f = std::floor(ff);
  const T ax = fx - x0f, ay = fy - y0f, af = ff - f0f;
  auto wrap = [](T i, int n) {
    const T m = std::fmod(i, T(n));
    return int(m < T(0) ? m + T(n) : m) % n;
  };
  const int x0 = wrap(x0f, W), y0 = wrap(y0f, H), f0 = wrap(f0f, F);
  const int x1 = (x0 + 1) % W, y1 = (y0 + 1) % H, f1 = (f0 + 1) % F;
  auto frame = [&](int f) {
    const T a = T(tex.at(f, x0, y0)), b1 = T(tex.at(f, x1, y0)), c = T(tex.at(f, x0, y1)), d = T(tex.at(f, x1, y1));
    const T top = a + (b1 - a) * ax, bottom = c + (d - c) * ax;
    return top + (bottom - top) * ay;
  };
  const T v0 = frame(f0), v1 = frame(f1);
  return v0 + (v1 - v0) * af;
}

// A particle's detail value on the pixel ray of slopes (sx, sy) (camera
// space: the ray through (sx, sy, -1)), at scene time `time`.
template <class T>
T detail_on_ray(const Scene& scene, const ParticleDetail& pd, const vec3& detail_at, T px, T py, T pz, T inv_r, T sx, T sy, T time) {
  return detail_value<T>(scene.details[size_t(pd.texture)], pd, T(detail_at.x), T(detail_at.y), T(detail_at.z),
                         billboard_point<T>(px, py, pz, inv_r, sx, sy), time);
}

// The same for a view particle on the camera-space ray direction v
// (v.z < 0), in double: the reference's reading and the exact pairs'.
inline double detail_on_view_ray(const Scene& scene, const ViewParticle& p, const vec3& v, double time) {
  return detail_on_ray<double>(scene, *p.detail, p.detail_at, p.p.x, p.p.y, p.p.z, 1.0 / p.r, v.x / -v.z, v.y / -v.z, time);
}

// The density factor of a detail value: 1 + amplitude (2 detail - 1), so
// a detail of 1/2 leaves the density as it is.
template <class T>
T detail_density_factor(const ParticleDetail& pd, T detail) {
  return T(1) + T(pd.amplitude) * (T(2) * detail - T(1));
}

// A fire particle's temperature at a detail value: its own temperature
// (the article's bias T0) plus the system's scale T1 times the detail.
template <class T>
T detail_temperature(const ParticleDetail& pd, T t0, T detail) {
  return t0 + T(pd.t1) * detail;
}

// The article's BBRad texture: blackbody_rgb at 10 K steps from 0 to
// 20000 K in float, linear between entries (clamped at the ends). The
// renderer's fire colour per fragment; the exact colour is blackbody_rgb
// (the budget's "black-body table" stage makes it so).
struct BlackBodyTable {
  static constexpr double kStep = 10.0;
  std::vector<vec3f> rgb;  // entry k: blackbody_rgb(k kStep)
  vec3f lookup(float kelvin) const {
    const float x = std::clamp(kelvin / float(kStep), 0.0f, float(rgb.size() - 1));
    const size_t i = std::min(size_t(x), rgb.size() - 2);
    const float f = x - float(i);
    return rgb[i] + (rgb[i + 1] - rgb[i]) * f;
  }
};
const BlackBodyTable& blackbody_table();

}  // namespace sbv
