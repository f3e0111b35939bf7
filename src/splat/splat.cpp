#include "splat/splat.h"

#include "scene/animation.h"
#include "shade/shade.h"
#include "splat/raster.h"
#include "util/error.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cstring>

namespace sbv {

const SplatMethod kAllSplatMethods[5] = {SplatMethod::planar, SplatMethod::soft, SplatMethod::spherical_article,
                                         SplatMethod::spherical, SplatMethod::spherical_exact};

const char* to_string(SplatMethod m) {
  switch (m) {
    case SplatMethod::planar: return "planar";
    case SplatMethod::soft: return "soft";
    case SplatMethod::spherical_article: return "spherical-article";
    case SplatMethod::spherical: return "spherical";
    case SplatMethod::spherical_exact: return "spherical-exact";
  }
  return "?";
}

bool parse_splat_method(const std::string& s, SplatMethod* out) {
  for (SplatMethod m : kAllSplatMethods)
    if (s == to_string(m)) {
      *out = m;
      return true;
    }
  return false;
}

void particle_target_size(int width, int height, int scale, int* tw, int* th) {
  *tw = (width + scale - 1) / scale;
  *th = (height + scale - 1) / scale;
}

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

// ---- opaque pass -------------------------------------------------------

struct RasterTri {
  vec2 p[3];       // raster coordinates
  int instance;
  int triangle;
  int row0, row1;  // rows it may cover
};

struct Opaque {
  std::vector<float> distance;  // per output pixel, +inf where no surface
  std::vector<float> rgb;       // 3 per pixel
};

Opaque opaque_pass(const Scene& scene, const View& view, const std::vector<mat4>& world, const Lighting& lighting,
                   bool distance_half, SplatStats* st) {
  const int W = view.width, H = view.height;
  Opaque out;
  out.distance.assign(size_t(W) * size_t(H), float(inf));
  out.rgb.assign(size_t(W) * size_t(H) * 3, 0.0f);
  if (scene.instances.empty()) return out;
  st->opaque_pass = true;
  // Vertex stage: camera-space positions, near clipping, projection.
  std::vector<std::vector<vec3>> cam(scene.instances.size());
  std::vector<mat3> normal_from_object(scene.instances.size());  // world normals, once per instance
  std::vector<RasterTri> tris;
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Mesh& mesh = scene.meshes[scene.instances[i].mesh];
    const mat4 m = view.camera_from_world * world[scene.instances[i].node];
    normal_from_object[i] = glm::transpose(glm::inverse(mat3(world[scene.instances[i].node])));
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
        if (yhi < 0 || ylo > H) continue;
        rt.row0 = int(std::max(0.0, std::floor(ylo - 1)));
        rt.row1 = int(std::min(double(H), std::ceil(yhi + 1)));
        tris.push_back(rt);
      }
    }
  }
  // Fragment stage, in bands of rows: depth test on the exact distance to
  // the triangle's plane along the pixel ray; the nearest triangle wins
  // (ties: the first submitted).
  std::vector<int> win_inst(size_t(W) * size_t(H), -1), win_tri(size_t(W) * size_t(H), -1);
  std::vector<double> win_b1(size_t(W) * size_t(H)), win_b2(size_t(W) * size_t(H)), depth(size_t(W) * size_t(H), inf);
  std::vector<uint64_t> band_frags(size_t((H + kBand - 1) / kBand), 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, (H + kBand - 1) / kBand, 1), [&](const tbb::blocked_range<int>& r) {
    for (int band = r.begin(); band != r.end(); ++band) {
      const int y0 = band * kBand, y1 = std::min(H, y0 + kBand);
      uint64_t frags = 0;
      for (const RasterTri& rt : tris) {
        if (rt.row1 <= y0 || rt.row0 >= y1) continue;
        const Mesh& mesh = scene.meshes[scene.instances[rt.instance].mesh];
        const uint32_t* idx = &mesh.indices[3 * size_t(rt.triangle)];
        const vec3 p0 = cam[rt.instance][idx[0]];
        const vec3 e1 = cam[rt.instance][idx[1]] - p0, e2 = cam[rt.instance][idx[2]] - p0;
        raster_triangle(rt.p[0], rt.p[1], rt.p[2], W, y0, y1, [&](const Fragment& f) {
          ++frags;
          const vec3 d = camera_ray_direction(view, f.x + 0.5, f.y + 0.5);
          const TriangleHit h = ray_triangle(-p0, d, e1, e2);
          if (h.det == 0.0) return;
          const size_t px = size_t(f.y) * size_t(W) + size_t(f.x);
          if (!(h.t > 0.0) || !(h.t < depth[px])) return;
          depth[px] = h.t;
          win_inst[px] = rt.instance;
          win_tri[px] = rt.triangle;
          win_b1[px] = h.b1;
          win_b2[px] = h.b2;
        });
      }
      band_frags[size_t(band)] = frags;
    }
  });
  for (uint64_t f : band_frags) st->opaque_fragments += f;
  // Deferred shading with the shared module.
  const mat3 world_from_camera3(view.world_from_camera);
  tbb::parallel_for(tbb::blocked_range<int>(0, H, 4), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y != r.end(); ++y)
      for (int x = 0; x < W; ++x) {
        const size_t px = size_t(y) * size_t(W) + size_t(x);
        if (win_inst[px] < 0) continue;
        out.distance[px] = distance_half ? round_to_half(float(depth[px])) : float(depth[px]);
        const MeshInstance& inst = scene.instances[win_inst[px]];
        const Mesh& mesh = scene.meshes[inst.mesh];
        const uint32_t* tri = &mesh.indices[3 * size_t(win_tri[px])];
        const double b1 = win_b1[px], b2 = win_b2[px], b0 = 1.0 - b1 - b2;
        auto uv = [&](const std::vector<vec2f>& tc) {
          return tc.empty() ? vec2(0.0) : b0 * vec2(tc[tri[0]]) + b1 * vec2(tc[tri[1]]) + b2 * vec2(tc[tri[2]]);
        };
        const mat4& m = world[inst.node];
        vec3 n;
        if (!mesh.normals.empty()) {
          n = normal_from_object[size_t(win_inst[px])] *
              (b0 * vec3(mesh.normals[tri[0]]) + b1 * vec3(mesh.normals[tri[1]]) + b2 * vec3(mesh.normals[tri[2]]));
        } else {
          const vec3 a = transform_point(m, vec3(mesh.positions[tri[0]]));
          n = glm::cross(transform_point(m, vec3(mesh.positions[tri[1]])) - a, transform_point(m, vec3(mesh.positions[tri[2]])) - a);
        }
        const vec3 dir_world = world_from_camera3 * camera_ray_direction(view, x + 0.5, y + 0.5);
        const vec3 c = shade_surface(lighting, material_base_color(scene, mesh.material, uv(mesh.texcoords0), uv(mesh.texcoords1)), n, dir_world);
        out.rgb[3 * px] = float(c.x);
        out.rgb[3 * px + 1] = float(c.y);
        out.rgb[3 * px + 2] = float(c.z);
      }
  });
  return out;
}

// ---- particle pass -----------------------------------------------------

// What a fragment needs of its pixel ray, computed once per target pixel:
// slopes (the ray is (sx, sy, -1) / sec in camera space), sec = |(sx, sy, 1)|,
// and the phase function's cos(theta).
struct PixelRay {
  float sx, sy, sec, cos_theta;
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
  int ntri = 0;     // raster triangles (fan of the clipped quad)
  vec2 tri[6][3];
  bool rect = false;  // spherical-exact: a screen rectangle instead
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // rows/cols it may cover
};

struct Target {
  int w = 0, h = 0;
  std::vector<float> L;     // 3 per texel, premultiplied radiance
  std::vector<float> T;     // transmittance
  std::vector<float> tau;   // summed optical depth the fragments used
  std::vector<float> hits;  // contributing fragments
  std::vector<float> frags; // fragments generated (quads covering the texel)
  std::vector<float> dist;  // distance map sampled at the target
};

inline float quantize8(float v) { return std::nearbyint(std::clamp(v, 0.0f, 1.0f) * 255.0f) / 255.0f; }

}  // namespace

ChannelImage render_splat(const Scene& scene, int camera, double t, int width, int height, const SplatOptions& opt,
                          SplatStats* stats_out, std::vector<SplatFragment>* fragment_log) {
  const auto start = std::chrono::steady_clock::now();
  if (opt.particle_scale != 1 && opt.particle_scale != 2 && opt.particle_scale != 4 && opt.particle_scale != 8)
    throw Error({"", "--particle-scale"}, "expected 1, 2, 4 or 8, got " + std::to_string(opt.particle_scale));
  if (!(opt.soft_fade > 0)) throw Error({"", "--fade"}, "expected a fade distance > 0");
  SplatStats st;
  const View view = make_view(scene, camera, t, width, height);
  const std::vector<mat4> world = world_from_nodes(scene, t);
  const Lighting lighting = scene_lighting(scene, t);
  st.particles = particle_count(scene);

  // 1. Opaque pass at the output resolution.
  Opaque opaque = opaque_pass(scene, view, world, lighting, opt.distance_half, &st);
  if (opt.distance_map) {
    if (opt.distance_map->size() != opaque.distance.size())
      throw Error({"", "distance_map"}, "exact distance map has the wrong size");
    opaque.distance = *opt.distance_map;
  }

  // 2. The particle target and its distance map: the minimum (nearest
  // surface) over the output pixels each target texel covers.
  const int s = opt.particle_scale;
  Target tg;
  particle_target_size(width, height, s, &tg.w, &tg.h);
  st.target_width = tg.w;
  st.target_height = tg.h;
  const View tview = make_view(scene, camera, t, tg.w, tg.h);
  const size_t tn = size_t(tg.w) * size_t(tg.h);
  tg.L.assign(3 * tn, 0.0f);
  tg.T.assign(tn, 1.0f);
  tg.tau.assign(tn, 0.0f);
  tg.hits.assign(tn, 0.0f);
  tg.frags.assign(tn, 0.0f);
  tg.dist.assign(tn, float(inf));
  for (int y = 0; y < tg.h; ++y)
    for (int x = 0; x < tg.w; ++x) {
      float m = float(inf);
      for (int yy = y * s; yy < std::min(height, (y + 1) * s); ++yy)
        for (int xx = x * s; xx < std::min(width, (x + 1) * s); ++xx) m = std::min(m, opaque.distance[size_t(yy) * size_t(width) + size_t(xx)]);
      tg.dist[size_t(y) * size_t(tg.w) + size_t(x)] = m;
    }
  // Tile maxima of the target distance map, for culling particles wholly
  // behind the visible surface.
  constexpr int kTile = 8;
  const int tiles_x = (tg.w + kTile - 1) / kTile, tiles_y = (tg.h + kTile - 1) / kTile;
  std::vector<float> tile_max(size_t(tiles_x) * size_t(tiles_y), 0.0f);
  for (int y = 0; y < tg.h; ++y)
    for (int x = 0; x < tg.w; ++x) {
      float& tm = tile_max[size_t(y / kTile) * size_t(tiles_x) + size_t(x / kTile)];
      tm = std::max(tm, tg.dist[size_t(y) * size_t(tg.w) + size_t(x)]);
    }

  // 3. Vertex stage: cull, sort back to front, build each particle's quad.
  std::vector<ViewParticle> vps = view_particles(scene, world, tview, &st.culled);
  std::vector<int> order(vps.size());
  for (size_t i = 0; i < vps.size(); ++i) order[i] = int(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    if (vps[a].distance != vps[b].distance) return vps[a].distance > vps[b].distance;
    return a < b;
  });
  const SplatMethod method = opt.method;
  std::vector<double> phase_g;  // distinct g values, one phase table each
  std::vector<PhaseTable> phase_tables;
  std::vector<Splat> splats;
  splats.reserve(vps.size());
  for (int i : order) {
    const ViewParticle& vp = vps[size_t(i)];
    int bx0, by0, bx1, by1;
    if (sphere_raster_bounds(tview, vp.p, vp.r, &bx0, &by0, &bx1, &by1)) {
      // Conservative: nearest point of the sphere beyond every surface it covers.
      float far_surface = 0.0f;
      for (int ty = by0 / kTile; ty <= std::min(tiles_y - 1, (by1 - 1) / kTile); ++ty)
        for (int tx = bx0 / kTile; tx <= std::min(tiles_x - 1, (bx1 - 1) / kTile); ++tx)
          far_surface = std::max(far_surface, tile_max[size_t(ty) * size_t(tiles_x) + size_t(tx)]);
      if (bx1 > bx0 && by1 > by0 && vp.distance - vp.r > double(far_surface)) {
        ++st.culled_behind;
        continue;
      }
    } else {
      bx0 = by0 = 0;
      bx1 = tg.w;
      by1 = tg.h;
    }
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
    sp.phase = -1;
    for (size_t k = 0; k < phase_g.size(); ++k)
      if (phase_g[k] == vp.g) sp.phase = int(k);
    if (sp.phase < 0) {
      phase_g.push_back(vp.g);
      phase_tables.push_back(make_phase_table(vp.g));
      sp.phase = int(phase_g.size()) - 1;
    }
    // Quads are parallel to the image plane, as the article's shader
    // assumes (its d = |P.xy - Q.xy| is the distance within such a quad).
    const vec3 n(0.0, 0.0, 1.0);
    const bool far_quad = method == SplatMethod::spherical_article || method == SplatMethod::spherical;
    if (method == SplatMethod::spherical_exact || opt.exact_coverage) {
      // The quad's plane is at one view depth, so near clipping drops it whole.
      if (method != SplatMethod::spherical_exact && -vp.p.z + (far_quad ? vp.r : 0.0) < tview.znear) continue;
      sp.rect = true;
      sp.x0 = bx0; sp.x1 = bx1; sp.y0 = by0; sp.y1 = by1;
    } else {
      // Quad of half-size r: through the centre (planar, soft) or at the
      // sphere's farthest view depth (spherical variants).
      const vec3 c = far_quad ? vp.p - n * vp.r : vp.p;
      const vec3 u(vp.r, 0.0, 0.0), w(0.0, vp.r, 0.0);
      ClipVertex quad[4], clipped[5];
      quad[0].p = c - u - w; quad[1].p = c + u - w; quad[2].p = c + u + w; quad[3].p = c - u + w;
      const int m = clip_near(quad, 4, tview.znear, clipped);
      if (m < 3) continue;
      vec2 rp[5];
      double ylo = inf, yhi = -inf, xlo = inf, xhi = -inf;
      for (int k = 0; k < m; ++k) {
        rp[k] = camera_to_raster(tview, clipped[k].p);
        ylo = std::min(ylo, rp[k].y); yhi = std::max(yhi, rp[k].y);
        xlo = std::min(xlo, rp[k].x); xhi = std::max(xhi, rp[k].x);
      }
      for (int k = 1; k + 1 < m; ++k) {
        sp.tri[sp.ntri][0] = rp[0];
        sp.tri[sp.ntri][1] = rp[k];
        sp.tri[sp.ntri][2] = rp[k + 1];
        ++sp.ntri;
      }
      sp.y0 = int(std::clamp(std::floor(ylo - 1), 0.0, double(tg.h)));
      sp.y1 = int(std::clamp(std::ceil(yhi + 1), 0.0, double(tg.h)));
      sp.x0 = int(std::clamp(std::floor(xlo - 1), 0.0, double(tg.w)));
      sp.x1 = int(std::clamp(std::ceil(xhi + 1), 0.0, double(tg.w)));
      if (sp.y1 <= sp.y0 || sp.x1 <= sp.x0) continue;
    }
    splats.push_back(sp);
  }
  st.particles_drawn = splats.size();

  // 4. Fragment stage and blending, in bands of target rows; within a band
  // particles are drawn in sorted order, so each pixel sees the same
  // sequence of blends whatever the thread count.
  // Per target pixel, once: the ray direction (camera space, float) and the
  // phase function's cos(theta).
  std::vector<PixelRay> rays(tn);
  const mat3 world_from_camera3(view.world_from_camera);
  for (int y = 0; y < tg.h; ++y)
    for (int x = 0; x < tg.w; ++x) {
      PixelRay& pr = rays[size_t(y) * size_t(tg.w) + size_t(x)];
      pr.sx = float((2.0 * (x + 0.5) / tg.w - 1.0) * tview.tan_half_x);
      pr.sy = float((1.0 - 2.0 * (y + 0.5) / tg.h) * tview.tan_half_y);
      pr.sec = std::sqrt(1.0f + pr.sx * pr.sx + pr.sy * pr.sy);
      pr.cos_theta = float(phase_cosine(lighting, world_from_camera3 * camera_ray_direction(tview, x + 0.5, y + 0.5)));
    }
  const float f_near = float(tview.znear);
  const float fade = float(opt.soft_fade);
  const int bands = (tg.h + kBand - 1) / kBand;
  std::vector<uint64_t> band_frags(size_t(bands), 0), band_contrib(size_t(bands), 0);
  std::vector<std::vector<SplatFragment>> band_log(fragment_log ? size_t(bands) : 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, bands, 1), [&](const tbb::blocked_range<int>& range) {
    for (int band = range.begin(); band != range.end(); ++band) {
      const int y0 = band * kBand, y1 = std::min(tg.h, y0 + kBand);
      uint64_t frags = 0, contrib = 0;
      std::vector<SplatFragment>* log = fragment_log ? &band_log[size_t(band)] : nullptr;
      for (const Splat& sp : splats) {
        if (sp.y1 <= y0 || sp.y0 >= y1) continue;
        auto shade = [&](int x, int y) {
          ++frags;
          const size_t px = size_t(y) * size_t(tg.w) + size_t(x);
          tg.frags[px] += 1.0f;
          // The pixel ray is (sx, sy, -1) / sec; a point of it at view depth
          // z has Q.xy = z (sx, sy) and |Q| = z sec, and the near plane is
          // at distance f sec (Fmin of the article, exactly).
          const PixelRay& pr = rays[px];
          const float Ds = tg.dist[px];
          const float r = sp.r;
          float alpha = 0.0f, depth = 0.0f, used_ds = 0.0f;
          // The true pixel ray's closest point and distance to the centre,
          // for the exact-d and exact-centre budget switches.
          float tc_exact = 0.0f, d2_exact = 0.0f;
          if (opt.exact_d || opt.exact_centre) {
            const float inv_sec = 1.0f / pr.sec;
            const vec3f v(pr.sx * inv_sec, pr.sy * inv_sec, -inv_sec);
            tc_exact = glm::dot(sp.p, v);
            const vec3f l = sp.p - tc_exact * v;
            d2_exact = glm::dot(l, l);
          }
          switch (method) {
            case SplatMethod::planar:
            case SplatMethod::soft: {  // Q on the quad through the centre
              const float zq = -sp.p.z;
              const float dx = zq * pr.sx - sp.p.x, dy = zq * pr.sy - sp.p.y;
              const float d2 = opt.exact_d ? d2_exact : dx * dx + dy * dy;
              const float ql = zq * pr.sec;
              if (d2 >= r * r) return;  // outside the disc
              if (ql > Ds) {            // the depth test fails: a fragment with alpha 0
                if (log) log->push_back(SplatFragment{x, y, sp.system, sp.index, 0.0f, 0.0f});
                return;
              }
              const float d = std::sqrt(d2);
              const float w = std::sqrt(r * r - d2);
              used_ds = 2.0f * w;
              depth = sp.tau * (1.0f - d * sp.inv_r) * used_ds;
              alpha = 1.0f - std::exp(-depth);  // as a shader would: exp, not expm1
              if (method == SplatMethod::soft) {
                alpha *= std::clamp((Ds - ql) / fade, 0.0f, 1.0f);
                depth = -std::log1p(-std::min(alpha, 0.999999f));
              }
              break;
            }
            case SplatMethod::spherical_article: {  // Q on the far quad; d from xy
              const float zq = -sp.p.z + r;
              const float dx = sp.p.x - zq * pr.sx, dy = sp.p.y - zq * pr.sy;
              const float d2 = opt.exact_d ? d2_exact : dx * dx + dy * dy;
              if (d2 >= r * r) return;
              const float d = std::sqrt(d2);
              const float Ql = opt.exact_centre ? tc_exact : zq * pr.sec;
              const float fmin = f_near * (zq * pr.sec) / zq;
              const float w = std::sqrt(r * r - d2);
              const float F = Ql - w, B = Ql + w;
              const float ds = std::min(Ds, B) - std::max(fmin, F);  // not clamped: may be negative
              used_ds = ds;
              depth = sp.tau * (1.0f - d * sp.inv_r) * ds;
              alpha = 1.0f - std::exp(-depth);
              break;
            }
            case SplatMethod::spherical: {  // far quad drawn, Q on the centre plane
              const float zq = -sp.p.z;
              const float dx = zq * pr.sx - sp.p.x, dy = zq * pr.sy - sp.p.y;
              const float d2 = opt.exact_d ? d2_exact : dx * dx + dy * dy;
              if (d2 >= r * r) return;
              const float d = std::sqrt(d2);
              const float Ql = opt.exact_centre ? tc_exact : zq * pr.sec;
              const float w = std::sqrt(r * r - d2);
              const float ds = std::max(0.0f, std::min(Ds, Ql + w) - std::max(f_near * pr.sec, Ql - w));
              used_ds = ds;
              depth = sp.tau * (1.0f - d * sp.inv_r) * ds;
              alpha = 1.0f - std::exp(-depth);
              break;
            }
            case SplatMethod::spherical_exact: {  // the true pixel ray
              const float inv_sec = 1.0f / pr.sec;
              const vec3f v(pr.sx * inv_sec, pr.sy * inv_sec, -inv_sec);
              const float tc = glm::dot(sp.p, v);
              const vec3f l = sp.p - tc * v;
              const float d2 = glm::dot(l, l);
              if (d2 >= r * r) return;
              const float d = std::sqrt(d2);
              const float w = std::sqrt((r - d) * (r + d));
              const float ds = std::max(0.0f, std::min(Ds, tc + w) - std::max(f_near * pr.sec, tc - w));
              used_ds = ds;
              depth = sp.tau * (1.0f - d * sp.inv_r) * ds;
              alpha = 1.0f - std::exp(-depth);
              break;
            }
          }
          if (log) log->push_back(SplatFragment{x, y, sp.system, sp.index, used_ds, alpha});
          // The optical depth the fragment computed counts even where its
          // alpha rounds to 0 in float (tau ~ 1e-8 particles).
          tg.tau[px] += depth;
          if (alpha == 0.0f) return;
          ++contrib;
          const float phase = opt.phase_table ? phase_tables[size_t(sp.phase)].lookup(pr.cos_theta)
                                              : float(phase_cornette_shanks(pr.cos_theta, sp.g));
          const vec3f S = sp.scatter * phase + sp.base;
          float* L = &tg.L[3 * px];
          for (int c = 0; c < 3; ++c) L[c] = L[c] * (1.0f - alpha) + alpha * S[c];
          tg.T[px] *= 1.0f - alpha;
          if (opt.target_8bit) {
            for (int c = 0; c < 3; ++c) L[c] = quantize8(L[c]);
            tg.T[px] = quantize8(tg.T[px]);
          }
          tg.hits[px] += 1.0f;
        };
        if (sp.rect) {
          for (int y = std::max(y0, sp.y0); y < std::min(y1, sp.y1); ++y)
            for (int x = sp.x0; x < sp.x1; ++x) shade(x, y);
        } else {
          for (int k = 0; k < sp.ntri; ++k)
            raster_triangle(sp.tri[k][0], sp.tri[k][1], sp.tri[k][2], tg.w, y0, y1, [&](const Fragment& f) { shade(f.x, f.y); });
        }
      }
      band_frags[size_t(band)] = frags;
      band_contrib[size_t(band)] = contrib;
    }
  });
  for (int b = 0; b < bands; ++b) {
    st.fragments += band_frags[size_t(b)];
    st.fragments_contributing += band_contrib[size_t(b)];
  }
  if (fragment_log) {  // bands in order: the same log for any thread count
    fragment_log->clear();
    for (const auto& l : band_log) fragment_log->insert(fragment_log->end(), l.begin(), l.end());
  }

  // 5. Composition over the opaque image, upsampling the target.
  ChannelImage img;
  img.width = width;
  img.height = height;
  img.names = {"R", "G", "B", "A", "distance", "tau", "transmittance", "hits", "fragments"};
  const size_t nch = img.names.size();
  img.data.assign(size_t(width) * size_t(height) * nch, 0.0f);
  // Target coordinates of output pixel centres (texel centres at +0.5),
  // per column and per row: u = (x + 0.5) / s - 0.5.
  struct Tap {
    int i0, i1, nearest;
    float f;
  };
  auto taps = [&](int n_out, int n_tg) {
    std::vector<Tap> t(static_cast<size_t>(n_out));
    for (int x = 0; x < n_out; ++x) {
      const double u = (x + 0.5) / s - 0.5;
      const int i = int(std::floor(u));
      t[size_t(x)] = Tap{std::clamp(i, 0, n_tg - 1), std::clamp(i + 1, 0, n_tg - 1), std::clamp(int(std::floor(u + 0.5)), 0, n_tg - 1),
                         float(u - i)};
    }
    return t;
  };
  const std::vector<Tap> tx = taps(width, tg.w), ty = taps(height, tg.h);
  tbb::parallel_for(tbb::blocked_range<int>(0, height, 8), [&](const tbb::blocked_range<int>& range) {
    for (int y = range.begin(); y != range.end(); ++y)
      for (int x = 0; x < width; ++x) {
        const size_t opx = size_t(y) * size_t(width) + size_t(x);
        float L[3], T, tau, hits, nfrag;
        if (s == 1) {
          const size_t tp = opx;
          for (int c = 0; c < 3; ++c) L[c] = tg.L[3 * tp + size_t(c)];
          T = tg.T[tp]; tau = tg.tau[tp]; hits = tg.hits[tp]; nfrag = tg.frags[tp];
        } else {
          const Tap& a = tx[size_t(x)];
          const Tap& b = ty[size_t(y)];
          const size_t r0 = size_t(b.i0) * size_t(tg.w), r1 = size_t(b.i1) * size_t(tg.w);
          const size_t t00 = r0 + size_t(a.i0), t10 = r0 + size_t(a.i1), t01 = r1 + size_t(a.i0), t11 = r1 + size_t(a.i1);
          const float fx = a.f, fy = b.f;
          float w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
          if (opt.upsample == Upsample::nearest_depth) {
            // Cantlay (GPU Gems 3, ch. 23): where the four texels' distances
            // disagree with this pixel's by more than 1%, take the texel
            // whose distance is nearest instead of the bilinear mix.
            const float d = opaque.distance[opx];
            const size_t ts[4] = {t00, t10, t01, t11};
            float worst = 0.0f, best = inf;
            int pick = 0;
            for (int k = 0; k < 4; ++k) {
              const float dk = tg.dist[ts[k]];
              const float diff = (std::isinf(d) && std::isinf(dk)) ? 0.0f : std::fabs(dk - d);
              worst = std::max(worst, std::isfinite(diff) ? diff : float(inf));
              if (diff < best) { best = diff; pick = k; }
            }
            if (!(worst <= 0.01f * (std::isfinite(d) ? d : 0.0f))) {
              w00 = w10 = w01 = w11 = 0.0f;
              (pick == 0 ? w00 : pick == 1 ? w10 : pick == 2 ? w01 : w11) = 1.0f;
            }
          }
          for (int c = 0; c < 3; ++c)
            L[c] = w00 * tg.L[3 * t00 + size_t(c)] + w10 * tg.L[3 * t10 + size_t(c)] + w01 * tg.L[3 * t01 + size_t(c)] + w11 * tg.L[3 * t11 + size_t(c)];
          T = w00 * tg.T[t00] + w10 * tg.T[t10] + w01 * tg.T[t01] + w11 * tg.T[t11];
          tau = w00 * tg.tau[t00] + w10 * tg.tau[t10] + w01 * tg.tau[t01] + w11 * tg.tau[t11];
          const size_t nearest = size_t(b.nearest) * size_t(tg.w) + size_t(a.nearest);
          hits = tg.hits[nearest];
          nfrag = tg.frags[nearest];
        }
        float* o = &img.data[opx * nch];
        for (int c = 0; c < 3; ++c) o[c] = opaque.rgb[3 * opx + size_t(c)] * T + L[c];
        o[3] = 1.0f - T;
        o[4] = opaque.distance[opx];
        o[5] = tau;
        o[6] = T;
        o[7] = hits;
        o[8] = nfrag;
      }
  });
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stats_out) *stats_out = st;
  return img;
}

}  // namespace sbv
