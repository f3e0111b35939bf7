// Popping events (pop_events.h): regions, then their particles, then the
// first cause whose condition those particles meet.
#include <sbv/metrics/pop_events.h>

#include <sbv/scene/animation.h>
#include <sbv/scene/camera.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <map>

namespace sbv {

const std::vector<PopCause>& pop_causes() {
  static const std::vector<PopCause> rows = {
      {"near-plane crossing", "a particle's centre or front crossed the near plane between the frames, or the near plane cuts it"},
      {"sort swap", "two particles that overlap there swapped their sort order (the distance of their centres)"},
      {"quad coverage", "the method's quads cover otherwise than the spheres' silhouettes there: an edge that slides as the view changes"},
      {"depth-map intersection", "a particle's chord meets the opaque surface there"},
      {"target upsampling", "the method renders particles at a fraction of the output's resolution"},
      {"unexplained", "none of the above"},
  };
  return rows;
}

namespace {

// A region: its pixels, 8-connected, where excess > threshold.
std::vector<std::vector<size_t>> regions(const Plane<float>& excess, double threshold) {
  std::vector<std::vector<size_t>> out;
  std::vector<uint8_t> seen(excess.size(), 0);
  std::vector<size_t> stack;
  for (size_t start = 0; start < excess.size(); ++start) {
    if (seen[start] || !(excess.data[start] > threshold)) continue;
    std::vector<size_t> pix;
    stack.assign(1, start);
    seen[start] = 1;
    while (!stack.empty()) {
      const size_t i = stack.back();
      stack.pop_back();
      pix.push_back(i);
      const int x = int(i % size_t(excess.width)), y = int(i / size_t(excess.width));
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int u = x + dx, v = y + dy;
          if (u < 0 || v < 0 || u >= excess.width || v >= excess.height) continue;
          const size_t j = excess.index(u, v);
          if (seen[j] || !(excess.data[j] > threshold)) continue;
          seen[j] = 1;
          stack.push_back(j);
        }
    }
    std::sort(pix.begin(), pix.end());
    out.push_back(std::move(pix));
  }
  return out;
}

// Particle `id`'s centre (camera space) and radius at time t.
struct AtTime {
  vec3 p{0.0};
  double r = 0;
};
AtTime particle_at(const Scene& scene, const Pose& pose, const View& view, int id) {
  const auto [s, i] = particle_of_flat_id(scene, id);
  const ParticleSystem& ps = scene.particles[size_t(s)];
  const MorphedParticle mp = morphed_particle(ps, pose.weights[size_t(ps.node)], size_t(i));
  return {camera_point(view, pose.world_dd[size_t(ps.node)], mp.position), mp.radius * radius_scale(pose.world[size_t(ps.node)])};
}

}  // namespace

std::vector<PopEvent> popping_events(const Scene& scene, int camera, double then, double now, const Plane<float>& excess,
                                     const std::vector<ExactPair>& pairs_now, const Plane<float>& distance_now,
                                     const PopEventOptions& opt) {
  std::vector<PopEvent> events;
  std::vector<std::vector<size_t>> found = regions(excess, opt.threshold);
  found.erase(std::remove_if(found.begin(), found.end(), [&](const auto& r) { return r.size() < size_t(opt.min_pixels); }), found.end());
  if (found.empty()) return events;
  const View view_now = make_view(scene, camera, now, excess.width, excess.height);
  const View view_then = make_view(scene, camera, then, excess.width, excess.height);
  const Pose pose_now = scene_pose(scene, now), pose_then = scene_pose(scene, then);
  const std::vector<uint32_t>& start = index_pairs(view_now, pairs_now).start;

  for (const std::vector<size_t>& pix : found) {
    PopEvent e;
    e.x0 = excess.width, e.y0 = excess.height;
    std::map<int, size_t> covered;                    // particle -> region pixels its chord crosses
    std::map<std::pair<int, int>, size_t> overlaps;  // particle pair -> region pixels both cross
    bool meets_surface = false, coverage = false;
    for (size_t i : pix) {
      const int x = int(i % size_t(excess.width)), y = int(i / size_t(excess.width));
      e.x0 = std::min(e.x0, x), e.y0 = std::min(e.y0, y), e.x1 = std::max(e.x1, x + 1), e.y1 = std::max(e.y1, y + 1);
      e.mean += excess.data[i];
      coverage |= opt.coverage_differs && opt.coverage_differs->data[i];
      e.peak = std::max(e.peak, double(excess.data[i]));
      std::vector<int> here;
      for (size_t k = start[i]; k < start[i + 1]; ++k) {
        const ExactPair& p = pairs_now[k];
        if (!(p.ds > 0)) continue;
        here.push_back(p.particle);
        ++covered[p.particle];
        meets_surface |= p.t0 < distance_now.data[i] && distance_now.data[i] < p.t1;
      }
      for (size_t a = 0; a < here.size(); ++a)
        for (size_t b = a + 1; b < here.size(); ++b) ++overlaps[{here[a], here[b]}];
    }
    e.pixels = pix.size();
    e.mean /= double(pix.size());
    std::vector<std::pair<size_t, int>> by_pixels;
    for (const auto& [id, n] : covered) by_pixels.emplace_back(n, id);
    std::sort(by_pixels.begin(), by_pixels.end(), [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
    for (size_t k = 0; k < by_pixels.size() && k < 4; ++k) e.particles.push_back(by_pixels[k].second);

    // The causes, in pop_causes()'s order.
    std::map<int, std::pair<AtTime, AtTime>> at;  // particle -> (then, now)
    for (const auto& [id, n] : covered) at[id] = {particle_at(scene, pose_then, view_then, id), particle_at(scene, pose_now, view_now, id)};
    auto crosses = [](double a, double b) { return (a > 0) != (b > 0); };
    bool near = false;
    for (const auto& [id, tn] : at) {
      const AtTime& a = tn.first;
      const AtTime& b = tn.second;
      auto cut = [](const AtTime& q, double znear) { return -q.p.z - q.r < znear && -q.p.z + q.r > znear; };
      near |= crosses(-a.p.z - view_then.znear, -b.p.z - view_now.znear) ||
              crosses(-a.p.z - a.r - view_then.znear, -b.p.z - b.r - view_now.znear) || cut(a, view_then.znear) || cut(b, view_now.znear);
    }
    size_t best = 0;
    for (const auto& [ab, n] : overlaps) {
      const auto& [a, b] = ab;
      const double before = glm::length(at[a].first.p) - glm::length(at[b].first.p);
      const double after = glm::length(at[a].second.p) - glm::length(at[b].second.p);
      if (crosses(before, after) && n > best) best = n, e.pair = {a, b};
    }
    if (near) e.pair.clear();  // the first cause is the one given
    const bool met[] = {near, !e.pair.empty(), coverage, meets_surface, opt.particle_scale > 1, true};
    e.cause = pop_causes()[size_t(std::find(std::begin(met), std::end(met), true) - std::begin(met))].name;
    events.push_back(std::move(e));
  }
  std::stable_sort(events.begin(), events.end(), [](const PopEvent& a, const PopEvent& b) { return a.pixels > b.pixels; });
  return events;
}

}  // namespace sbv
