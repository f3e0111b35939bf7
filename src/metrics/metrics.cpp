#include <sbv/metrics/metrics.h>

#include <sbv/scene/animation.h>
#include <sbv/shade/detail.h>
#include <sbv/shade/volume.h>
#include <sbv/trace/sphere_bins.h>
#include <sbv/util/error.h>
#include <sbv/util/radix_sort.h>
#include <sbv/util/uninitialized.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <tuple>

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

// Stats of values taken one at a time: the sums, extremes and non-finite
// counts as they come (add), the percentiles at the end (finish) from the
// finite values the caller kept, in order.
class StatsAccumulator {
 public:
  // Counts v; true when it is finite (the caller keeps it). The pixel of
  // the largest so far comes from at(), called only when v is a new max.
  template <class At>
  bool add(double v, At&& at) {
    if (!std::isfinite(v)) {
      ++(std::isnan(v) ? s_.nan : s_.inf);
      if (s_.nonfinite_x < 0) {
        const PixelXY p = at();
        s_.nonfinite_x = p.x;
        s_.nonfinite_y = p.y;
      }
      return false;
    }
    sum_ += v;
    sum2_ += v * v;
    lowest_ = std::min(lowest_, v);
    highest_ = std::max(highest_, v);
    if (v > s_.max || s_.max_x < 0) {
      s_.max = v;
      const PixelXY p = at();
      s_.max_x = p.x;
      s_.max_y = p.y;
    }
    return true;
  }
  // `finite`: the values add() called finite, in order (reordered here).
  ErrorStats finish(double* finite, size_t count) {
    ErrorStats s = s_;
    s.count = count;
    if (s.count == 0) { s.max_x = s.max_y = -1; return s; }
    s.mean = sum_ / double(s.count);
    s.rmse = std::sqrt(sum2_ / double(s.count));
    const double q[3] = {0.50, 0.95, 0.99};
    size_t k[3];
    for (int i = 0; i < 3; ++i) k[i] = std::min(count - 1, size_t(std::floor(q[i] * double(count - 1) + 0.5)));
    double v[3];
    kth_smallest_in(finite, count, radix_key(lowest_), radix_key(highest_), k, 3, v);
    s.p50 = v[0];
    s.p95 = v[1];
    s.p99 = v[2];
    return s;
  }

 private:
  ErrorStats s_;
  double sum_ = 0, sum2_ = 0, lowest_ = inf, highest_ = -inf;
};

// Stats of the values in `finite`, which are kept there in order once the
// non-finite ones are left out (in place: the caller's vector, or a copy),
// the pixel of value i from `at(i)`.
template <class Values, class At>
ErrorStats stats_in_place(Values& finite, At&& at) {
  StatsAccumulator acc;
  size_t kept = 0;
  for (size_t i = 0; i < finite.size(); ++i) {
    const double v = finite[i];
    if (acc.add(v, [&] { return at(i); })) finite[kept++] = v;
  }
  finite.resize(kept);
  return acc.finish(finite.data(), kept);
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
  nlohmann::json j = {{"count", s.count}, {"nan", s.nan}, {"inf", s.inf}, {"nonfinite", s.nan + s.inf}, {"mean", s.mean},
                      {"rmse", s.rmse}, {"max", s.max}, {"max_pixel", {s.max_x, s.max_y}}, {"p50", s.p50}, {"p95", s.p95}, {"p99", s.p99}};
  if (s.nan + s.inf > 0) j["nonfinite_pixel"] = {s.nonfinite_x, s.nonfinite_y};
  return j;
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

std::pair<int, int> particle_of_flat_id(const Scene& scene, int id) {
  int s = 0;
  for (; s + 1 < int(scene.particles.size()) && id >= int(scene.particles[size_t(s)].positions.size()); ++s) id -= int(scene.particles[size_t(s)].positions.size());
  return {s, id};
}

std::vector<ExactPair> exact_pairs(const Scene& scene, const View& view, double t, const Plane<float>& distance) {
  std::vector<ExactPair> out;
  exact_pairs(scene, view, t, distance, out);
  return out;
}

void exact_pairs(const Scene& scene, const View& view, double t, const Plane<float>& distance, std::vector<ExactPair>& out) {
  const auto ps = view_particles(scene, scene_pose(scene, t), view, nullptr);  // in flat-id order
  std::vector<int> ids(ps.size());
  for (size_t i = 0; i < ps.size(); ++i) ids[i] = flat_particle_id(scene, ps[i].system, ps[i].index);
  // Each pixel's candidates in flat-id order (the bins of the pixel-centre
  // rays), a band of rows at a time. Each band counts its rows' pairs,
  // then, once every row's place in `out` is known, makes them pixel after
  // pixel into its place: (y, x, particle) order with no sort, and no copy
  // of the pairs but `out`.
  const SphereBins bins(view, ps, 1, SphereBins::Order::index);
  std::vector<SphereBins::Cells> cells(size_t(bins.bands()));
  // The particles whose sphere the ray of pixel (x, y) crosses beyond the
  // near plane: hit(particle, ray direction, chord, near distance), in id order.
  auto crossings = [&](const SphereBins::Cells& c, int x, int y, auto&& hit) {
    const SphereBins::Span candidates = c.at(x, y);
    if (candidates.n == 0) return;
    const vec3 v = camera_ray_direction(view, x + 0.5, y + 0.5);
    const double t_near = view.znear / -v.z;
    for (size_t k = 0; k < candidates.n; ++k) {
      const unsigned i = candidates.ids[k];
      const SphereChord ch = ray_sphere_chord(ps[i].p, ps[i].r, v);
      if (!ch.hit) continue;
      if (!(ch.tc + ch.w > t_near)) continue;  // wholly in front of the near plane on this ray
      hit(i, v, ch, t_near);
    }
  };
  std::vector<size_t> row_start(size_t(std::max(view.height, 0)) + 1, 0);
  tbb::parallel_for(0, bins.bands(), [&](int b) {
    SphereBins::Cells& c = cells[size_t(b)];
    bins.fill(b, &c);
    for (int y = c.y0; y < c.y0 + c.rows; ++y) {
      size_t n = 0;
      for (int x = 0; x < view.width; ++x) crossings(c, x, y, [&](unsigned, const vec3&, const SphereChord&, double) { ++n; });
      row_start[size_t(y) + 1] = n;
    }
  });
  for (size_t y = 1; y < row_start.size(); ++y) row_start[y] += row_start[y - 1];
  // Storage that is too small is let go before its successor is taken,
  // with a quarter to spare: the next frames' slightly more pairs fit.
  const size_t n = row_start.back();
  if (out.capacity() < n) {
    std::vector<ExactPair>().swap(out);
    out.reserve(n + n / 4);
  }
  out.resize(n);
  tbb::parallel_for(0, bins.bands(), [&](int b) {
    SphereBins::Cells& c = cells[size_t(b)];
    for (int y = c.y0; y < c.y0 + c.rows; ++y) {
      ExactPair* into = out.data() + row_start[size_t(y)];
      for (int x = 0; x < view.width; ++x)
        crossings(c, x, y, [&](unsigned i, const vec3& v, const SphereChord& ch, double t_near) {
          const ViewParticle& p = ps[i];
          const double D = distance(x, y);
          const double ds = clip_chord(ch, t_near, std::isfinite(D) ? D : inf).length;
          const double tau = p.detail ? p.tau * detail_density_factor(*p.detail, detail_on_view_ray(scene, p, v, t)) : p.tau;
          *into++ = ExactPair{x, y, ids[i], ds, -std::expm1(-tau * (p.r - ch.d) / p.r * ds), ch.tc - ch.w, ch.tc + ch.w};
        });
    }
    c = SphereBins::Cells();  // freed as soon as the band is done
  });
}

PairIndex index_pairs(const View& view, const std::vector<ExactPair>& exact) {
  if (exact.size() >= size_t(UINT32_MAX)) throw Error({"", "exact pairs"}, "more than 2^32 exact pairs", ErrorKind::size);
  PairIndex ix;
  ix.width = view.width;
  ix.height = view.height;
  ix.start.assign(size_t(view.width) * size_t(view.height) + 1, 0);
  ix.particle.resize(exact.size());
  for (size_t i = 0; i < exact.size(); ++i) {
    const ExactPair& e = exact[i];
    if (e.x < 0 || e.y < 0 || e.x >= view.width || e.y >= view.height) throw Error({"", "exact pairs"}, "a pair outside the particle target", ErrorKind::size);
    if (i > 0) {
      const ExactPair& b = exact[i - 1];
      if (std::make_tuple(b.y, b.x, b.particle) >= std::make_tuple(e.y, e.x, e.particle))
        throw Error({"", "exact pairs"}, "pairs not in strictly increasing (y, x, particle) order, as exact_pairs makes them");
    }
    ++ix.start[size_t(e.y) * size_t(view.width) + size_t(e.x) + 1];
    ix.particle[i] = e.particle;
  }
  for (size_t p = 1; p < ix.start.size(); ++p) ix.start[p] += ix.start[p - 1];
  return ix;
}

FragmentMetrics fragment_metrics(const Scene& scene, const View& view, const std::vector<SplatFragment>& log,
                                 const std::vector<ExactPair>& exact) {
  return fragment_metrics(scene, view, std::vector<FragmentSpan>{{log.data(), log.size()}}, exact, index_pairs(view, exact));
}

FragmentMetrics fragment_metrics(const Scene& scene, const View& view, const std::vector<FragmentSpan>& log,
                                 const std::vector<ExactPair>& exact, const PairIndex& index) {
  FragmentMetrics fm;
  for (const FragmentSpan& s : log) fm.fragments += s.size;
  if (fm.fragments >= size_t(UINT32_MAX)) throw Error({"", "fragment log"}, "more than 2^32 fragments", ErrorKind::size);
  if (index.width != view.width || index.height != view.height || index.particle.size() != exact.size())
    throw Error({"", "exact pairs"}, "the pair index is not of these pairs and this view");
  // A fragment, taken in log order, finds its pair by binary search among
  // its pixel's (the index) and matches it unless an earlier fragment of
  // that particle did: a pair matches the first fragment of its particle
  // at its pixel. The log is read once, in order (no copy bucketed by
  // pixel), and a band of the log touches the pairs of its rows only: the
  // search reads the index's particles (4 bytes a pair, not a whole
  // ExactPair), which then stay in cache.
  auto pixel_of = [&](int x, int y) { return size_t(y) * size_t(view.width) + size_t(x); };
  const std::vector<uint32_t>& start = index.start;
  const std::vector<int>& particle_of = index.particle;
  // What the match reads of its fragment, by pair; `matched` says which
  // were written.
  UninitializedVector<float> frag_ds(exact.size()), frag_alpha(exact.size());
  std::vector<char> matched(exact.size(), 0);
  {
    // Each system's flat id offset once (a fragment's id is its system's
    // offset plus its index), not once per fragment.
    std::vector<int> offset(scene.particles.size());
    for (size_t s = 0; s < offset.size(); ++s) offset[s] = flat_particle_id(scene, int(s), 0);
    auto match = [&](const SplatFragment& f) {
      if (f.x < 0 || f.y < 0 || f.x >= view.width || f.y >= view.height) throw Error({"", "fragment log"}, "a fragment outside the particle target", ErrorKind::size);
      if (f.system < 0 || size_t(f.system) >= scene.particles.size()) throw Error({"", "fragment log"}, "a fragment of no particle system", ErrorKind::size);
      if (f.index < 0 || size_t(f.index) >= scene.particles[size_t(f.system)].positions.size())
        throw Error({"", "fragment log"}, "a fragment of no particle of its system", ErrorKind::size);
      if (f.alpha < 0) ++fm.negative_alpha;
      const int particle = offset[size_t(f.system)] + f.index;
      const size_t p = pixel_of(f.x, f.y);
      // The first pair of `particle` or later at p, by a binary search
      // without branches (a pixel holds a dozen pairs, in no order the
      // branch predictor could learn): the answer stays in [lo, lo + n].
      size_t lo = start[p], n = start[p + 1] - start[p];
      while (n > 1) {
        const size_t half = n / 2;
        lo = particle_of[lo + half - 1] < particle ? lo + half : lo;
        n -= half;
      }
      lo += n == 1 && particle_of[lo] < particle;
      if (lo < start[p + 1] && particle_of[lo] == particle && !matched[lo]) {
        matched[lo] = 1;
        frag_ds[lo] = f.ds;
        frag_alpha[lo] = f.alpha;
      } else if (f.alpha != 0.0f) {
        ++fm.extra_fragments;  // the exact ray misses this sphere (or an earlier fragment took its pair)
      }
    };
    for (const FragmentSpan& span : log)
      for (const SplatFragment* f = span.data; f != span.data + span.size; ++f) match(*f);
  }
  // The errors of matched pairs, their stats accumulated as they come, the
  // finite ones kept for the percentiles. A pair adds at most one value to
  // each: sized for all of them, not filled (pages never written are never
  // touched), the first n_* the values kept.
  UninitializedVector<double> ds_abs(exact.size()), ds_rel(exact.size()), al(exact.size());
  size_t n_abs = 0, n_rel = 0, n_al = 0;
  StatsAccumulator acc_abs, acc_rel, acc_al;
  int last_missed_x = -1, last_missed_y = -1;
  for (size_t ei = 0; ei < exact.size(); ++ei) {
    const ExactPair& e = exact[ei];
    if (e.ds > 0) ++fm.exact_pairs;
    if (!matched[ei]) {
      if (e.ds > 0) {
        ++fm.missed_pairs;
        if (e.x != last_missed_x || e.y != last_missed_y) ++fm.missed_pixels;
        last_missed_x = e.x;
        last_missed_y = e.y;
      }
      continue;
    }
    const auto here = [&] { return PixelXY{e.x, e.y}; };
    const double d_abs = std::abs(double(frag_ds[ei]) - e.ds), d_al = std::abs(double(frag_alpha[ei]) - e.alpha);
    if (acc_abs.add(d_abs, here)) ds_abs[n_abs++] = d_abs;
    if (acc_al.add(d_al, here)) al[n_al++] = d_al;
    if (e.ds > 0) {
      const double d_rel = std::abs(double(frag_ds[ei]) - e.ds) / e.ds;
      if (acc_rel.add(d_rel, here)) ds_rel[n_rel++] = d_rel;
    }
  }
  fm.ds_abs = acc_abs.finish(ds_abs.data(), n_abs);
  fm.ds_rel = acc_rel.finish(ds_rel.data(), n_rel);
  fm.alpha = acc_al.finish(al.data(), n_al);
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
