#include "metrics/metrics.h"

#include "scene/animation.h"
#include "shade/detail.h"
#include "shade/volume.h"
#include "util/error.h"
#include "util/radix_sort.h"
#include "util/uninitialized.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace sbv {

namespace {

// kth_smallest with the keys' range known (lo and hi: the smallest and
// largest key among the values): a histogram of the keys' leading bits
// over that range (one pass), then each k selected among the values of
// its bucket only (a second pass gathers them): the same values a sort
// would put at k.
void kth_smallest_in(const double* first, size_t size, uint64_t lo, uint64_t hi, const size_t* k, int n, double* out) {
  if (size == 0 || n <= 0) return;
  const double* const last = first + size;
  // About one bucket per value, at most 2^12: a histogram that stays in
  // the L1 cache (2^16 buckets, half a megabyte, made the counting pass
  // miss on most values), a bucket of a few thousand values to select in.
  int bits = 4;
  while (bits < 12 && (size_t(1) << bits) < size) ++bits;
  int shift = 0;
  while (((hi - lo) >> shift) >= (uint64_t(1) << bits)) ++shift;
  std::vector<size_t> count(size_t(1) << bits, 0);
  for (const double* v = first; v != last; ++v) ++count[size_t((radix_key(*v) - lo) >> shift)];
  const size_t m = static_cast<size_t>(n);
  std::vector<size_t> bucket(m), before(m);
  for (int i = 0; i < n; ++i) {
    size_t acc = 0, b = 0;
    while (acc + count[b] <= k[i]) acc += count[b++];
    bucket[size_t(i)] = b;
    before[size_t(i)] = acc;
  }
  std::vector<std::vector<double>> in(m);
  for (int i = 0; i < n; ++i) {
    bool shared = false;  // a bucket two ks fall in is gathered once
    for (int j = 0; j < i; ++j) shared |= bucket[size_t(j)] == bucket[size_t(i)];
    if (!shared) in[size_t(i)].reserve(count[bucket[size_t(i)]]);
  }
  for (const double* p = first; p != last; ++p) {
    const double v = *p;
    const size_t b = size_t((radix_key(v) - lo) >> shift);
    for (int i = 0; i < n; ++i)
      if (b == bucket[size_t(i)]) {
        in[size_t(i)].push_back(v);
        break;
      }
  }
  for (int i = 0; i < n; ++i) {
    int owner = 0;  // the first k of this bucket holds its values
    while (bucket[size_t(owner)] != bucket[size_t(i)]) ++owner;
    std::vector<double>& b = in[size_t(owner)];
    const size_t r = k[i] - before[size_t(i)];
    std::nth_element(b.begin(), b.begin() + ptrdiff_t(r), b.end());
    out[i] = b[r];
  }
}

}  // namespace

void kth_smallest(const std::vector<double>& values, const size_t* k, int n, double* out) {
  uint64_t lo = UINT64_MAX, hi = 0;
  for (double v : values) {
    const uint64_t key = radix_key(v);
    lo = std::min(lo, key);
    hi = std::max(hi, key);
  }
  kth_smallest_in(values.data(), values.size(), lo, hi, k, n, out);
}

namespace {

// Stats of the values in `finite`, which are kept there in order once the
// non-finite ones are left out (in place: the caller's vector, or a copy),
// the pixel of value i from `at(i)`.
template <class Values, class At>
ErrorStats stats_in_place(Values& finite, At&& at) {
  ErrorStats s;
  double sum = 0, sum2 = 0, lowest = inf, highest = -inf;
  size_t kept = 0;
  for (size_t i = 0; i < finite.size(); ++i) {
    const double v = finite[i];
    if (std::isnan(v)) { ++s.nan; continue; }
    if (std::isinf(v)) { ++s.inf; continue; }
    finite[kept++] = v;
    sum += v;
    sum2 += v * v;
    lowest = std::min(lowest, v);
    highest = std::max(highest, v);
    if (v > s.max || s.max_x < 0) {
      s.max = v;
      const PixelXY p = at(i);
      s.max_x = p.x;
      s.max_y = p.y;
    }
  }
  finite.resize(kept);
  s.count = kept;
  if (s.count == 0) { s.max_x = s.max_y = -1; return s; }
  s.mean = sum / double(s.count);
  s.rmse = std::sqrt(sum2 / double(s.count));
  const double q[3] = {0.50, 0.95, 0.99};
  size_t k[3];
  for (int i = 0; i < 3; ++i) k[i] = std::min(finite.size() - 1, size_t(std::floor(q[i] * double(finite.size() - 1) + 0.5)));
  double v[3];
  kth_smallest_in(finite.data(), finite.size(), radix_key(lowest), radix_key(highest), k, 3, v);
  s.p50 = v[0];
  s.p95 = v[1];
  s.p99 = v[2];
  return s;
}

}  // namespace

ErrorStats error_stats(const Plane<double>& e) {
  const size_t w = size_t(std::max(1, e.width));
  std::vector<double> values = e.data;
  return stats_in_place(values, [&](size_t i) { return PixelXY{int(i % w), int(i / w)}; });
}

double finite_rmse(const Plane<double>& errors) {
  double sum2 = 0;
  size_t count = 0;
  for (const double v : errors.data) {
    if (!std::isfinite(v)) continue;
    sum2 += v * v;
    ++count;
  }
  return count ? std::sqrt(sum2 / double(count)) : 0.0;
}

ErrorStats error_stats(const std::vector<double>& values, const std::vector<PixelXY>& where) {
  std::vector<double> copy = values;
  return stats_in_place(copy, [&](size_t i) { return where[i]; });
}

nlohmann::json to_json(const ErrorStats& s) {
  return {{"count", s.count}, {"nan", s.nan}, {"inf", s.inf}, {"nonfinite", s.nan + s.inf}, {"mean", s.mean},
          {"rmse", s.rmse}, {"max", s.max}, {"max_pixel", {s.max_x, s.max_y}}, {"p50", s.p50}, {"p95", s.p95}, {"p99", s.p99}};
}

namespace {
int need_channel(const ChannelImage& img, const char* name) {
  const int c = img.channel(name);
  if (c < 0) throw Error({"", name}, std::string("image lacks channel ") + name);
  return c;
}
}  // namespace

Plane<double> channel_error(const ChannelImage& m, const char* name, const ChannelImage& ref, const char* ref_name) {
  const int cm = need_channel(m, name), cr = need_channel(ref, ref_name);
  Plane<double> e(m.width, m.height);
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      const double a = m.at(x, y, cm), b = ref.at(x, y, cr);
      // Both infinite the same way (no surface in either) is agreement.
      e(x, y) = (std::isinf(a) && a == b) ? 0.0 : std::abs(a - b);
    }
  return e;
}

Plane<double> radiance_error(const ChannelImage& m, const ChannelImage& ref, const char* ref_prefix) {
  const std::string p(ref_prefix);
  const int r = need_channel(m, "R"), g = need_channel(m, "G"), b = need_channel(m, "B");
  const int rr = need_channel(ref, (p + "R").c_str()), rg = need_channel(ref, (p + "G").c_str()), rb = need_channel(ref, (p + "B").c_str());
  Plane<double> e(m.width, m.height);
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      const double dr = m.at(x, y, r) - ref.at(x, y, rr), dg = m.at(x, y, g) - ref.at(x, y, rg), db = m.at(x, y, b) - ref.at(x, y, rb);
      e(x, y) = std::sqrt((dr * dr + dg * dg + db * db) / 3.0);
    }
  return e;
}

Plane<vec3f> rgb_plane(const ChannelImage& img) {
  const int r = need_channel(img, "R"), g = need_channel(img, "G"), b = need_channel(img, "B");
  Plane<vec3f> p(img.width, img.height);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) p(x, y) = vec3f(img.at(x, y, r), img.at(x, y, g), img.at(x, y, b));
  return p;
}

Plane<float> channel_plane(const ChannelImage& img, const char* name) {
  const int c = need_channel(img, name);
  Plane<float> p(img.width, img.height);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) p(x, y) = img.at(x, y, c);
  return p;
}

double psnr(double rmse, double peak) { return rmse > 0 ? 20.0 * std::log10(peak / rmse) : inf; }

int flat_particle_id(const Scene& scene, int system, int index) {
  int off = 0;
  for (int s = 0; s < system; ++s) off += int(scene.particles[size_t(s)].positions.size());
  return off + index;
}

std::vector<ExactPair> exact_pairs(const Scene& scene, const View& view, double t, const Plane<float>& distance) {
  const auto ps = view_particles(scene, scene_pose(scene, t), view, nullptr);  // in flat-id order
  // Particles binned by bands of rows; each band makes its pairs row by
  // row, a row's sorted by x with a stable counting sort (particles stay in
  // id order within a pixel): (y, x, particle) order with no global sort.
  constexpr int kBandRows = 8;
  const int bands = (view.height + kBandRows - 1) / kBandRows;
  std::vector<PixelRect> bounds(ps.size());
  std::vector<int> ids(ps.size());
  std::vector<std::vector<uint32_t>> in_band(size_t(std::max(bands, 0)));
  for (size_t i = 0; i < ps.size(); ++i) {
    bounds[i] = sphere_raster_bounds(view, ps[i].p, ps[i].r);
    ids[i] = flat_particle_id(scene, ps[i].system, ps[i].index);
    if (bounds[i].y0 >= bounds[i].y1 || bounds[i].x0 >= bounds[i].x1) continue;
    for (int b = bounds[i].y0 / kBandRows; b <= (bounds[i].y1 - 1) / kBandRows; ++b) in_band[size_t(b)].push_back(uint32_t(i));
  }
  std::vector<std::vector<ExactPair>> per_band(in_band.size());
  tbb::parallel_for(size_t(0), in_band.size(), [&](size_t b) {
    std::vector<ExactPair>& out = per_band[b];
    std::vector<ExactPair> sorted;
    std::vector<uint32_t> start(size_t(view.width) + 1);
    const int y1 = std::min(view.height, int(b + 1) * kBandRows);
    for (int y = int(b) * kBandRows; y < y1; ++y) {
      const size_t row = out.size();  // the row's pairs are out[row, end): (particle, x) order, then sorted by x
      for (uint32_t i : in_band[b]) {
        const PixelRect& r = bounds[i];
        if (y < r.y0 || y >= r.y1) continue;
        const ViewParticle& p = ps[i];
        for (int x = r.x0; x < r.x1; ++x) {
          const vec3 v = camera_ray_direction(view, x + 0.5, y + 0.5);
          const SphereChord ch = ray_sphere_chord(p.p, p.r, v);
          if (!ch.hit) continue;
          const double t_near = view.znear / -v.z;
          if (!(ch.tc + ch.w > t_near)) continue;  // wholly in front of the near plane on this ray
          const double D = distance(x, y);
          const double ds = clip_chord(ch, t_near, std::isfinite(D) ? D : inf).length;
          const double tau = p.detail ? p.tau * detail_density_factor(*p.detail, detail_on_view_ray(scene, p, v, t)) : p.tau;
          out.push_back(ExactPair{x, y, ids[i], ds, -std::expm1(-tau * (p.r - ch.d) / p.r * ds), ch.d, ch.tc - ch.w, ch.tc + ch.w});
        }
      }
      std::fill(start.begin(), start.end(), 0u);
      for (size_t k = row; k < out.size(); ++k) ++start[size_t(out[k].x) + 1];
      for (size_t x = 1; x < start.size(); ++x) start[x] += start[x - 1];
      sorted.resize(out.size() - row);
      for (size_t k = row; k < out.size(); ++k) sorted[start[size_t(out[k].x)]++] = out[k];
      std::copy(sorted.begin(), sorted.end(), out.begin() + ptrdiff_t(row));
    }
  });
  // The bands concatenated in order, in parallel, each freed once copied.
  std::vector<size_t> offset(per_band.size() + 1, 0);
  for (size_t b = 0; b < per_band.size(); ++b) offset[b + 1] = offset[b] + per_band[b].size();
  std::vector<ExactPair> out(offset.back());
  tbb::parallel_for(size_t(0), per_band.size(), [&](size_t b) {
    std::copy(per_band[b].begin(), per_band[b].end(), out.begin() + ptrdiff_t(offset[b]));
    std::vector<ExactPair>().swap(per_band[b]);
  });
  return out;
}

FragmentMetrics fragment_metrics(const Scene& scene, const View& view, const std::vector<SplatFragment>& log,
                                 const std::vector<ExactPair>& exact) {
  FragmentMetrics fm;
  fm.fragments = log.size();
  if (log.size() >= size_t(UINT32_MAX)) throw Error({"", "fragment log"}, "more than 2^32 fragments", ErrorKind::size);
  // The log bucketed by pixel (counting sort), each pixel's fragments in
  // (particle, log index) order: a pair matches the first fragment of its
  // particle at its pixel, found by binary search within the pixel.
  const size_t pixels = size_t(view.width) * size_t(view.height);
  auto pixel_of = [&](int x, int y) { return size_t(y) * size_t(view.width) + size_t(x); };
  std::vector<uint32_t> start(pixels + 1, 0);
  for (const SplatFragment& f : log) {
    if (f.x < 0 || f.y < 0 || f.x >= view.width || f.y >= view.height) throw Error({"", "fragment log"}, "a fragment outside the particle target", ErrorKind::size);
    ++start[pixel_of(f.x, f.y) + 1];
  }
  for (size_t p = 1; p <= pixels; ++p) start[p] += start[p - 1];
  // Each entry carries what the match reads (ds, alpha), so that the
  // match, which walks pixels in order, never reads the log at random.
  struct PixelFragment {
    int particle;    // flat particle id
    uint32_t index;  // in the log
    float ds, alpha;
    bool operator<(const PixelFragment& o) const { return particle != o.particle ? particle < o.particle : index < o.index; }
  };
  std::vector<PixelFragment> by_pixel(log.size());
  {
    // Each system's flat id offset once (a fragment's id is its system's
    // offset plus its index), not once per fragment.
    std::vector<int> offset(scene.particles.size());
    for (size_t s = 0; s < offset.size(); ++s) offset[s] = flat_particle_id(scene, int(s), 0);
    std::vector<uint32_t> next(start.begin(), start.end() - 1);
    for (size_t i = 0; i < log.size(); ++i) {
      const SplatFragment& f = log[i];
      if (f.system < 0 || size_t(f.system) >= scene.particles.size()) throw Error({"", "fragment log"}, "a fragment of no particle system", ErrorKind::size);
      by_pixel[next[pixel_of(f.x, f.y)]++] = {offset[size_t(f.system)] + f.index, uint32_t(i), f.ds, f.alpha};
    }
  }
  tbb::parallel_for(size_t(0), pixels, [&](size_t p) {
    if (start[p + 1] - start[p] > 1) std::sort(by_pixel.begin() + start[p], by_pixel.begin() + start[p + 1]);
  });
  // The errors of matched pairs, and which exact pair each came from (one
  // index list serves ds_abs and alpha, which every match adds to). A pair
  // adds at most one entry to each: sized for all of them, not filled
  // (pages never written are never touched), written by index and cut to
  // what was written.
  if (exact.size() >= size_t(UINT32_MAX)) throw Error({"", "exact pairs"}, "more than 2^32 exact pairs", ErrorKind::size);
  UninitializedVector<double> ds_abs(exact.size()), ds_rel(exact.size()), al(exact.size());
  UninitializedVector<uint32_t> from_all(exact.size()), from_rel(exact.size());
  size_t n_all = 0, n_rel = 0;
  std::vector<char> matched(log.size(), 0);  // by position in by_pixel
  int last_missed_x = -1, last_missed_y = -1;
  for (size_t ei = 0; ei < exact.size(); ++ei) {
    const ExactPair& e = exact[ei];
    const size_t p = pixel_of(e.x, e.y);
    const auto first = by_pixel.begin() + start[p], last = by_pixel.begin() + start[p + 1];
    const auto it = std::lower_bound(first, last, PixelFragment{e.particle, 0u, 0.0f, 0.0f});
    const bool found = it != last && it->particle == e.particle;
    if (e.ds > 0) ++fm.exact_pairs;
    if (!found) {
      if (e.ds > 0) {
        ++fm.missed_pairs;
        if (e.x != last_missed_x || e.y != last_missed_y) ++fm.missed_pixels;
        last_missed_x = e.x;
        last_missed_y = e.y;
      }
      continue;
    }
    const PixelFragment& f = *it;
    matched[size_t(it - by_pixel.begin())] = 1;
    ds_abs[n_all] = std::abs(double(f.ds) - e.ds);
    al[n_all] = std::abs(double(f.alpha) - e.alpha);
    from_all[n_all++] = uint32_t(ei);
    if (e.ds > 0) {
      ds_rel[n_rel] = std::abs(double(f.ds) - e.ds) / e.ds;
      from_rel[n_rel++] = uint32_t(ei);
    }
  }
  ds_abs.resize(n_all);
  al.resize(n_all);
  from_all.resize(n_all);
  ds_rel.resize(n_rel);
  from_rel.resize(n_rel);
  for (size_t i = 0; i < log.size(); ++i) {
    if (log[i].alpha < 0) ++fm.negative_alpha;
    if (!matched[i] && by_pixel[i].alpha != 0.0f) ++fm.extra_fragments;  // the exact ray misses this sphere
  }
  auto pixel_of_pair = [&](const UninitializedVector<uint32_t>& from) {
    return [&](size_t i) { return PixelXY{exact[from[i]].x, exact[from[i]].y}; };
  };
  fm.ds_abs = stats_in_place(ds_abs, pixel_of_pair(from_all));
  fm.ds_rel = stats_in_place(ds_rel, pixel_of_pair(from_rel));
  fm.alpha = stats_in_place(al, pixel_of_pair(from_all));
  return fm;
}

nlohmann::json to_json(const FragmentMetrics& f) {
  return {{"fragments", f.fragments}, {"ds_abs", to_json(f.ds_abs)}, {"ds_rel", to_json(f.ds_rel)}, {"alpha", to_json(f.alpha)},
          {"negative_alpha", f.negative_alpha}, {"coverage_missed_pairs", f.missed_pairs},
          {"coverage_missed_pixels", f.missed_pixels}, {"exact_pairs", f.exact_pairs},
          {"coverage_missed_fraction", f.exact_pairs ? double(f.missed_pairs) / double(f.exact_pairs) : 0.0},
          {"extra_fragments", f.extra_fragments}};
}

Plane<char> surface_cut_mask(const std::vector<ExactPair>& exact, const Plane<float>& distance) {
  // A pair's chord is cut by the surface where D lies inside it.
  Plane<char> mask(distance.width, distance.height, 0);
  for (const ExactPair& e : exact) {
    const double D = distance(e.x, e.y);
    if (std::isfinite(D) && e.t0 < D && D < e.t1) mask(e.x, e.y) = 1;
  }
  return mask;
}

Worst clipping_score(const ChannelImage& m, const ChannelImage& ref, const Plane<char>& mask) {
  const int cm = need_channel(m, "A"), cr = need_channel(ref, "A");
  Worst w;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x)
      for (int k = 0; k < 2; ++k) {
        const int x2 = x + (k == 0), y2 = y + (k == 1);
        if (x2 >= m.width || y2 >= m.height) continue;
        if (!mask(x, y) || !mask(x2, y2)) continue;
        const double jm = std::abs(double(m.at(x, y, cm)) - m.at(x2, y2, cm));
        const double jr = std::abs(double(ref.at(x, y, cr)) - ref.at(x2, y2, cr));
        if (jm - jr > w.score) w = Worst{jm - jr, {x, y}};
      }
  return w;
}

Worst popping_score(const ChannelImage& m0, const ChannelImage& m1, const ChannelImage& r0, const ChannelImage& r1) {
  const int cm = need_channel(m0, "A"), cr = need_channel(r0, "A");
  Worst w;
  for (int y = 0; y < m0.height; ++y)
    for (int x = 0; x < m0.width; ++x) {
      const double e = std::abs(double(m1.at(x, y, cm)) - m0.at(x, y, cm)) - std::abs(double(r1.at(x, y, cr)) - r0.at(x, y, cr));
      if (e > w.score) w = Worst{e, {x, y}};
    }
  return w;
}

}  // namespace sbv
