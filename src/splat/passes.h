// The renderer's internal pass data (splat.cpp builds them, methods.cpp
// instantiates the band loop on each fragment function) and the band loop
// itself, written once.
#pragma once

#include <sbv/shade/detail.h>
#include <sbv/shade/shade.h>
#include <sbv/splat/method.h>
#include <sbv/splat/raster.h>
#include <sbv/splat/splat.h>
#include <sbv/util/plane.h>

#include <algorithm>
#include <array>
#include <type_traits>
#include <vector>

namespace sbv {

// What a fragment needs of its pixel ray, computed once per target pixel:
// slopes (the ray is (sx, sy, -1) / sec in camera space), sec = |(sx, sy, 1)|,
// and the phase function's cos(theta).
struct PixelRay {
  float sx = 0, sy = 0, sec = 1, cos_theta = 0;
};

// A particle ready to splat: float copies of what the fragment shader reads,
// and the rasterised geometry.
struct Splat {
  vec3f p;          // centre, camera space
  float r, inv_r, tau, albedo, g;
  vec3f scatter;    // S = scatter * phase + base: albedo x light radiance
  vec3f base;       // albedo x ambient + (1 - albedo) x emission
  int phase = 0;    // index of its phase table
  int system = -1, index = -1;
  int tris = -1;      // index of its triangles (SplatTris) where not a rectangle
  bool rect = false;  // a screen rectangle: an unclipped quad, or a silhouette
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // rows/cols it may cover
  // A detail texture (shade/detail.h): its reading, the particle's offset
  // and start time; fire: its temperature T0. nullptr: none.
  const ParticleDetail* detail = nullptr;
  vec3 detail_at{0.0};
  float kelvin = 0.0f;
  bool fire = false;
};

// The raster triangles of a quad that near clipping cut (a fan of at most
// six), kept apart from the Splat so that the common rectangle stays small.
struct SplatTris {
  int n = 0;
  vec2 t[6][3];
};

// One texel of the particle target, as a value.
struct Texel {
  vec3f L{0.0f};      // premultiplied radiance
  float T = 1.0f;     // transmittance
  float tau = 0.0f;   // summed optical depth the fragments used
  float hits = 0.0f;  // contributing fragments
  float frags = 0.0f; // fragments generated (quads covering the texel)
};

// The particle target, one plane per quantity (so a run of blends reads
// and writes contiguous floats and vectorises).
struct TexelPlanes {
  Plane<float> L[3], T, tau, hits, frags;
  int width() const { return T.width; }
  int height() const { return T.height; }
  // Resized and cleared: no light, full transmittance, no counts.
  void reset(int w, int h) {
    resize(w, h);
    clear_rows(0, h);
  }
  // Resized, the values left to clear_rows() (a caller that clears every
  // row in bands, in parallel).
  void resize(int w, int h) {
    for (Plane<float>* p : planes()) p->resize(w, h);
  }
  // Rows [y0, y1) cleared to the values reset() gives.
  void clear_rows(int y0, int y1) {
    for (Plane<float>* p : planes()) std::fill(p->row(y0), p->row(y1), p == &T ? 1.0f : 0.0f);
  }
  // Every plane, for what is done to each alike.
  std::array<Plane<float>*, 7> planes() { return {&L[0], &L[1], &L[2], &T, &tau, &hits, &frags}; }
  // Pointers to the texels from row-major index i on, one per plane.
  struct Run {
    float *L[3], *T, *tau, *hits, *frags;
  };
  Run run(size_t i) {
    return Run{{L[0].data.data() + i, L[1].data.data() + i, L[2].data.data() + i}, T.data.data() + i, tau.data.data() + i,
               hits.data.data() + i, frags.data.data() + i};
  }
  Texel at(int x, int y) const {
    const size_t i = T.index(x, y);
    return Texel{vec3f(L[0].data[i], L[1].data[i], L[2].data[i]), T.data[i], tau.data[i], hits.data[i], frags.data[i]};
  }
};

// What every band of the particle pass reads and writes.
struct BandContext {
  const std::vector<Splat>& splats;  // sorted far to near
  const std::vector<SplatTris>& tris;
  TexelPlanes& target;
  const Plane<float>& dist;  // the distance map sampled at the target
  const Plane<PixelRay>& rays;
  const std::vector<PhaseTable>& phase_tables;
  // Per phase table (distinct g), the phase of every target pixel; empty
  // where there are too many tables to keep (then looked up per fragment).
  const std::vector<Plane<float>>& phase_planes;
  const SplatOptions& opt;
  float znear;  // the target view's near plane
  bool log;  // record every fragment
  const Scene& scene;  // its detail textures
  const Lighting& lighting;
  float time;  // scene time (detail textures)
};

struct BandResult {
  uint64_t fragments = 0, contributing = 0;
  std::vector<SplatFragment>* log = nullptr;  // the band's own log (the renderer's, kept between frames), when logging
  BandResult& operator+=(const BandResult& b) {
    fragments += b.fragments;
    contributing += b.contributing;
    return *this;
  }
};

inline float quantize8(float v) { return std::nearbyint(std::clamp(v, 0.0f, 1.0f) * 255.0f) / 255.0f; }

constexpr int kSpan = 64;  // pixels of a row evaluated before they are blended

// One evaluated fragment blended into texel i; returns 1 where it
// contributes (alpha != 0). Written with selects so that a run of it
// vectorises: a discarded fragment (keep false) or one of alpha 0 blends
// alpha 0, and L (1 - 0) + 0 S = L, T (1 - 0) = T exactly, so the bits are
// those of skipping it. The optical depth counts even where alpha rounds
// to 0 in float (tau ~ 1e-8 particles). The 8-bit and the float16 target
// round what a contributing fragment wrote (the others leave it as it is).
inline int blend_texel(const TexelPlanes::Run& t, int i, bool keep, float alpha, float depth, float phase, const vec3f& scatter,
                       const vec3f& base, bool eight_bit, bool half = false) {
  const float a = keep ? alpha : 0.0f;
  t.tau[i] += keep ? depth : 0.0f;
  const float one_minus = 1.0f - a;
  for (int k = 0; k < 3; ++k) t.L[k][i] = t.L[k][i] * one_minus + a * (scatter[k] * phase + base[k]);
  t.T[i] *= one_minus;
  const int hit = a != 0.0f ? 1 : 0;
  if (eight_bit && hit) {
    for (int k = 0; k < 3; ++k) t.L[k][i] = quantize8(t.L[k][i]);
    t.T[i] = quantize8(t.T[i]);
  }
  if (half && hit) {
    for (int k = 0; k < 3; ++k) t.L[k][i] = round_to_half(t.L[k][i]);
    t.T[i] = round_to_half(t.T[i]);
  }
  t.hits[i] += float(hit);
  t.frags[i] += 1.0f;
  return hit;
}

// Rows [y0, y1) of the target: the splats binned to them, in sorted order,
// so each texel sees the same sequence of blends whatever the thread count.
template <FragmentFn Method>
void shade_band(const BandContext& c, int y0, int y1, const std::vector<uint32_t>& ids, BandResult& out) {
  const SplatOptions& opt = c.opt;
  TexelPlanes& tg = c.target;
  FragmentIn in;
  in.znear = c.znear;
  in.fade = float(opt.soft_fade);
  in.exact_d = opt.exact_d;
  in.exact_centre = opt.exact_centre;
  // Spans blend in a branch-free run unless a fragment log or the 8-bit or
  // float16 target needs the per-fragment path.
  const bool fast_blend = !c.log && !opt.target_8bit && !opt.target_half;
  uint64_t fragments = 0, contributing = 0;  // the band's counts, added to `out` at the end
  for (const uint32_t id : ids) {
    const Splat& sp = c.splats[id];
    in.p = sp.p;
    in.r = sp.r;
    in.inv_r = sp.inv_r;
    in.tau = sp.tau;
    const PhaseTable* table = opt.phase_table ? &c.phase_tables[size_t(sp.phase)] : nullptr;
    auto phase_of = [&](const PixelRay& pr) {
      return table ? table->lookup(pr.cos_theta) : float(phase_cornette_shanks(pr.cos_theta, sp.g));
    };
    const Plane<float>* phase_plane = c.phase_planes.empty() ? nullptr : &c.phase_planes[size_t(sp.phase)];
    // One fragment at a time (triangles, a logged run, the 8-bit target,
    // detail textures); `base`: the source's constant part (a fire
    // fragment's own with a detail texture).
    auto blend = [&](size_t i, const PixelRay& pr, const FragmentOut& f, int x, int y, const vec3f& base) {
      ++fragments;
      if (c.log && !f.discard) out.log->push_back(SplatFragment{x, y, sp.system, sp.index, f.ds, f.alpha});
      contributing += uint64_t(blend_texel(tg.run(i), 0, !f.discard, f.alpha, f.depth, phase_of(pr), sp.scatter, base, opt.target_8bit, opt.target_half));
    };
    // The fragment's input on pixel ray pr with surface distance Ds.
    auto fragment_in = [&](float Ds, const PixelRay& pr) {
      FragmentIn f = in;
      f.sx = pr.sx;
      f.sy = pr.sy;
      f.sec = pr.sec;
      f.Ds = Ds;
      return f;
    };
    // A fragment with the particle's detail texture: the density scaled by
    // the detail value at its billboard point; fire's temperature
    // perturbed, its colour from the black-body table (or exact: the
    // budget's black-body table stage).
    auto shade_detailed = [&](size_t i, float Ds, const PixelRay& pr, int x, int y) {
      const float dv = detail_on_ray<float>(c.scene, *sp.detail, sp.detail_at, sp.p.x, sp.p.y, sp.p.z, sp.inv_r, pr.sx, pr.sy, c.time);
      FragmentIn f = fragment_in(Ds, pr);
      f.tau = sp.tau * detail_density_factor(*sp.detail, dv);
      vec3f base = sp.base;
      if (sp.fire) {
        const float kelvin = detail_temperature(*sp.detail, sp.kelvin, dv);
        const vec3f bb = opt.blackbody_table ? blackbody_table().lookup(kelvin) : vec3f(blackbody_rgb(double(kelvin)));
        base = vec3f(double(sp.albedo) * c.lighting.ambient) + (1.0f - sp.albedo) * float(c.lighting.emission_scale) * bb;
      }
      blend(i, pr, Method(f), x, y, base);
    };
    // `plain`: std::true_type where no budget switch is on, so the method's
    // switch branches fold away and a run of it has no control flow.
    auto evaluate = [&](float Ds, const PixelRay& pr, auto plain) {
      FragmentIn f = fragment_in(Ds, pr);
      if constexpr (decltype(plain)::value) f.exact_d = f.exact_centre = false;
      return Method(f);
    };
    const bool plain = !in.exact_d && !in.exact_centre;
    if (sp.detail && sp.rect) {
      for (int y = std::max(y0, sp.y0); y < std::min(y1, sp.y1); ++y)
        for (int x = sp.x0; x < sp.x1; ++x) shade_detailed(tg.T.index(x, y), c.dist(x, y), c.rays(x, y), x, y);
    } else if (sp.rect) {
      // Spans of a screen rectangle: a run of fragments evaluated, then
      // blended in order; both runs are loops without calls or branches,
      // which the compiler vectorises (blend_texel is the per-fragment
      // blend too).
      float ds[kSpan], alpha[kSpan], depth[kSpan], phase[kSpan];
      int discard[kSpan];
      for (int y = std::max(y0, sp.y0); y < std::min(y1, sp.y1); ++y) {
        const PixelRay* rrow = c.rays.row(y);
        const float* drow = c.dist.row(y);
        const size_t row = tg.T.index(0, y);
        for (int xa = sp.x0; xa < sp.x1; xa += kSpan) {
          const int n = std::min(kSpan, sp.x1 - xa);
          auto run = [&](auto plain_type) {
            for (int i = 0; i < n; ++i) {
              const FragmentOut f = evaluate(drow[xa + i], rrow[xa + i], plain_type);
              ds[i] = f.ds;
              alpha[i] = f.alpha;
              depth[i] = f.depth;
              discard[i] = f.discard;
            }
          };
          if (plain) run(std::true_type{});
          else run(std::false_type{});
          if (!fast_blend) {
            for (int i = 0; i < n; ++i)
              blend(row + size_t(xa + i), rrow[xa + i], FragmentOut{discard[i] != 0, ds[i], alpha[i], depth[i]}, xa + i, y, sp.base);
            continue;
          }
          const float* ph = phase;
          if (phase_plane) ph = phase_plane->row(y) + xa;
          else
            for (int i = 0; i < n; ++i) phase[i] = phase_of(rrow[xa + i]);
          const TexelPlanes::Run texels = tg.run(row + size_t(xa));
          // Lanes are independent texels: the vector loop's bits are the
          // scalar loop's.
#pragma omp simd
          for (int i = 0; i < n; ++i) blend_texel(texels, i, discard[i] == 0, alpha[i], depth[i], ph[i], sp.scatter, sp.base, false);
          // Counted apart, in the band's own registers: a reduction in the
          // blend loop kept its sum on the stack, and a run of a few
          // fragments (small splats) stalled on reloading it.
          int hits = 0;
          for (int i = 0; i < n; ++i) hits += (discard[i] == 0) & (alpha[i] != 0.0f);
          contributing += uint64_t(hits);
          fragments += uint64_t(n);
        }
      }
    } else {
      const SplatTris& st = c.tris[size_t(sp.tris)];
      for (int k = 0; k < st.n; ++k)
        raster_triangle(st.t[k][0], st.t[k][1], st.t[k][2], tg.width(), y0, y1, [&](const Fragment& fr) {
          const PixelRay& pr = c.rays(fr.x, fr.y);
          if (sp.detail) shade_detailed(tg.T.index(fr.x, fr.y), c.dist(fr.x, fr.y), pr, fr.x, fr.y);
          else blend(tg.T.index(fr.x, fr.y), pr, evaluate(c.dist(fr.x, fr.y), pr, std::false_type{}), fr.x, fr.y, sp.base);
        });
    }
  }
  out.fragments += fragments;
  out.contributing += contributing;
}

}  // namespace sbv
