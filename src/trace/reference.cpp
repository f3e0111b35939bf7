#include <sbv/trace/reference.h>

#include <sbv/shade/detail.h>

#include <sbv/scene/animation.h>
#include <sbv/shade/shade.h>
#include <sbv/trace/bounds.h>
#include <sbv/trace/embree_scene.h>
#include <sbv/trace/sphere_bins.h>
#include <sbv/util/error.h>
#include <sbv/util/plane.h>
#include <sbv/util/table.h>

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
  throw Error({"", "spheres"}, "expected " + row_names(sphere_searches()) + "; got \"" + name + "\"");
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
  if (spp < 1 || spp > 16) throw Error({"", "spp"}, "expected 1..16 samples per pixel side");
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

namespace {

// A pixel's candidate particles: a list (bins, all), or Embree's query per
// ray (bvh); none where no projection covers the pixel.
struct Candidates {
  const unsigned* ids = nullptr;
  size_t n = 0;
  bool query = false;
  bool any() const { return query || n > 0; }
};

// What each ray reads of a particle, packed in one cache line.
struct alignas(64) Hot {
  vec3 p;
  double r, tau, albedo, g, distance;
};

// One ray's clip points and the state its particles share.
struct RayClip {
  double t_near = 0, t_far = inf, t_end = inf;
  double near_err = 0, end_err = 0;  // the clip points' errors
};

// The exact reference of one view, as named stages (the way Embree's
// tutorials split setup, renderPixel and the tile loop): the view, the
// surfaces, the particles packed for the rays, the sphere search; then per
// ray the surface, the particle segments, their integral; per pixel the
// samples; and the loop over bands of rows.
class ReferenceTracer {
 public:
  ReferenceTracer(const Scene& scene, int camera, double t, int width, int height, const ReferenceOptions& opt)
      : scene_(scene), t_(t), width_(width), height_(height), opt_(opt), spp_(std::max(1, opt.spp)),
        view_(make_view(scene, camera, t, width, height)), pose_(scene_pose(scene, t)), lighting_(scene_lighting(scene, t)),
        world_from_camera3_(view_.world_from_camera), naive_(opt.fault == Fault::naive_discriminant) {
    st_.particles = particle_count(scene);
    build_surfaces();
    pack_particles();
    build_sphere_search();
  }

  ChannelImage render(ReferenceStats* stats_out, const std::function<void(double)>& progress);

 private:
  void build_surfaces();
  void pack_particles();
  void build_sphere_search();
  RayClip clip_ray(const vec3& v) const;
  vec3 trace_surface(const vec3& dir_world, const RayClip& clip, SampleResult* out, RowStats& rs) const;
  double gather_segments(const vec3& v, const vec3& dir_world, const RayClip& clip, const Candidates& cand, Scratch& sc,
                         RowStats& rs) const;
  void add_segment(unsigned id, const vec3& v, const RayClip& clip, double cos_theta, Scratch& sc, double* phase_g, double* phase,
                   double* tau_bound) const;
  SampleResult trace(const vec3& v, const Candidates& cand, Scratch& sc, RowStats& rs) const;
  void shade_pixel(int x, int y, const Candidates& cand, Scratch& sc, RowStats& rs, float* px) const;
  Candidates candidates_at(int x, int y, const SphereBins::Cells& cells) const;

  const Scene& scene_;
  const double t_;
  const int width_, height_;
  const ReferenceOptions& opt_;
  const int spp_;
  const View view_;
  const Pose pose_;
  const Lighting lighting_;
  const mat3 world_from_camera3_;
  const bool naive_;
  ReferenceStats st_;
  EmbreeDevice device_;
  std::unique_ptr<TriangleBvh> tris_;
  std::vector<ViewParticle> particles_;
  std::vector<Hot> hot_;
  std::vector<vec3> emission_;  // per fire particle's black body; empty without fire
  const vec3 no_emission_{0.0};
  bool any_detail_ = false;
  std::unique_ptr<SphereBvh> spheres_;
  std::unique_ptr<SphereBins> bins_;
  std::vector<unsigned> all_ids_;
  Plane<int> cover_;
};

// The surfaces: a triangle BVH only where the scene has instances.
void ReferenceTracer::build_surfaces() {
  if (scene_.instances.empty()) return;
  tris_ = std::make_unique<TriangleBvh>(device_, scene_, pose_, view_.eye,
                                        opt_.fault == Fault::float_triangles ? TriangleTest::float_moller : TriangleTest::watertight);
  st_.triangle_bvh = true;
  st_.triangles = tris_->triangles();
}

// The particles in view, packed for the rays; the black body is evaluated
// once per fire particle (none without fire).
void ReferenceTracer::pack_particles() {
  particles_ = view_particles(scene_, pose_, view_, &st_.culled,
                              opt_.fault == Fault::world_then_camera ? Placement::world_then_camera : Placement::eye_relative);
  st_.particles_in_view = particles_.size();
  hot_.resize(particles_.size());
  for (size_t i = 0; i < particles_.size(); ++i) {
    const ViewParticle& p = particles_[i];
    hot_[i] = Hot{p.p, p.r, p.tau, p.albedo, p.g, p.distance};
    if (p.kind == ParticleKind::fire) {
      if (emission_.empty()) emission_.assign(particles_.size(), vec3(0.0));
      emission_[i] = particle_emission(lighting_, p.kind, p.kelvin);
    }
  }
  any_detail_ = std::any_of(particles_.begin(), particles_.end(), [](const ViewParticle& p) { return p.detail; });
}

// Where each particle's projection may fall: the bins, or the coverage of
// the other searches (a difference array over rows, then prefix sums; rays
// elsewhere do no particle query).
void ReferenceTracer::build_sphere_search() {
  const SphereSearch search = particles_.empty() ? SphereSearch::all : opt_.spheres;
  if (search == SphereSearch::bins) {
    bins_ = std::make_unique<SphereBins>(view_, particles_, spp_);
    return;
  }
  cover_ = Plane<int>(width_ + 1, height_, 0);
  if (search == SphereSearch::bvh) {
    spheres_ = std::make_unique<SphereBvh>(device_, particles_);
    st_.sphere_bvh = true;
  } else {
    all_ids_.resize(particles_.size());
    for (size_t i = 0; i < all_ids_.size(); ++i) all_ids_[i] = unsigned(i);
  }
  for (const ViewParticle& p : particles_) {
    const PixelRect b = sphere_raster_bounds(view_, p.p, p.r);
    for (int y = b.y0; y < b.y1; ++y) {
      cover_(b.x0, y) += 1;
      cover_(b.x1, y) -= 1;
    }
  }
  for (int y = 0; y < height_; ++y)
    for (int x = 1; x <= width_; ++x) cover_(x, y) += cover_(x - 1, y);
}

// The near and far planes clip surfaces and particles alike
// (docs/design.md, "Conventions"): nothing in front of view depth znear or
// beyond zfar shows or occludes, as in a GL renderer.
RayClip ReferenceTracer::clip_ray(const vec3& v) const {
  RayClip c;
  c.t_near = view_.znear / -v.z;
  c.t_far = std::isfinite(view_.zfar) && opt_.fault != Fault::ignore_zfar ? view_.zfar / -v.z : inf;
  return c;
}

// The nearest surface and its shading (black where none); sets the ray's
// distance and its bound, and the end of the particles' interval with the
// clip points' errors: the near plane's and the far plane's distance (a
// division and the direction's rounding), the surface's.
vec3 ReferenceTracer::trace_surface(const vec3& dir_world, const RayClip& clip, SampleResult* out, RowStats& rs) const {
  vec3 background(0.0);
  if (tris_) {
    ++rs.triangle_rays;
    NearestSurface hit;
    const bool surface = tris_->intersect(dir_world, clip.t_near, clip.t_far, &hit);
    out->distance_bound = hit.t_bound;  // inf where a nearer decision could flip, also on a miss
    if (surface) {
      out->distance = hit.t;
      const MeshInstance& inst = scene_.instances[hit.instance];
      const Mesh& mesh = scene_.meshes[inst.mesh];
      const vec3 base = surface_base_color(scene_, mesh, &mesh.indices[3 * size_t(hit.triangle)], hit.b1, hit.b2);
      background = shade_surface(lighting_, base, hit.normal, dir_world);
    }
  }
  return background;
}

// One candidate particle on the ray: its clipped chord as a segment, or
// what the exact ray may still see of it added to the tau bound.
void ReferenceTracer::add_segment(unsigned id, const vec3& v, const RayClip& clip, double cos_theta, Scratch& sc, double* phase_g,
                                  double* phase, double* tau_bound) const {
  const Hot& p = hot_[id];
  const SphereChord ch = naive_ ? ray_sphere_chord_naive(p.p, p.r, v) : ray_sphere_chord(p.p, p.r, v);
  const ViewParticle& vp = particles_[id];
  const double tau_max = vp.detail ? p.tau * (1.0 + std::abs(vp.detail->amplitude)) : p.tau;
  if (!ch.hit) {
    *tau_bound += near_miss_bound(p.p, p.r, v, tau_max);  // a chord the exact ray may have
    return;
  }
  const ChordPiece piece = clip_chord(ch, clip.t_near, clip.t_end);
  const ChordBound cb = chord_bound(p.p, p.r, ch);
  if (!(piece.length > 0.0)) {
    // Clipped away: the exact chord may still reach past the clip points.
    const double reach =
        std::min(ch.tc + ch.w + cb.ends, clip.t_end + clip.end_err) - std::max(ch.tc - ch.w - cb.ends, clip.t_near - clip.near_err);
    if (reach > 0.0) *tau_bound += tau_max * reach;
    return;
  }
  RaySegment s;
  s.a = piece.a;
  s.b = piece.b;
  s.tau = p.tau;
  s.r = p.r;
  s.chord = ch;
  const vec3* emitted = emission_.empty() ? &no_emission_ : &emission_[id];
  vec3 detail_emission;
  if (any_detail_ && vp.detail) {
    // The detail texture at the ray's billboard point (shade/detail.h, in
    // double): the density scaled, fire's temperature perturbed and its
    // colour exact.
    const double dv = detail_on_view_ray(scene_, vp, v, t_);
    s.tau *= detail_density_factor(*vp.detail, dv);
    if (vp.kind == ParticleKind::fire) {
      detail_emission = particle_emission(lighting_, vp.kind, detail_temperature(*vp.detail, vp.kelvin, dv));
      emitted = &detail_emission;
    }
  }
  s.depth = optical_depth(opt_.density, s.tau, p.r, ch, s.a, s.b);
  *tau_bound += piece_depth_bound(opt_.density, tau_max, p.r, ch, cb, piece, s.depth, clip.near_err, clip.end_err);
  if (p.g != *phase_g) {  // one phase evaluation per ray and g
    *phase_g = p.g;
    *phase = phase_cornette_shanks(cos_theta, p.g);
  }
  s.source = particle_source_from_phase(lighting_, p.albedo, *phase, *emitted);
  s.sort_key = p.distance;
  s.id = int(id);
  sc.segs.push_back(s);
}

// The ray's particle segments (into sc.segs); returns their tau bound.
double ReferenceTracer::gather_segments(const vec3& v, const vec3& dir_world, const RayClip& clip, const Candidates& cand, Scratch& sc,
                                        RowStats& rs) const {
  double tau_bound = 0.0;
  sc.segs.clear();
  if (cand.any()) {
    ++rs.particle_rays;
    const double cos_theta = phase_cosine(lighting_, dir_world);
    double phase_g = std::nan(""), phase = 0.0;
    if (cand.query) {
      spheres_->candidates(v, clip.t_end, &sc.query);
      rs.candidates += sc.query.ids.size();
      for (unsigned id : sc.query.ids) add_segment(id, v, clip, cos_theta, sc, &phase_g, &phase, &tau_bound);
    } else {
      rs.candidates += cand.n;
      for (size_t k = 0; k < cand.n; ++k) add_segment(cand.ids[k], v, clip, cos_theta, sc, &phase_g, &phase, &tau_bound);
    }
  } else if (!particles_.empty()) {
    ++rs.skipped;
  }
  rs.segments += sc.segs.size();
  return tau_bound;
}

// One camera ray, direction v (camera space, unit): the surface, the
// particles in front of it, their exact integral and its bounds.
SampleResult ReferenceTracer::trace(const vec3& v, const Candidates& cand, Scratch& sc, RowStats& rs) const {
  SampleResult out;
  const vec3 dir_world = world_from_camera3_ * v;
  RayClip clip = clip_ray(v);
  const vec3 background = trace_surface(dir_world, clip, &out, rs);
  clip.t_end = std::min(out.distance, clip.t_far);
  clip.near_err = 8 * bound::kEps * clip.t_near;
  clip.end_err = out.distance <= clip.t_far ? out.distance_bound : 8 * bound::kEps * clip.t_far;
  const double tau_bound = gather_segments(v, dir_world, clip, cand, sc, rs);
  out.hits = int(sc.segs.size());
  const RayIntegral exact = integrate_exact(sc.segs, opt_.density, &sc.integrate);
  out.radiance = exact.radiance + exact.transmittance * background;
  out.tau = exact.tau;
  out.transmittance = exact.transmittance;
  out.alpha = opt_.fault == Fault::alpha_one_minus_t ? 1.0 - std::exp(-exact.tau) : exact.alpha;
  // The sum's own rounding; alpha moves by e^{-tau} per unit of tau at
  // most e^{-(tau - bound)}.
  out.tau_bound = tau_bound + 2.0 * double(sc.segs.size() + 1) * bound::kEps * exact.tau;
  out.alpha_bound = std::min(1.0, std::exp(-std::max(0.0, exact.tau - out.tau_bound)) * out.tau_bound + 2 * bound::kEps * exact.alpha);
  // A surface decision too close to call leaves what it occludes open.
  if (!std::isfinite(out.distance_bound)) out.tau_bound = out.alpha_bound = inf;
  if (opt_.blend) {
    const RayIntegral blend = blend_sorted(sc.segs, &sc.integrate);
    out.blend = blend.radiance + blend.transmittance * background;
  }
  return out;
}

// The mean of spp x spp stratified samples; a mean is off by at most the
// mean of its terms' bounds, plus its rounding.
template <class Sample>
SampleResult sample_mean(int spp, const Sample& sample) {
  SampleResult sum;
  sum.transmittance = 0.0;
  for (int sy = 0; sy < spp; ++sy)
    for (int sx = 0; sx < spp; ++sx) {
      const SampleResult s = sample(sx, sy);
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
  sum.tau_bound = sum.tau_bound / n + 2 * n * bound::kEps * sum.tau;
  sum.alpha_bound = sum.alpha_bound / n + 2 * n * bound::kEps * sum.alpha;
  return sum;
}

// One pixel: the centre ray gives distance and hits; samples average the rest.
void ReferenceTracer::shade_pixel(int x, int y, const Candidates& cand, Scratch& sc, RowStats& rs, float* px) const {
  const SampleResult centre = trace(camera_ray_direction(view_, x + 0.5, y + 0.5), cand, sc, rs);
  const SampleResult sum = spp_ == 1 ? centre : sample_mean(spp_, [&](int sx, int sy) {
    return trace(camera_ray_direction(view_, x + (sx + 0.5) / spp_, y + (sy + 0.5) / spp_), cand, sc, rs);
  });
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
}

Candidates ReferenceTracer::candidates_at(int x, int y, const SphereBins::Cells& cells) const {
  Candidates cand;
  if (bins_) {
    const SphereBins::Span c = cells.at(x, y);
    cand.ids = c.ids;
    cand.n = c.n;
  } else if (cover_(x, y) > 0) {
    cand.query = spheres_ != nullptr;
    cand.ids = all_ids_.data();
    cand.n = spheres_ ? 0 : all_ids_.size();
  }
  return cand;
}

// The tile loop: bands of kSphereBinRows rows in parallel, each filling its
// bins once; per-row counters summed in row order (deterministic).
ChannelImage ReferenceTracer::render(ReferenceStats* stats_out, const std::function<void(double)>& progress) {
  ChannelImage img;
  img.width = width_;
  img.height = height_;
  img.names.assign(kReferenceChannels, kReferenceChannels + kReferenceChannelCount);
  img.data.assign(size_t(width_) * size_t(height_) * size_t(kReferenceChannelCount), 0.0f);
  std::vector<RowStats> row_stats(static_cast<size_t>(height_));
  tbb::enumerable_thread_specific<Scratch> scratch([&] {
    Scratch s;
    if (spheres_) s.query = spheres_->query();
    s.segs.reserve(64);
    return s;
  });
  std::atomic<int> rows_done{0};
  const int bands = (height_ + kSphereBinRows - 1) / kSphereBinRows;
  tbb::parallel_for(tbb::blocked_range<int>(0, bands, 1), [&](const tbb::blocked_range<int>& range) {
    Scratch& sc = scratch.local();
    for (int k = range.begin(); k != range.end(); ++k) {
      if (bins_) bins_->fill(k, &sc.cells);
      for (int y = k * kSphereBinRows; y < std::min(height_, (k + 1) * kSphereBinRows); ++y) {
        for (int x = 0; x < width_; ++x)
          shade_pixel(x, y, candidates_at(x, y, sc.cells), sc, row_stats[size_t(y)],
                      &img.data[(size_t(y) * size_t(width_) + size_t(x)) * size_t(kReferenceChannelCount)]);
        const int done = ++rows_done;
        if (progress && (done % 32 == 0 || done == height_)) progress(double(done) / height_);
      }
    }
  });
  device_.check("tracing");
  for (const RowStats& rs : row_stats) {
    st_.triangle_rays += rs.triangle_rays;
    st_.particle_rays += rs.particle_rays;
    st_.skipped_rays += rs.skipped;
    st_.candidates += rs.candidates;
    st_.segments += rs.segments;
  }
  st_.rays = uint64_t(width_) * uint64_t(height_) * uint64_t(spp_ == 1 ? 1 : spp_ * spp_ + 1);
  if (stats_out) *stats_out = st_;
  return img;
}

}  // namespace

ChannelImage render_reference(const Scene& scene, int camera, double t, int width, int height, const ReferenceOptions& opt,
                              ReferenceStats* stats_out, const std::function<void(double)>& progress) {
  const auto start = std::chrono::steady_clock::now();
  ReferenceTracer tracer(scene, camera, t, width, height, opt);
  ReferenceStats st;
  ChannelImage img = tracer.render(&st, progress);
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stats_out) *stats_out = st;
  return img;
}

}  // namespace sbv
