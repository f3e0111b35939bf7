#include "trace/reference.h"

#include "shade/detail.h"

#include "scene/animation.h"
#include "shade/shade.h"
#include "trace/bounds.h"
#include "trace/embree_scene.h"
#include "trace/sphere_bins.h"
#include "util/error.h"
#include "util/plane.h"
#include "util/table.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

namespace sbv {

const std::vector<SphereSearchInfo>& sphere_searches() {
  static const std::vector<SphereSearchInfo> kSearches = {
      {"bins", "by projection: each pixel's rays test the particles whose projected disc reaches them (every camera ray leaves the eye)",
       SphereSearch::bins},
      {"bvh", "Embree's all-hit traversal of a BVH of the slightly inflated spheres", SphereSearch::bvh},
      {"all", "every particle on every ray that some particle's raster bounds cover (slow; a cross-check)", SphereSearch::all},
  };
  return kSearches;
}

SphereSearch sphere_search(const std::string& name) {
  if (const SphereSearchInfo* r = find_row(sphere_searches(), name)) return r->search;
  throw Error({"", "--spheres"}, "expected " + row_names(sphere_searches()) + "; got \"" + name + "\"");
}

const char* to_string(SphereSearch s) {
  for (const SphereSearchInfo& r : sphere_searches())
    if (r.search == s) return r.name;
  return "?";
}

const std::vector<FaultInfo>& faults() {
  static const std::vector<FaultInfo> kFaults = {
      {"world-then-camera", "particles placed by camera_from_world x world_from_node in double, each translation rounded at its own magnitude",
       Fault::world_then_camera},
      {"float-triangles", "each triangle candidate decided by Moller-Trumbore in float, as a float tracer decides", Fault::float_triangles},
      {"naive-discriminant", "half chords from r^2 - (|P|^2 - (P.v)^2), which cancels for grazing rays and small far spheres",
       Fault::naive_discriminant},
      {"ignore-zfar", "the far plane ignored: surfaces and particles beyond it shown", Fault::ignore_zfar},
      {"alpha-one-minus-t", "alpha as 1 - exp(-tau), which cancels for thin media", Fault::alpha_one_minus_t},
  };
  return kFaults;
}

const char* to_string(Fault f) {
  for (const FaultInfo& r : faults())
    if (r.fault == f) return r.name;
  return "none";
}

int checked_spp(int spp) {
  if (spp < 1 || spp > 16) throw Error({"", "--spp"}, "expected 1..16 samples per pixel side");
  return spp;
}

const char* const kReferenceChannels[] = {"R", "G", "B", "A", "distance", "tau", "transmittance", "hits",
                                          "blend.R", "blend.G", "blend.B", "distance.bound", "tau.bound", "A.bound"};
const int kReferenceChannelCount = 14;

namespace {

enum Ch { kR, kG, kB, kA, kDistance, kTau, kTransmittance, kHits, kBlendR, kBlendG, kBlendB, kDistanceBound, kTauBound, kABound };

// Per-thread buffers, sized once, reused for every ray.
struct Scratch {
  SphereBvh::Query query;
  SphereBins::Cells cells;
  std::vector<RaySegment> segs;
  IntegrateScratch integrate;
};

// Per-row counters, summed in row order afterwards (deterministic).
struct RowStats {
  uint64_t triangle_rays = 0, particle_rays = 0, skipped = 0, candidates = 0, segments = 0;
};

struct SampleResult {
  vec3 radiance{0.0};
  vec3 blend{0.0};
  double distance = inf;
  double tau = 0.0;
  double transmittance = 1.0;
  double alpha = 0.0;  // -expm1(-tau), not 1 - transmittance
  int hits = 0;
  // Forward error bounds (trace/bounds.h) of distance, tau and alpha.
  double distance_bound = 0.0, tau_bound = 0.0, alpha_bound = 0.0;
};

// A float channel that is a bound: rounded up, never down.
float bound_up(double b) {
  const float f = float(b);
  return double(f) < b ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
}

}  // namespace

ChannelImage render_reference(const Scene& scene, int camera, double t, int width, int height, const ReferenceOptions& opt,
                              ReferenceStats* stats_out, const std::function<void(double)>& progress) {
  const auto start = std::chrono::steady_clock::now();
  const View view = make_view(scene, camera, t, width, height);
  const Pose pose = scene_pose(scene, t);
  const Lighting lighting = scene_lighting(scene, t);
  ReferenceStats st;
  st.particles = particle_count(scene);

  // Build only what the scene needs.
  EmbreeDevice device;
  std::unique_ptr<TriangleBvh> tris;
  if (!scene.instances.empty()) {
    tris = std::make_unique<TriangleBvh>(device, scene, pose, view.eye,
                                         opt.fault == Fault::float_triangles ? TriangleTest::float_moller : TriangleTest::watertight);
    st.triangle_bvh = true;
    st.triangles = tris->triangles();
  }
  const std::vector<ViewParticle> particles = view_particles(
      scene, pose, view, &st.culled, opt.fault == Fault::world_then_camera ? Placement::world_then_camera : Placement::eye_relative);
  st.particles_in_view = particles.size();
  // What each ray reads of a particle, packed in one cache line; the black
  // body is evaluated once per fire particle (none without fire).
  struct alignas(64) Hot {
    vec3 p;
    double r, tau, albedo, g, distance;
  };
  std::vector<Hot> hot(particles.size());
  std::vector<vec3> emission;
  for (size_t i = 0; i < particles.size(); ++i) {
    const ViewParticle& p = particles[i];
    hot[i] = Hot{p.p, p.r, p.tau, p.albedo, p.g, p.distance};
    if (p.kind == ParticleKind::fire) {
      if (emission.empty()) emission.assign(particles.size(), vec3(0.0));
      emission[i] = particle_emission(lighting, p.kind, p.kelvin);
    }
  }
  const vec3 no_emission(0.0);
  const bool any_detail = std::any_of(particles.begin(), particles.end(), [](const ViewParticle& p) { return p.detail; });
  const int spp = std::max(1, opt.spp);
  // Where each particle's projection may fall: the bins, or the coverage of
  // the other searches.
  const SphereSearch search = particles.empty() ? SphereSearch::all : opt.spheres;
  std::unique_ptr<SphereBvh> spheres;
  std::unique_ptr<SphereBins> bins;
  std::vector<unsigned> all_ids;
  Plane<int> cover(search == SphereSearch::bins ? 0 : width + 1, search == SphereSearch::bins ? 0 : height, 0);
  if (search == SphereSearch::bins) {
    bins = std::make_unique<SphereBins>(view, particles, spp);
  } else {
    if (search == SphereSearch::bvh) {
      spheres = std::make_unique<SphereBvh>(device, particles);
      st.sphere_bvh = true;
    } else {
      all_ids.resize(particles.size());
      for (size_t i = 0; i < all_ids.size(); ++i) all_ids[i] = unsigned(i);
    }
    // Coverage: pixels some particle's projection may touch (difference
    // array over rows, then prefix sums). Rays elsewhere do no particle query.
    for (const ViewParticle& p : particles) {
      const PixelRect b = sphere_raster_bounds(view, p.p, p.r);
      for (int y = b.y0; y < b.y1; ++y) {
        cover(b.x0, y) += 1;
        cover(b.x1, y) -= 1;
      }
    }
    for (int y = 0; y < height; ++y)
      for (int x = 1; x <= width; ++x) cover(x, y) += cover(x - 1, y);
  }

  const mat3 world_from_camera3(view.world_from_camera);
  const bool naive = opt.fault == Fault::naive_discriminant;

  // A pixel's candidate particles: a list (bins, all), or Embree's query per
  // ray (bvh); none where no projection covers the pixel.
  struct Candidates {
    const unsigned* ids = nullptr;
    size_t n = 0;
    bool query = false;
    bool any() const { return query || n > 0; }
  };

  // One camera ray: direction v (camera space, unit).
  auto trace = [&](const vec3& v, const Candidates& cand, Scratch& sc, RowStats& rs) {
    SampleResult out;
    const vec3 dir_world = world_from_camera3 * v;
    vec3 background(0.0);
    // The near and far planes clip surfaces and particles alike
    // (docs/design.md, "Conventions"): nothing in front of view depth znear
    // or beyond zfar shows or occludes, as in a GL renderer.
    const double t_near = view.znear / -v.z,
                 t_far = std::isfinite(view.zfar) && opt.fault != Fault::ignore_zfar ? view.zfar / -v.z : inf;
    if (tris) {
      ++rs.triangle_rays;
      NearestSurface hit;
      const bool surface = tris->intersect(dir_world, t_near, t_far, &hit);
      out.distance_bound = hit.t_bound;  // inf where a nearer decision could flip, also on a miss
      if (surface) {
        out.distance = hit.t;
        const MeshInstance& inst = scene.instances[hit.instance];
        const Mesh& mesh = scene.meshes[inst.mesh];
        const vec3 base = surface_base_color(scene, mesh, &mesh.indices[3 * size_t(hit.triangle)], hit.b1, hit.b2);
        background = shade_surface(lighting, base, hit.normal, dir_world);
      }
    }
    const double t_end = std::min(out.distance, t_far);
    // Errors of the clip points: the near plane's and the far plane's
    // distance (a division and the direction's rounding), the surface's.
    const double near_err = 8 * bound::kEps * t_near,
                 end_err = out.distance <= t_far ? out.distance_bound : 8 * bound::kEps * t_far;
    double tau_bound = 0.0;
    sc.segs.clear();
    if (cand.any()) {
      ++rs.particle_rays;
      const double cos_theta = phase_cosine(lighting, dir_world);
      double phase_g = std::nan(""), phase = 0.0;
      auto consider = [&](unsigned id) {
        const Hot& p = hot[id];
        const SphereChord ch = naive ? ray_sphere_chord_naive(p.p, p.r, v) : ray_sphere_chord(p.p, p.r, v);
        const ViewParticle& vp = particles[id];
        const double tau_max = vp.detail ? p.tau * (1.0 + std::abs(vp.detail->amplitude)) : p.tau;
        if (!ch.hit) {
          tau_bound += near_miss_bound(p.p, p.r, v, tau_max);  // a chord the exact ray may have
          return;
        }
        const ChordPiece piece = clip_chord(ch, t_near, t_end);
        const ChordBound cb = chord_bound(p.p, p.r, ch);
        if (!(piece.length > 0.0)) {
          // Clipped away: the exact chord may still reach past the clip points.
          const double reach = std::min(ch.tc + ch.w + cb.ends, t_end + end_err) - std::max(ch.tc - ch.w - cb.ends, t_near - near_err);
          if (reach > 0.0) tau_bound += tau_max * reach;
          return;
        }
        RaySegment s;
        s.a = piece.a;
        s.b = piece.b;
        s.tau = p.tau;
        s.r = p.r;
        s.chord = ch;
        const vec3* emitted = emission.empty() ? &no_emission : &emission[id];
        vec3 detail_emission;
        if (any_detail && vp.detail) {
          // The detail texture at the ray's billboard point (shade/detail.h,
          // in double): the density scaled, fire's temperature perturbed
          // and its colour exact.
          const double dv = detail_on_view_ray(scene, vp, v, t);
          s.tau *= detail_density_factor(*vp.detail, dv);
          if (vp.kind == ParticleKind::fire) {
            detail_emission = particle_emission(lighting, vp.kind, detail_temperature(*vp.detail, vp.kelvin, dv));
            emitted = &detail_emission;
          }
        }
        s.depth = optical_depth(opt.density, s.tau, p.r, ch, s.a, s.b);
        tau_bound += piece_depth_bound(opt.density, tau_max, p.r, ch, cb, piece, s.depth, near_err, end_err);
        if (p.g != phase_g) {  // one phase evaluation per ray and g
          phase_g = p.g;
          phase = phase_cornette_shanks(cos_theta, p.g);
        }
        s.source = particle_source_from_phase(lighting, p.albedo, phase, *emitted);
        s.sort_key = p.distance;
        s.id = int(id);
        sc.segs.push_back(s);
      };
      if (cand.query) {
        spheres->candidates(v, t_end, &sc.query);
        rs.candidates += sc.query.ids.size();
        for (unsigned id : sc.query.ids) consider(id);
      } else {
        rs.candidates += cand.n;
        for (size_t k = 0; k < cand.n; ++k) consider(cand.ids[k]);
      }
    } else if (!particles.empty()) {
      ++rs.skipped;
    }
    rs.segments += sc.segs.size();
    out.hits = int(sc.segs.size());
    const RayIntegral exact = integrate_exact(sc.segs, opt.density, &sc.integrate);
    out.radiance = exact.radiance + exact.transmittance * background;
    out.tau = exact.tau;
    out.transmittance = exact.transmittance;
    out.alpha = opt.fault == Fault::alpha_one_minus_t ? 1.0 - std::exp(-exact.tau) : exact.alpha;
    // The sum's own rounding; alpha moves by e^{-tau} per unit of tau at
    // most e^{-(tau - bound)}.
    out.tau_bound = tau_bound + 2.0 * double(sc.segs.size() + 1) * bound::kEps * exact.tau;
    out.alpha_bound = std::min(1.0, std::exp(-std::max(0.0, exact.tau - out.tau_bound)) * out.tau_bound + 2 * bound::kEps * exact.alpha);
    // A surface decision too close to call leaves what it occludes open.
    if (!std::isfinite(out.distance_bound)) out.tau_bound = out.alpha_bound = inf;
    if (opt.blend) {
      const RayIntegral blend = blend_sorted(sc.segs, &sc.integrate);
      out.blend = blend.radiance + blend.transmittance * background;
    }
    return out;
  };

  // One pixel: the centre ray gives distance and hits; samples average the rest.
  auto shade_pixel = [&](int x, int y, const Candidates& cand, Scratch& sc, RowStats& rs, float* px) {
    const SampleResult centre = trace(camera_ray_direction(view, x + 0.5, y + 0.5), cand, sc, rs);
    SampleResult sum;
    if (spp == 1) {
      sum = centre;
    } else {
      sum.transmittance = 0.0;
      for (int sy = 0; sy < spp; ++sy)
        for (int sx = 0; sx < spp; ++sx) {
          const SampleResult s = trace(camera_ray_direction(view, x + (sx + 0.5) / spp, y + (sy + 0.5) / spp), cand, sc, rs);
          sum.radiance += s.radiance;
          sum.blend += s.blend;
          sum.tau += s.tau;
          sum.transmittance += s.transmittance;
          sum.alpha += s.alpha;
          sum.tau_bound += s.tau_bound;
          sum.alpha_bound += s.alpha_bound;
        }
      const double n = double(spp) * spp;
      sum.radiance /= n;
      sum.blend /= n;
      sum.tau /= n;
      sum.transmittance /= n;
      sum.alpha /= n;
      // A mean is off by at most the mean of its terms' bounds, plus its rounding.
      sum.tau_bound = sum.tau_bound / n + 2 * n * bound::kEps * sum.tau;
      sum.alpha_bound = sum.alpha_bound / n + 2 * n * bound::kEps * sum.alpha;
    }
    px[kR] = float(sum.radiance.x);
    px[kG] = float(sum.radiance.y);
    px[kB] = float(sum.radiance.z);
    px[kA] = float(sum.alpha);
    px[kDistance] = float(centre.distance);
    px[kTau] = float(sum.tau);
    px[kTransmittance] = float(sum.transmittance);
    px[kHits] = float(centre.hits);
    px[kBlendR] = float(sum.blend.x);
    px[kBlendG] = float(sum.blend.y);
    px[kBlendB] = float(sum.blend.z);
    px[kDistanceBound] = bound_up(centre.distance_bound);
    px[kTauBound] = bound_up(sum.tau_bound);
    px[kABound] = bound_up(sum.alpha_bound);
  };

  ChannelImage img;
  img.width = width;
  img.height = height;
  img.names.assign(kReferenceChannels, kReferenceChannels + kReferenceChannelCount);
  img.data.assign(size_t(width) * size_t(height) * size_t(kReferenceChannelCount), 0.0f);
  std::vector<RowStats> row_stats(static_cast<size_t>(height));
  tbb::enumerable_thread_specific<Scratch> scratch([&] {
    Scratch s;
    if (spheres) s.query = spheres->query();
    s.segs.reserve(64);
    return s;
  });
  std::atomic<int> rows_done{0};
  const int bands = (height + kSphereBinRows - 1) / kSphereBinRows;
  tbb::parallel_for(tbb::blocked_range<int>(0, bands, 1), [&](const tbb::blocked_range<int>& range) {
    Scratch& sc = scratch.local();
    for (int k = range.begin(); k != range.end(); ++k) {
      if (bins) bins->fill(k, &sc.cells);
      const int y_end = std::min(height, (k + 1) * kSphereBinRows);
      for (int y = k * kSphereBinRows; y < y_end; ++y) {
        RowStats& rs = row_stats[size_t(y)];
        for (int x = 0; x < width; ++x) {
          Candidates cand;
          if (bins) {
            const SphereBins::Span c = sc.cells.at(x, y);
            cand.ids = c.ids;
            cand.n = c.n;
          } else if (cover(x, y) > 0) {
            cand.query = spheres != nullptr;
            cand.ids = all_ids.data();
            cand.n = spheres ? 0 : all_ids.size();
          }
          shade_pixel(x, y, cand, sc, rs, &img.data[(size_t(y) * size_t(width) + size_t(x)) * size_t(kReferenceChannelCount)]);
        }
        const int done = ++rows_done;
        if (progress && (done % 32 == 0 || done == height)) progress(double(done) / height);
      }
    }
  });
  device.check("tracing");
  for (const RowStats& rs : row_stats) {
    st.triangle_rays += rs.triangle_rays;
    st.particle_rays += rs.particle_rays;
    st.skipped_rays += rs.skipped;
    st.candidates += rs.candidates;
    st.segments += rs.segments;
  }
  st.rays = uint64_t(width) * uint64_t(height) * uint64_t(spp == 1 ? 1 : spp * spp + 1);
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stats_out) *stats_out = st;
  return img;
}

}  // namespace sbv
