#include <sbv/splat/splat.h>

#include <sbv/scene/animation.h>
#include <sbv/splat/frame.h>
#include <sbv/shade/shade.h>
#include <sbv/splat/passes.h>
#include <sbv/splat/raster.h>
#include <sbv/util/parallel.h>
#include <sbv/util/plane.h>
#include <sbv/util/radix_sort.h>
#include <sbv/util/error.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <type_traits>

namespace sbv {

TargetSize particle_target_size(int width, int height, int scale) { return {(width + scale - 1) / scale, (height + scale - 1) / scale}; }

float round_to_half(float x) {
  if (!std::isfinite(x)) return x;
  uint32_t u;
  std::memcpy(&u, &x, 4);
  const uint32_t sign = u & 0x80000000u;
  float a = std::fabs(x);
  if (a >= 65520.0f) return sign ? -inf : inf;  // beyond the largest half
  if (a < 6.103515625e-05f) {                     // subnormal halves: step 2^-24
    const float q = std::nearbyint(a * 16777216.0f) / 16777216.0f;
    return sign ? -q : q;
  }
  std::memcpy(&u, &a, 4);
  // Keep 10 mantissa bits, round to nearest even.
  const uint32_t lsb = (u >> 13) & 1u;
  u = (u + 0x0FFFu + lsb) & ~0x1FFFu;
  float r;
  std::memcpy(&r, &u, 4);
  return sign ? -r : r;
}

namespace {

constexpr int kBand = 16;  // rows per parallel task

// ---- 1. opaque pass ----------------------------------------------------

struct RasterTri {
  vec2 p[3];       // raster coordinates
  int instance;
  int triangle;
  int row0, row1;  // rows it may cover
};

struct Opaque {
  Plane<float> distance;  // per output pixel, +inf where no surface
  Plane<vec3f> rgb;
};

// The nearest triangle at a pixel: its plane distance and barycentrics.
using Winner = SurfaceHit;

struct FragmentCount {
  uint64_t n = 0;
  FragmentCount& operator+=(const FragmentCount& o) {
    n += o.n;
    return *this;
  }
};

// Vertex stage: camera-space positions, near clipping, projection.
std::vector<RasterTri> project_triangles(const Scene& scene, const View& view, const std::vector<mat4>& world,
                                         std::vector<std::vector<vec3>>& cam, SplatStats* st) {
  std::vector<RasterTri> tris;
  cam.resize(scene.instances.size());
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Mesh& mesh = scene.meshes[scene.instances[i].mesh];
    const mat4 m = view.camera_from_world * world[scene.instances[i].node];
    cam[i].resize(mesh.positions.size());
    for (size_t k = 0; k < mesh.positions.size(); ++k) cam[i][k] = transform_point(m, vec3(mesh.positions[k]));
    for (size_t t = 0; t < triangle_count(mesh); ++t) {
      ++st->triangles;
      ClipVertex in[3], clipped[4];
      for (int c = 0; c < 3; ++c) in[c].p = cam[i][mesh.indices[3 * t + size_t(c)]];
      const int n = clip_near(in, 3, view.znear, clipped);
      if (n < 3) continue;
      vec2 r[4];
      for (int c = 0; c < n; ++c) r[c] = camera_to_raster(view, clipped[c].p);
      for (int c = 1; c + 1 < n; ++c) {  // fan
        RasterTri rt{{r[0], r[c], r[c + 1]}, int(i), int(t), 0, 0};
        const double ylo = std::min({rt.p[0].y, rt.p[1].y, rt.p[2].y}), yhi = std::max({rt.p[0].y, rt.p[1].y, rt.p[2].y});
        if (yhi < 0 || ylo > view.height) continue;
        rt.row0 = int(std::max(0.0, std::floor(ylo - 1)));
        rt.row1 = int(std::min(double(view.height), std::ceil(yhi + 1)));
        tris.push_back(rt);
      }
    }
  }
  return tris;
}

// Fragment stage, in bands of rows: depth test on the exact distance to
// the triangle's plane along the pixel ray; the nearest triangle wins
// (ties: the first submitted).
void depth_test(const Scene& scene, const View& view, const std::vector<RasterTri>& tris,
                const std::vector<std::vector<vec3>>& cam, SplatStats* st, Plane<Winner>& win) {
  win.reset(view.width, view.height);
  st->opaque_fragments += parallel_rows<FragmentCount>(view.height, kBand, [&](int y0, int y1, FragmentCount& frags) {
    for (const RasterTri& rt : tris) {
      if (rt.row1 <= y0 || rt.row0 >= y1) continue;
      const Mesh& mesh = scene.meshes[scene.instances[rt.instance].mesh];
      const uint32_t* idx = &mesh.indices[3 * size_t(rt.triangle)];
      const vec3 p0 = cam[rt.instance][idx[0]];
      const vec3 e1 = cam[rt.instance][idx[1]] - p0, e2 = cam[rt.instance][idx[2]] - p0;
      raster_triangle(rt.p[0], rt.p[1], rt.p[2], view.width, y0, y1, [&](const Fragment& f) {
        ++frags.n;
        const TriangleHit h = ray_triangle(-p0, camera_ray_direction(view, f.x + 0.5, f.y + 0.5), e1, e2);
        if (h.det == 0.0) return;
        Winner& w = win(f.x, f.y);
        if (!(h.t > 0.0) || !(h.t < w.depth)) return;
        w = Winner{rt.instance, rt.triangle, h.b1, h.b2, h.t};
      });
    }
  }).n;
}

// Deferred shading of the winners with the shared module, and their
// distances.
void shade_surfaces(const Scene& scene, const View& view, const std::vector<mat4>& world, const Lighting& lighting,
                    const Plane<Winner>& win, bool distance_half, Opaque& out) {
  out.distance.reset(view.width, view.height, float(inf));
  for (size_t i = 0; i < win.data.size(); ++i)
    if (win.data[i].instance >= 0) out.distance.data[i] = distance_half ? round_to_half(float(win.data[i].depth)) : float(win.data[i].depth);
  shade_surface_hits(scene, view, world, lighting, win, out.rgb);
}

// What the opaque pass keeps between frames.
struct OpaqueScratch {
  std::vector<std::vector<vec3>> cam;  // camera-space vertices per instance
  Plane<Winner> winners;
  bool empty = false;  // the output holds the empty scene's planes (inf, black) already
};

void opaque_pass(const Scene& scene, const View& view, const std::vector<mat4>& world, const Lighting& lighting,
                 bool distance_half, SplatStats* st, OpaqueScratch& scratch, Opaque& out) {
  if (scene.instances.empty()) {
    // No meshes: no distance, black; kept from the last such frame.
    if (!scratch.empty || out.distance.width != view.width || out.distance.height != view.height) {
      out.distance.reset(view.width, view.height, float(inf));
      out.rgb.reset(view.width, view.height, vec3f(0.0f));
      scratch.empty = true;
    }
    return;
  }
  scratch.empty = false;
  st->opaque_pass = true;
  const std::vector<RasterTri> tris = project_triangles(scene, view, world, scratch.cam, st);
  depth_test(scene, view, tris, scratch.cam, st, scratch.winners);
  shade_surfaces(scene, view, world, lighting, scratch.winners, distance_half, out);
}

// ---- 2. the particle target ---------------------------------------------

constexpr int kTile = 8;  // tiles of the target for culling particles behind surfaces

struct ParticleTarget {
  TexelPlanes texels;
  Plane<float> dist;      // the distance map at the target: per texel, the nearest surface it covers
  Plane<float> tile_max;  // the farthest surface in each kTile x kTile tile
};

// The farthest surface in each tile of the target's distance map.
void tile_maxima(ParticleTarget& tg) {
  const int w = tg.dist.width, h = tg.dist.height;
  tg.tile_max.reset((w + kTile - 1) / kTile, (h + kTile - 1) / kTile, 0.0f);
  parallel_rows(tg.tile_max.height, 1, [&](int ty0, int ty1) {  // a row of tiles per task
    for (int y = ty0 * kTile; y < std::min(h, ty1 * kTile); ++y)
      for (int x = 0; x < w; ++x) {
        float& tm = tg.tile_max(x / kTile, y / kTile);
        tm = std::max(tm, tg.dist(x, y));
      }
  });
}

// The target and its distance map: the minimum (nearest surface) over the
// output pixels each texel covers; and tile maxima of that map. Cleared
// and made in bands of rows in parallel (each value per texel).
void make_target(const Plane<float>& distance, int s, ParticleTarget& tg) {
  const TargetSize ts = particle_target_size(distance.width, distance.height, s);
  tg.texels.resize(ts.width, ts.height);
  tg.dist.resize(ts.width, ts.height);
  parallel_rows(ts.height, kTile, [&](int y0, int y1) {
    tg.texels.clear_rows(y0, y1);
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < ts.width; ++x) {
        float m = float(inf);
        for (int yy = y * s; yy < std::min(distance.height, (y + 1) * s); ++yy)
          for (int xx = x * s; xx < std::min(distance.width, (x + 1) * s); ++xx) m = std::min(m, distance(xx, yy));
        tg.dist(x, y) = m;
      }
  });
  tile_maxima(tg);
}

// ---- 3. splats: cull, sort, quads -----------------------------------------

struct SplatList {
  std::vector<Splat> splats;  // far to near
  std::vector<SplatTris> tris;  // of the splats that are not rectangles
  std::vector<PhaseTable> phase_tables;
  // Scratch kept between frames.
  std::vector<ViewParticle> view;
  std::vector<RadixItem> order, order_scratch;  // (distance key, particle), far to near
  // Per sorted particle: its splat and triangles, and what became of it.
  struct Candidate {
    Splat sp;
    SplatTris tris;
    enum : uint8_t { behind, unplaced, placed } state = behind;
  };
  std::vector<Candidate> candidates;
  std::vector<double> phase_g;  // distinct g values, one phase table each
};

// Particles wholly behind the visible surface: conservatively, the nearest
// point of the sphere beyond every surface its bounds cover.
bool behind_surfaces(const ViewParticle& vp, const PixelRect& b, const Plane<float>& tile_max) {
  if (!b.bounded || b.x1 <= b.x0 || b.y1 <= b.y0) return false;
  float far_surface = 0.0f;
  for (int ty = b.y0 / kTile; ty <= std::min(tile_max.height - 1, (b.y1 - 1) / kTile); ++ty)
    for (int tx = b.x0 / kTile; tx <= std::min(tile_max.width - 1, (b.x1 - 1) / kTile); ++tx)
      far_surface = std::max(far_surface, tile_max(tx, ty));
  return vp.distance - vp.r > double(far_surface);
}

// The particle's shading constants; its phase table is shared by every
// particle of the same g.
Splat shading_constants(const ViewParticle& vp, const Lighting& lighting) {
  Splat sp;
  sp.p = vec3f(vp.p);
  sp.r = float(vp.r);
  sp.inv_r = 1.0f / sp.r;
  sp.system = vp.system;
  sp.index = vp.index;
  sp.tau = float(vp.tau);
  sp.albedo = float(vp.albedo);
  sp.g = float(vp.g);
  // The source term split so a fragment evaluates S = scatter p + base,
  // the same expression as particle_source_from_phase().
  sp.scatter = vec3f(vp.albedo * lighting.light_radiance);
  sp.base = vec3f(vp.albedo * lighting.ambient + (1.0 - vp.albedo) * particle_emission(lighting, vp.kind, vp.kelvin));
  sp.detail = vp.detail;
  sp.detail_at = vp.detail_at;
  sp.kelvin = float(vp.kelvin);
  sp.fire = vp.kind == ParticleKind::fire;
  return sp;
}

// The index of the phase table of g, made on first use.
int phase_index(double g, SplatList& out) {
  for (size_t k = 0; k < out.phase_g.size(); ++k)
    if (out.phase_g[k] == g) return int(k);
  out.phase_g.push_back(g);
  out.phase_tables.push_back(make_phase_table(g));
  return int(out.phase_g.size()) - 1;
}

// The splat's raster geometry. Quads are parallel to the image plane, as
// the article's shader assumes (its d = |P.xy - Q.xy| is the distance
// within such a quad). False: nothing left after near clipping.
bool place_quad(const ViewParticle& vp, const PixelRect& bounds, QuadPlacement quad, bool exact_coverage, const View& tview, Splat& sp,
                SplatTris& tris) {
  if (quad == QuadPlacement::silhouette || exact_coverage) {
    // The quad's plane is at one view depth, so near clipping drops it whole.
    if (quad != QuadPlacement::silhouette && -vp.p.z + (quad == QuadPlacement::far ? vp.r : 0.0) < tview.znear) return false;
    sp.rect = true;
    sp.x0 = bounds.x0; sp.x1 = bounds.x1; sp.y0 = bounds.y0; sp.y1 = bounds.y1;
    return true;
  }
  // Quad of half-size r: through the centre, or at the sphere's farthest view depth.
  const vec3 c = quad == QuadPlacement::far ? vp.p - vec3(0.0, 0.0, 1.0) * vp.r : vp.p;
  const vec3 u(vp.r, 0.0, 0.0), w(0.0, vp.r, 0.0);
  ClipVertex q[4], clipped[5];
  q[0].p = c - u - w; q[1].p = c + u - w; q[2].p = c + u + w; q[3].p = c - u + w;
  // The quad lies at one view depth: wholly in front of the near plane it
  // is its own clipped polygon (what clip_near returns for it).
  const bool in_front = -c.z >= tview.znear;
  const int m = in_front ? 4 : clip_near(q, 4, tview.znear, clipped);
  if (m < 3) return false;
  const ClipVertex* poly = in_front ? q : clipped;
  vec2 rp[5];
  double ylo = inf, yhi = -inf, xlo = inf, xhi = -inf;
  for (int k = 0; k < m; ++k) {
    rp[k] = camera_to_raster(tview, poly[k].p);
    ylo = std::min(ylo, rp[k].y); yhi = std::max(yhi, rp[k].y);
    xlo = std::min(xlo, rp[k].x); xhi = std::max(xhi, rp[k].x);
  }
  PixelBox box;
  if (m == 4 && snapped_box(rp, tview.width, tview.height, &box)) {
    // Unclipped, the quad is a screen rectangle: drawn as spans, the same
    // fragments as its two triangles.
    sp.rect = true;
    sp.x0 = box.x0; sp.x1 = box.x1; sp.y0 = box.y0; sp.y1 = box.y1;
    return sp.y1 > sp.y0 && sp.x1 > sp.x0;
  }
  tris.n = 0;
  for (int k = 1; k + 1 < m; ++k) {
    tris.t[tris.n][0] = rp[0];
    tris.t[tris.n][1] = rp[k];
    tris.t[tris.n][2] = rp[k + 1];
    ++tris.n;
  }
  sp.y0 = int(std::clamp(std::floor(ylo - 1), 0.0, double(tview.height)));
  sp.y1 = int(std::clamp(std::ceil(yhi + 1), 0.0, double(tview.height)));
  sp.x0 = int(std::clamp(std::floor(xlo - 1), 0.0, double(tview.width)));
  sp.x1 = int(std::clamp(std::ceil(xhi + 1), 0.0, double(tview.width)));
  return sp.y1 > sp.y0 && sp.x1 > sp.x0;
}

// Vertex stage: cull, sort back to front by centre distance, build quads.
void build_splats(const Scene& scene, const Pose& pose, const View& tview, const Lighting& lighting,
                  const ParticleTarget& tg, const SplatOptions& opt, SplatStats& st, SplatList& out) {
  std::vector<ViewParticle>& vps = out.view;
  view_particles(scene, pose, tview, &st.culled, vps);
  // Far to near by centre distance; ties by particle order.
  auto& order = out.order;
  // A stable sort on the complemented key (farthest first) from particle
  // order: the order the comparison (distance, then index) gives.
  order.resize(vps.size());
  for (size_t i = 0; i < vps.size(); ++i) order[i] = RadixItem{~radix_key(vps[i].distance), uint32_t(i)};
  radix_sort(order, out.order_scratch);
  // Each particle's splat, in parallel (nothing shared is written) ...
  auto& cand = out.candidates;
  cand.resize(order.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, order.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t k = r.begin(); k != r.end(); ++k) {
      // In sorted order the particles are scattered over memory: their
      // loads are issued a few splats ahead (each waited on a miss).
      constexpr size_t kAhead = 8;
      if (k + kAhead < r.end()) {
        const char* next = reinterpret_cast<const char*>(&vps[size_t(order[k + kAhead].index)]);
        __builtin_prefetch(next);
        __builtin_prefetch(next + sizeof(ViewParticle) - 1);
      }
      const ViewParticle& vp = vps[size_t(order[k].index)];
      SplatList::Candidate& c = cand[k];
      const PixelRect bounds = sphere_raster_bounds(tview, vp.p, vp.r);
      if (behind_surfaces(vp, bounds, tg.tile_max)) {
        c.state = SplatList::Candidate::behind;
        continue;
      }
      c.sp = shading_constants(vp, lighting);
      c.state = place_quad(vp, bounds, opt.method->quad, opt.exact_coverage, tview, c.sp, c.tris) ? SplatList::Candidate::placed
                                                                                                 : SplatList::Candidate::unplaced;
    }
  });
  // ... then gathered in sorted order, phase tables numbered by first use.
  out.splats.clear();
  out.tris.clear();
  out.phase_tables.clear();
  out.phase_g.clear();
  out.splats.reserve(vps.size());
  for (size_t k = 0; k < cand.size(); ++k) {
    SplatList::Candidate& c = cand[k];
    if (c.state == SplatList::Candidate::behind) {
      ++st.culled_behind;
      continue;
    }
    c.sp.phase = phase_index(vps[size_t(order[k].index)].g, out);
    if (c.state != SplatList::Candidate::placed) continue;
    if (!c.sp.rect) {
      c.sp.tris = int(out.tris.size());
      out.tris.push_back(c.tris);
    }
    out.splats.push_back(c.sp);
  }
  st.particles_drawn = out.splats.size();
}

// ---- 4. fragments and blending -------------------------------------------

// Per target pixel, once: the ray slopes and the phase function's cos(theta).
void pixel_rays(const View& tview, const Lighting& lighting, Plane<PixelRay>& rays) {
  rays.resize(tview.width, tview.height);
  const mat3 world_from_camera3(tview.world_from_camera);
  parallel_rows(tview.height, 16, [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < tview.width; ++x) {
        PixelRay& pr = rays(x, y);
        pr.sx = float((2.0 * (x + 0.5) / tview.width - 1.0) * tview.tan_half_x);
        pr.sy = float((1.0 - 2.0 * (y + 0.5) / tview.height) * tview.tan_half_y);
        pr.sec = std::sqrt(1.0f + pr.sx * pr.sx + pr.sy * pr.sy);
        pr.cos_theta = float(phase_cosine(lighting, world_from_camera3 * camera_ray_direction(tview, x + 0.5, y + 0.5)));
      }
  });
}

// Where a render's fragment log goes: copied into one vector (`flat`), or
// left in the bands' logs with their stretches in `spans`; neither: none.
struct FragmentLog {
  std::vector<SplatFragment>* flat = nullptr;
  std::vector<FragmentSpan>* spans = nullptr;
  bool on() const { return flat || spans; }
};

// What the particle pass keeps between frames.
struct ParticleScratch {
  Plane<PixelRay> rays;
  std::vector<Plane<float>> phase_planes;  // per phase table: the phase of each target pixel
  std::vector<std::vector<uint32_t>> bins;  // per band: the splats that may cover it
  std::vector<std::vector<SplatFragment>> band_logs;  // per band: its fragments, when logging
  std::vector<SplatFragment> layers_log;  // every layer's, for a log by spans
  TexelPlanes layer;  // one layer's image (separate layers)
};

// What every fragment of the view reads, whatever splat or layer it
// belongs to: the target's pixel rays, and their phase per table.
void prepare_particle_pass(const SplatList& sl, const View& tview, const Lighting& lighting, const SplatOptions& opt, ParticleScratch& scratch) {
  pixel_rays(tview, lighting, scratch.rays);
  // The phase of every pixel, once per distinct g (the particles' shared
  // tables): a fragment reads it instead of looking it up. The same value
  // as the lookup. Too many distinct g: looked up per fragment.
  constexpr size_t kMaxPhasePlanes = 8;
  const size_t np = sl.phase_tables.size() <= kMaxPhasePlanes ? sl.phase_tables.size() : 0;
  scratch.phase_planes.resize(np);
  for (size_t k = 0; k < np; ++k) {
    Plane<float>& pp = scratch.phase_planes[k];
    pp.resize(tview.width, tview.height);
    const PhaseTable& table = sl.phase_tables[k];
    parallel_rows(tview.height, 16, [&](int y0, int y1) {
      for (size_t i = pp.index(0, y0); i < pp.index(0, y1); ++i) {
        const float c = scratch.rays.data[i].cos_theta;
        pp.data[i] = opt.phase_table ? table.lookup(c) : float(phase_cornette_shanks(c, float(table.g)));  // g as the splat holds it
      }
    });
  }
}

// Bands of target rows in parallel, the method's band loop in each; the
// fragment log comes out in band order, the same for any thread count.
// `only_system` >= 0: that particle system's splats alone (one layer);
// its fragments are appended to the log. prepare_particle_pass() first.
void shade_particles(const Scene& scene, double t, const SplatList& sl, ParticleTarget& tg, const View& tview, const Lighting& lighting,
                     const SplatOptions& opt, SplatStats& st, ParticleScratch& scratch, const FragmentLog& fragment_log,
                     int only_system = -1) {
  const BandContext ctx{sl.splats, sl.tris, tg.texels, tg.dist, scratch.rays, sl.phase_tables, scratch.phase_planes, opt, float(tview.znear),
                        fragment_log.on(), scene, lighting, float(t)};
  const BandShader shade = opt.exact_fragment ? splat_method("spherical-exact")->shade_band : opt.method->shade_band;
  // Each splat binned once to the bands its rows cover, in sorted order: a
  // band visits only its own splats.
  const int bands = (tg.texels.height() + kBand - 1) / kBand;
  std::vector<std::vector<uint32_t>>& bins = scratch.bins;
  bins.resize(static_cast<size_t>(bands));
  for (std::vector<uint32_t>& b : bins) b.clear();
  for (size_t i = 0; i < sl.splats.size(); ++i) {
    const Splat& sp = sl.splats[i];
    if (sp.y1 <= sp.y0 || (only_system >= 0 && sp.system != only_system)) continue;
    for (int b = std::max(0, sp.y0 / kBand); b <= std::min(bands - 1, (sp.y1 - 1) / kBand); ++b) bins[size_t(b)].push_back(uint32_t(i));
  }
  if (fragment_log.on()) scratch.band_logs.resize(static_cast<size_t>(bands));
  BandResult r = parallel_rows<BandResult>(tg.texels.height(), kBand, [&](int y0, int y1, BandResult& band) {
    if (fragment_log.on()) {
      band.log = &scratch.band_logs[size_t(y0 / kBand)];
      band.log->clear();
    }
    shade(ctx, y0, y1, bins[size_t(y0 / kBand)], band);
  });
  st.fragments += r.fragments;
  st.fragments_contributing += r.contributing;
  if (fragment_log.spans) {  // the bands' logs in band order, where they are
    fragment_log.spans->clear();
    for (int b = 0; b < bands; ++b) {
      const std::vector<SplatFragment>& l = scratch.band_logs[size_t(b)];
      if (!l.empty()) fragment_log.spans->push_back({l.data(), l.size()});
    }
  } else if (fragment_log.flat) {  // the bands' logs in band order, into the caller's storage
    size_t n = 0;
    for (int b = 0; b < bands; ++b) n += scratch.band_logs[size_t(b)].size();
    if (only_system < 0) fragment_log.flat->clear();
    fragment_log.flat->reserve(fragment_log.flat->size() + n);
    for (int b = 0; b < bands; ++b) fragment_log.flat->insert(fragment_log.flat->end(), scratch.band_logs[size_t(b)].begin(), scratch.band_logs[size_t(b)].end());
  }
}

// Layer composition (the article's): each particle system shaded into a
// target of its own, then the layers laid over each other back to front,
// the farthest first by the mean distance of their splats (ties: system
// order). Particles of different systems that interleave in depth are
// composited in the wrong order: the budget's "layers" stage measures it.
void shade_layers(const Scene& scene, double t, const SplatList& sl, ParticleTarget& tg, const View& tview, const Lighting& lighting,
                  const SplatOptions& opt, SplatStats& st, ParticleScratch& scratch, const FragmentLog& fragment_log) {
  // The layers' logs one after the other: copied, into the caller's
  // vector or the scratch's (the bands' logs are each layer's).
  const FragmentLog flat{fragment_log.on() ? (fragment_log.flat ? fragment_log.flat : &scratch.layers_log) : nullptr, nullptr};
  if (flat.flat) flat.flat->clear();
  const int w = tg.texels.width(), h = tg.texels.height();
  TexelPlanes& layer = scratch.layer;
  for (const int system : layer_order(scene, sl.splats)) {
    std::swap(tg.texels, layer);
    tg.texels.reset(w, h);
    shade_particles(scene, t, sl, tg, tview, lighting, opt, st, scratch, flat, system);
    std::swap(tg.texels, layer);  // the layer's image in `layer`, what lies behind it in the target
    // The layer over what is behind it: L = L_layer + T_layer L, T = T_layer T.
    TexelPlanes& acc = tg.texels;
    for (size_t i = 0; i < acc.T.data.size(); ++i) {
      const float tl = layer.T.data[i];
      for (int c = 0; c < 3; ++c) acc.L[c].data[i] = layer.L[c].data[i] + tl * acc.L[c].data[i];
      acc.T.data[i] *= tl;
      acc.tau.data[i] += layer.tau.data[i];
      acc.hits.data[i] += layer.hits.data[i];
      acc.frags.data[i] += layer.frags.data[i];
    }
  }
  if (fragment_log.spans) {
    fragment_log.spans->clear();
    if (!scratch.layers_log.empty()) fragment_log.spans->push_back({scratch.layers_log.data(), scratch.layers_log.size()});
  }
}

// ---- 5. composition ------------------------------------------------------

// Target coordinates of output pixel centres (texel centres at +0.5), per
// column or row: u = (x + 0.5) / s - 0.5.
struct Tap {
  int i0, i1, nearest;
  float f;
};
std::vector<Tap> taps(int n_out, int n_tg, int s) {
  std::vector<Tap> t(static_cast<size_t>(n_out));
  for (int x = 0; x < n_out; ++x) {
    const double u = (x + 0.5) / s - 0.5;
    const int i = int(std::floor(u));
    t[size_t(x)] = Tap{std::clamp(i, 0, n_tg - 1), std::clamp(i + 1, 0, n_tg - 1), std::clamp(int(std::floor(u + 0.5)), 0, n_tg - 1),
                       float(u - i)};
  }
  return t;
}

// The target's value at an output pixel, upsampled.
struct Upsampled {
  vec3f L{0.0f};
  float T = 1, tau = 0, hits = 0, frags = 0;
};

// Nearest-depth upsampling (Cantlay, GPU Gems 3, ch. 23): where the four
// texels' distances disagree with this pixel's distance d by more than 1%,
// the texel whose distance is nearest takes all the weight.
void nearest_depth_weights(const Plane<float>& dist, const size_t idx[4], float d, float w[4]) {
  float worst = 0.0f, best = inf;
  int pick = 0;
  for (int k = 0; k < 4; ++k) {
    const float dk = dist.data[idx[k]];
    const float diff = (std::isinf(d) && std::isinf(dk)) ? 0.0f : std::fabs(dk - d);
    worst = std::max(worst, std::isfinite(diff) ? diff : float(inf));
    if (diff < best) { best = diff; pick = k; }
  }
  if (!(worst <= 0.01f * (std::isfinite(d) ? d : 0.0f))) {
    for (int k = 0; k < 4; ++k) w[k] = 0.0f;
    w[pick] = 1.0f;
  }
}

// The target at an output pixel from four texels: bilinear weights, or
// nearest-depth ones (Nearest: std::true_type). r0, r1 and rn: the
// row-major starts of the vertical tap's rows i0, i1 and nearest.
template <class Nearest>
Upsampled upsample(const ParticleTarget& target, const Tap& a, float fy, size_t r0, size_t r1, size_t rn, float d) {
  const TexelPlanes& tg = target.texels;
  const size_t idx[4] = {r0 + size_t(a.i0), r0 + size_t(a.i1), r1 + size_t(a.i0), r1 + size_t(a.i1)};
  const float fx = a.f;
  float w[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
  if constexpr (Nearest::value) nearest_depth_weights(target.dist, idx, d, w);
  // Read straight from the planes, only what is blended.
  auto lerp = [&](const Plane<float>& p) {
    return w[0] * p.data[idx[0]] + w[1] * p.data[idx[1]] + w[2] * p.data[idx[2]] + w[3] * p.data[idx[3]];
  };
  Upsampled u;
  for (int c = 0; c < 3; ++c) u.L[c] = lerp(tg.L[c]);
  u.T = lerp(tg.T);
  u.tau = lerp(tg.tau);
  const size_t n = rn + size_t(a.nearest);
  u.hits = tg.hits.data[n];
  u.frags = tg.frags.data[n];
  return u;
}

// The particle target over the opaque image.
// Every channel of every pixel is written.
void compose(const Opaque& opaque, const ParticleTarget& target, int s, Upsample mode, ChannelImage& img) {
  const TexelPlanes& tg = target.texels;
  const int width = opaque.distance.width, height = opaque.distance.height;
  img.width = width;
  img.height = height;
  static const std::vector<std::string> kChannels = {"R", "G", "B", "A", "distance", "tau", "transmittance", "hits", "fragments"};
  img.names = kChannels;
  const size_t nch = img.names.size();
  img.data.resize(size_t(width) * size_t(height) * nch);
  const std::vector<Tap> tx = taps(width, tg.width(), s), ty = taps(height, tg.height(), s);
  // A pixel: the particle target's value u over the opaque colour.
  auto put = [&](int x, int y, const Upsampled& u) {
    float* o = &img.at(x, y, 0);
    const vec3f& bg = opaque.rgb(x, y);
    for (int c = 0; c < 3; ++c) o[c] = bg[c] * u.T + u.L[c];
    o[3] = 1.0f - u.T;
    o[4] = opaque.distance(x, y);
    o[5] = u.tau;
    o[6] = u.T;
    o[7] = u.hits;
    o[8] = u.frags;
  };
  if (s == 1) {
    parallel_rows(height, 8, [&](int y0, int y1) {
      for (int y = y0; y < y1; ++y)
        for (int x = 0; x < width; ++x) {
          const Texel t = tg.at(x, y);
          put(x, y, Upsampled{t.L, t.T, t.tau, t.hits, t.frags});
        }
    });
    return;
  }
  // The mode chosen once, outside the loops.
  auto upsampled = [&](auto nearest) {
    parallel_rows(height, 8, [&](int y0, int y1) {
      for (int y = y0; y < y1; ++y) {
        const Tap& b = ty[size_t(y)];
        const size_t r0 = tg.T.index(0, b.i0), r1 = tg.T.index(0, b.i1), rn = tg.T.index(0, b.nearest);
        for (int x = 0; x < width; ++x)
          put(x, y, upsample<decltype(nearest)>(target, tx[size_t(x)], b.f, r0, r1, rn, opaque.distance(x, y)));
      }
    });
  };
  if (mode == Upsample::nearest_depth) upsampled(std::true_type{});
  else upsampled(std::false_type{});
}

void check_options(const SplatOptions& opt) {
  if (!opt.method) throw Error({"", "method"}, "no splatting method given");
  if (opt.particle_scale != 1 && opt.particle_scale != 2 && opt.particle_scale != 4 && opt.particle_scale != 8)
    throw Error({"", "particle_scale"}, "expected 1, 2, 4 or 8, got " + std::to_string(opt.particle_scale));
  if (!(opt.soft_fade > 0)) throw Error({"", "fade"}, "expected a fade distance > 0");
}

}  // namespace

void shade_surface_hits(const Scene& scene, const View& view, const std::vector<mat4>& world, const Lighting& lighting,
                        const Plane<SurfaceHit>& hits, Plane<vec3f>& rgb) {
  rgb.reset(view.width, view.height, vec3f(0.0f));
  std::vector<mat3> normal_from_object(scene.instances.size());  // world normals, once per instance
  for (size_t i = 0; i < scene.instances.size(); ++i) normal_from_object[i] = normal_matrix(world[scene.instances[i].node]);
  const mat3 world_from_camera3(view.world_from_camera);
  parallel_rows(view.height, 4, [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < view.width; ++x) {
        const SurfaceHit& w = hits(x, y);
        if (w.instance < 0) continue;
        const MeshInstance& inst = scene.instances[size_t(w.instance)];
        const Mesh& mesh = scene.meshes[inst.mesh];
        const uint32_t* tri = &mesh.indices[3 * size_t(w.triangle)];
        const vec3 n = surface_normal(mesh, tri, w.b1, w.b2, normal_from_object[size_t(w.instance)], [&] {
          const mat4& m = world[inst.node];
          const vec3 a = transform_point(m, vec3(mesh.positions[tri[0]]));
          return glm::cross(transform_point(m, vec3(mesh.positions[tri[1]])) - a, transform_point(m, vec3(mesh.positions[tri[2]])) - a);
        });
        const vec3 dir_world = world_from_camera3 * camera_ray_direction(view, x + 0.5, y + 0.5);
        rgb(x, y) = vec3f(shade_surface(lighting, surface_base_color(scene, mesh, tri, w.b1, w.b2), n, dir_world));
      }
  });
}

std::vector<int> layer_order(const Scene& scene, const std::vector<Splat>& splats) {
  std::vector<std::pair<double, int>> sum(scene.particles.size(), {0.0, 0});  // per system: summed distance, splats
  for (const Splat& sp : splats) {
    sum[size_t(sp.system)].first += double(glm::length(sp.p));
    sum[size_t(sp.system)].second += 1;
  }
  std::vector<std::pair<double, int>> order;  // (-mean distance, system): farthest first
  for (size_t k = 0; k < sum.size(); ++k)
    if (sum[k].second) order.push_back({-sum[k].first / sum[k].second, int(k)});
  std::sort(order.begin(), order.end());
  std::vector<int> systems;
  for (const auto& [key, system] : order) systems.push_back(system);
  return systems;
}

void build_draw_list(const Scene& scene, const Pose& pose, const View& tview, const Lighting& lighting, const Plane<float>& target_distance,
                     const SplatOptions& opt, SplatStats& stats, SplatDrawList& out) {
  ParticleTarget tg;
  tg.dist = target_distance;
  tile_maxima(tg);
  SplatList sl;
  build_splats(scene, pose, tview, lighting, tg, opt, stats, sl);
  out.splats = std::move(sl.splats);
  out.phase_tables = std::move(sl.phase_tables);
}

// Everything a frame writes, kept for the next one.
struct SplatRenderer::Frame {
  Opaque opaque;
  OpaqueScratch opaque_scratch;
  ParticleTarget target;
  SplatList splats;
  ParticleScratch particle_scratch;
  ChannelImage image;
};

SplatRenderer::SplatRenderer() : frame_(std::make_unique<Frame>()) {}
SplatRenderer::~SplatRenderer() = default;
SplatRenderer::SplatRenderer(SplatRenderer&&) noexcept = default;
SplatRenderer& SplatRenderer::operator=(SplatRenderer&&) noexcept = default;

const ChannelImage& SplatRenderer::render(const Scene& scene, int camera, double t, int width, int height, const SplatOptions& opt,
                                          SplatStats* stats_out, std::vector<SplatFragment>* fragments) {
  return render_logged(scene, camera, t, width, height, opt, stats_out, fragments, nullptr);
}

const ChannelImage& SplatRenderer::render(const Scene& scene, int camera, double t, int width, int height, const SplatOptions& opt,
                                          SplatStats* stats_out, std::vector<FragmentSpan>& fragments) {
  return render_logged(scene, camera, t, width, height, opt, stats_out, nullptr, &fragments);
}

const ChannelImage& SplatRenderer::render_logged(const Scene& scene, int camera, double t, int width, int height, const SplatOptions& opt,
                                                 SplatStats* stats_out, std::vector<SplatFragment>* flat, std::vector<FragmentSpan>* spans) {
  const FragmentLog fragment_log{flat, spans};
  const auto start = std::chrono::steady_clock::now();
  check_options(opt);
  Frame& f = *frame_;
  SplatStats st;
  st.particles = particle_count(scene);
  const View view = make_view(scene, camera, t, width, height);
  const Pose pose = scene_pose(scene, t);
  const Lighting lighting = scene_lighting(scene, t);

  opaque_pass(scene, view, pose.world, lighting, opt.distance_half, &st, f.opaque_scratch, f.opaque);
  if (opt.distance_map) {
    if (opt.distance_map->size() != f.opaque.distance.size()) throw Error({"", "distance_map"}, "exact distance map has the wrong size");
    f.opaque.distance.data = *opt.distance_map;
    f.opaque_scratch.empty = false;  // the planes no longer hold the empty scene's
  }
  make_target(f.opaque.distance, opt.particle_scale, f.target);
  const View tview = make_view(scene, camera, t, f.target.texels.width(), f.target.texels.height());
  st.target_width = tview.width;
  st.target_height = tview.height;
  build_splats(scene, pose, tview, lighting, f.target, opt, st, f.splats);
  prepare_particle_pass(f.splats, tview, lighting, opt, f.particle_scratch);
  if (opt.separate_layers) shade_layers(scene, t, f.splats, f.target, tview, lighting, opt, st, f.particle_scratch, fragment_log);
  else shade_particles(scene, t, f.splats, f.target, tview, lighting, opt, st, f.particle_scratch, fragment_log);
  compose(f.opaque, f.target, opt.particle_scale, opt.upsample, f.image);

  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stats_out) *stats_out = st;
  return f.image;
}

ChannelImage SplatRenderer::take_image() { return std::move(frame_->image); }

SplatOptions splat_options(const SplatSettings& s) {
  SplatOptions o;
  o.method = splat_method(s.method);
  o.particle_scale = s.particle_scale;
  if (s.upsample == "bilinear") o.upsample = Upsample::bilinear;
  else if (s.upsample == "nearest-depth") o.upsample = Upsample::nearest_depth;
  else throw Error({"", "upsample"}, "expected bilinear or nearest-depth, got \"" + s.upsample + "\"");
  if (s.distance_storage == "float16") o.distance_half = true;
  else if (s.distance_storage != "float32") throw Error({"", "distance_storage"}, "expected float32 or float16");
  if (s.target_storage == "8bit") o.target_8bit = true;
  else if (s.target_storage == "half") o.target_half = true;
  else if (s.target_storage != "float") throw Error({"", "target_storage"}, "expected float, 8bit or half");
  o.soft_fade = s.fade;
  if (s.layers == "separate") o.separate_layers = true;
  else if (s.layers != "joint") throw Error({"", "layers"}, "expected joint or separate, got \"" + s.layers + "\"");
  return o;
}

const char* to_string(Upsample u) { return u == Upsample::nearest_depth ? "nearest-depth" : "bilinear"; }

ChannelImage render_splat(const Scene& scene, int camera, double t, int width, int height, const SplatOptions& opt,
                          SplatStats* stats_out, std::vector<SplatFragment>* fragment_log) {
  SplatRenderer r;
  r.render(scene, camera, t, width, height, opt, stats_out, fragment_log);
  return r.take_image();
}

}  // namespace sbv
