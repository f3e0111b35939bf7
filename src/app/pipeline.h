// The validation pipeline's inside (app/validation.cpp), shared with the
// metric groups' files (app/groups/): what a frame shares (FrameRef), one
// method's frame (MethodFrame) and what a method carries from frame to
// frame (Sequence). Not a public header.
#pragma once

#include <sbv/app/validation.h>
#include <sbv/metrics/flip.h>
#include <sbv/metrics/metrics.h>
#include <sbv/metrics/reproject.h>
#include <sbv/splat/budget.h>
#include <sbv/splat/splat.h>
#include <sbv/trace/reference.h>

#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

namespace sbv {

// ---- what a frame shares, what a method's frame computes -------------------

// Where a frame's exact pairs are made, kept from frame to frame: their
// hundreds of megabytes are the same storage each frame (a fresh block
// of a slightly different size each frame would grow the heap).
struct FrameStorage {
  std::vector<ExactPair> exact, target_exact;
};

// The reference of one frame and what every method shares, each computed
// once (by the metric groups' prepare hooks, before the methods run).
struct FrameRef {
  FrameRef(const Scene& s, const ValidateOptions& o, double time, FrameStorage& st)
      : scene(s), opt(o), t(time), budget(budget_size(o)), store(st) {}

  const Scene& scene;
  const ValidateOptions& opt;
  double t = 0;
  bool owned = true;            // measured and reported; false: a shard's warm-up frame
  ChannelImage ref;             // the chosen density model, output resolution
  Plane<float> distance;  // exact distance map
  nlohmann::json reference_stages = nlohmann::json::object();  // its time and the method-independent budget stages

  // The budget's view: its size, and where that is smaller than the
  // output its own reference and exact distance map (budget group).
  TargetSize budget{0, 0};
  ChannelImage budget_ref_;
  Plane<float> budget_distance_;
  bool budget_scaled() const { return budget.width != opt.width || budget.height != opt.height; }
  const ChannelImage& budget_ref() const { return budget_scaled() ? budget_ref_ : ref; }
  const Plane<float>& budget_distance() const { return budget_scaled() ? budget_distance_ : distance; }

  const std::vector<ExactPair>& exact() {  // exact (pixel, particle) pairs, output resolution
    if (!exact_) {
      exact_pairs(scene, make_view(scene, opt.camera, t, opt.width, opt.height), t, distance, store.exact);
      exact_ = &store.exact;
    }
    return *exact_;
  }
  const Plane<char>& cut_mask() {  // pixels where the surface cuts a chord
    if (!cut_) cut_ = surface_cut_mask(exact(), distance);
    return *cut_;
  }
  // The view of the particle target (the same for every method: they share
  // the particle scale).
  View target_view() const {
    const TargetSize ts = particle_target_size(opt.width, opt.height, opt.base.particle_scale);
    return make_view(scene, opt.camera, t, ts.width, ts.height);
  }
  // The exact pairs at the particle target's resolution.
  const std::vector<ExactPair>& target_exact() {
    if (!target_) {
      const View tv = target_view();
      if (tv.width == opt.width && tv.height == opt.height) {
        target_ = &exact();
      } else {
        ReferenceOptions ro;
        ro.density = opt.density;
        ro.blend = false;  // only the distance map is read
        const ChannelImage tref = render_reference(scene, opt.camera, t, tv.width, tv.height, ro, nullptr);
        exact_pairs(scene, tv, t, channel_plane(tref, "distance"), store.target_exact);
        target_ = &store.target_exact;
      }
    }
    return *target_;
  }
  const std::vector<ExactPair>& target_exact() const { return *target_; }
  const std::vector<ExactPair>& exact() const { return *exact_; }  // once exact() has made them
  // target_exact() by pixel, for every method's fragment log.
  const PairIndex& target_index() {
    if (!target_index_) target_index_ = index_pairs(target_view(), target_exact());
    return *target_index_;
  }
  const PairIndex& target_index() const { return *target_index_; }
  const Plane<char>& cut_mask() const { return *cut_; }

  FrameStorage& store;
  const std::vector<ExactPair>* exact_ = nullptr;   // store.exact once made
  const std::vector<ExactPair>* target_ = nullptr;  // exact_ or store.target_exact
  std::optional<PairIndex> target_index_;
  std::optional<Plane<char>> cut_;
  // The reference's own frame-to-frame LDR-FLIP (mean) with the frame n
  // before, for the temporal FLIP of each method, and the reference
  // prepared for FLIP once for every method (flip group).
  std::map<int, double> ref_temporal_flip;
  std::optional<FlipReference> flip;
  // Exact reprojection to the frame n before (metrics/reproject.h) and the
  // reference's own LDR-FLIP against its frame there, warped, per pixel
  // (what the warped temporal FLIP and popping events subtract), for each
  // gap n that the groups asked for and the frames before have; the ppd.
  std::map<int, Reprojection> reprojection;
  std::map<int, Plane<float>> ref_warped_flip;
  std::map<int, double> past_time;  // gap n -> the time of the frame n before
  double ppd = 0;
};

// A renderer and a fragment log, lent to one method's frame at a time: their
// storage is kept from one render and frame to the next (fresh pages are
// dear), and there are only as many as method tasks run at once.
struct Workspace {
  SplatRenderer renderer;
  std::vector<FragmentSpan> log;  // the renderer's own, where it made it
};
class WorkspacePool {
 public:
  std::unique_ptr<Workspace> take() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (free_.empty()) return std::make_unique<Workspace>();
    std::unique_ptr<Workspace> w = std::move(free_.back());
    free_.pop_back();
    return w;
  }
  void give(std::unique_ptr<Workspace> w) {
    std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(std::move(w));
  }

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<Workspace>> free_;
};

// One method on one frame: its render, and what metrics derive from it,
// each computed on first use.
struct MethodFrame {
  const Scene& scene;
  const ValidateOptions& opt;
  const FrameRef& frame;
  SplatOptions so;  // the method's options
  ChannelImage img;
  SplatStats stats;
  std::vector<FragmentSpan>& log;  // when a group needs it, in `renderer` (valid until its next render with a log)
  SplatRenderer& renderer;          // every render of this method and frame, its targets reused
  Plane<float> flip_map;            // HDR-FLIP of this frame (flip group)
  std::optional<FlipSide> ldr_side_;  // this frame's LDR-FLIP side, where made

  // The frame rendered with options o, at the output's size or w x h
  // (valid until the next render).
  const ChannelImage& render(const SplatOptions& o) { return render(o, opt.width, opt.height); }
  const ChannelImage& render(const SplatOptions& o, int w, int h) { return renderer.render(scene, opt.camera, frame.t, w, h, o, nullptr); }
  // The coverage-exact render: the budget's coverage stage, and the artifact
  // scores are taken on it so that quad-edge coverage error (scored on its
  // own) does not count as clipping or popping.
  // A method whose quads are the silhouette already (or a run with exact
  // coverage) would render the same bits again: its frame is copied.
  const ChannelImage& coverage_render() {
    if (!cov_) {
      if (so.exact_coverage || so.method->quad == QuadPlacement::silhouette) {
        cov_ = img;
      } else {
        SplatOptions o = so;
        o.exact_coverage = true;
        cov_ = render(o);
      }
    }
    return *cov_;
  }
  // Per-fragment figures at the particle target's resolution.
  const FragmentMetrics& fragments() {
    if (!fm_) fm_ = fragment_metrics(scene, frame.target_view(), log, frame.target_exact(), frame.target_index());
    return *fm_;
  }
  ChannelImage take_coverage_render() { return cov_ ? std::move(*cov_) : ChannelImage(); }
  // This frame's LDR-FLIP side (the flip group hands over the one it made).
  const FlipSide& ldr_side() {
    if (!ldr_side_) ldr_side_ = flip_side(rgb_plane(img), frame.ppd);
    return *ldr_side_;
  }
  // The method's LDR-FLIP per pixel between this frame and its frame n
  // before warped here by the exact reprojection (`past`: that frame's
  // radiance); masked pixels are 0. Made once per gap.
  const Plane<float>& warped_flip(int n, const Plane<vec3f>& past) {
    auto it = warped_.find(n);
    if (it == warped_.end()) {
      it = warped_.emplace(n, warped_ldr_flip(past, frame.reprojection.at(n), rgb_plane(img), ldr_side(), frame.ppd)).first;
    }
    return it->second;
  }

  std::optional<ChannelImage> cov_;
  std::optional<FragmentMetrics> fm_;
  std::map<int, Plane<float>> warped_;
};

// What a method carries from frame to frame (popping).
struct Sequence {
  ChannelImage prev_cov;  // the previous frame's coverage-exact render
  ChannelImage prev_ref;  // and its reference (frames are not kept)
  bool has_prev = false;
  double prev_t = 0;
  double pop = 0;
  nlohmann::json pop_where = nullptr;
  ChannelImage pop_before, pop_after;  // the worst pair's coverage-exact alpha (channel A only)
  std::deque<Plane<vec3f>> past_radiance;  // the method's last frames (as many as the groups' history), newest last
  std::optional<FlipSide> prev_side;       // the LDR-FLIP side of the frame before, where it was measured
  std::map<int, std::pair<double, int>> temporal;  // gap n -> (sum of per-pair differences, pairs)
  // Warped temporal FLIP: gap n -> (sum, pairs) beyond the reference and
  // beyond the per-pixel minimum of the methods (StopThePop's), and this
  // frame's per-pixel map (for that minimum, taken across the methods).
  std::map<int, std::pair<double, int>> temporal_warped, temporal_warped_min;
  std::map<int, Plane<float>> warped_map;
  nlohmann::json events = nlohmann::json::array();  // popping events, frame order (popping.events)
  uint64_t events_total = 0;
  nlohmann::json worst_alpha = nullptr;  // the frame with the largest alpha RMSE: {time, alpha_rmse}
  ChannelImage worst_alpha_error;        // and its signed alpha error (channel A_error)
};

// Shared by the groups that read the fragment log (fragment, coverage).
inline void target_prepare(FrameRef& f) { f.target_index(); }

// The gaps n of temporal FLIP (frames n apart), as StopThePop reports.
constexpr int kTemporalGaps[] = {1, 7};

inline double mean_of(const Plane<float>& p) {
  double s = 0;
  for (float v : p.data) s += v;
  return p.size() ? s / double(p.size()) : 0.0;
}

// The pixel group's figures: per-pixel errors of every contract channel
// the image has (A and transmittance always; tau, distance and, if asked,
// R G B).
nlohmann::json pixel_metrics(const ChannelImage& a, const ChannelImage& ref, bool radiance,
                             const std::map<std::string, std::set<double>>& fraction);

}  // namespace sbv
