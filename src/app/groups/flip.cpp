// The flip metric group: HDR-, LDR- and temporal FLIP of the radiance (metrics/flip.h). One file and
// one row: its compute, merge, console columns and gate paths are the row
// below; the table (metric_groups(), validation.cpp) lists it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <sbv/app/pipeline.h>
#include <sbv/util/html.h>
#include <sbv/util/json_path.h>

namespace sbv {
namespace {

// ꟻLIP of the method's radiance against the reference's: HDR-ꟻLIP (the
// exposure range from the reference) and LDR-ꟻLIP (radiance clamped to
// [0, 1]); the temporal ꟻLIP: the method's own frame-to-frame LDR-ꟻLIP
// n frames apart minus the reference's, per frame pair; and the same on
// the frame before warped here by the exact reprojection (docs/design.md,
// "Popping, measured exactly"), per pixel beyond the reference's.
void flip_frame(MethodFrame& m, Sequence& seq, nlohmann::json& fj) {
  const double ppd = m.frame.flip->ppd;
  Plane<vec3f> img = rgb_plane(m.img);
  seq.warped_map.clear();
  if (m.frame.owned) {
    FlipSide now;
    fj["flip"] = flip_metrics(*m.frame.flip, img, &m.flip_map, &now);
    // Each pair's difference is kept with its later frame, so that merged
    // shards sum the same numbers in the same order (sbv merge).
    for (int n : kTemporalGaps) {
      if (int(seq.past_radiance.size()) < n) continue;
      // The frame before's side was this group's `now` there (same input,
      // same bits); older frames' sides are made again from their radiance.
      std::optional<FlipSide> made;
      if (n != 1 || !seq.prev_side) made = flip_side(seq.past_radiance[seq.past_radiance.size() - size_t(n)], ppd);
      const double d = mean_of(ldr_flip(made ? *made : *seq.prev_side, now)) - m.frame.ref_temporal_flip.at(n);
      fj["flip"]["temporal"]["n" + std::to_string(n)] = d;
      auto& t = seq.temporal[n];
      t.first += d;
      t.second += 1;
    }
    seq.prev_side = now;
    m.ldr_side_ = std::move(now);
    for (int n : kTemporalGaps) {
      if (!m.frame.reprojection.count(n)) continue;
      const Reprojection& r = m.frame.reprojection.at(n);
      Plane<float> beyond = m.warped_flip(n, seq.past_radiance[seq.past_radiance.size() - size_t(n)]);
      seq.warped_map[n] = beyond;
      const Plane<float>& ref = m.frame.ref_warped_flip.at(n);
      for (size_t i = 0; i < beyond.data.size(); ++i) beyond.data[i] = std::max(0.0f, beyond.data[i] - ref.data[i]);
      const double d = masked_mean(beyond, r);
      fj["flip"]["temporal_warped"]["n" + std::to_string(n)] = d;
      auto& t = seq.temporal_warped[n];
      t.first += d;
      t.second += 1;
    }
  } else {
    seq.prev_side.reset();
  }
}

// StopThePop's ꟻLIP_t: each method's warped map beyond the per-pixel
// minimum over the methods of the run.
void flip_across(const FrameRef& f, const std::vector<Sequence*>& seqs, const std::vector<nlohmann::json*>& frames) {
  for (int n : kTemporalGaps) {
    if (!f.reprojection.count(n) || seqs.empty() || !seqs[0]->warped_map.count(n)) continue;
    Plane<float> low = seqs[0]->warped_map.at(n);
    for (const Sequence* s : seqs)
      for (size_t i = 0; i < low.data.size(); ++i) low.data[i] = std::min(low.data[i], s->warped_map.at(n).data[i]);
    for (size_t k = 0; k < seqs.size(); ++k) {
      Plane<float> d = seqs[k]->warped_map.at(n);
      for (size_t i = 0; i < d.data.size(); ++i) d.data[i] -= low.data[i];
      const double v = masked_mean(d, f.reprojection.at(n));
      (*frames[k])["flip"]["temporal_warped_min"]["n" + std::to_string(n)] = v;
      auto& t = seqs[k]->temporal_warped_min[n];
      t.first += v;
      t.second += 1;
    }
  }
}

// The method-level figures: each kind's mean over the frame pairs.
const char* const kTemporalKinds[] = {"temporal", "temporal_warped", "temporal_warped_min"};

void flip_sequence(const Sequence& seq, nlohmann::json& mj) {
  const std::map<int, std::pair<double, int>>* sums[] = {&seq.temporal, &seq.temporal_warped, &seq.temporal_warped_min};
  nlohmann::json flip = nlohmann::json::object();
  for (size_t k = 0; k < 3; ++k) {
    nlohmann::json t = nlohmann::json::object();
    for (const auto& [n, sum] : *sums[k]) t["n" + std::to_string(n)] = sum.second ? sum.first / sum.second : 0.0;
    if (!t.empty()) flip[kTemporalKinds[k]] = t;
  }
  if (!flip.empty()) mj["flip"] = flip;
}
// The same of the whole run: the mean over every frame that has it.
void flip_merge(const std::vector<const nlohmann::json*>&, nlohmann::json& merged) {
  nlohmann::json flip = nlohmann::json::object();
  for (const char* kind : kTemporalKinds) {
    std::map<std::string, std::pair<double, int>> sums;
    for (const auto& f : merged["frames"])
      if (f.contains("flip") && f["flip"].contains(kind))
        for (auto t = f["flip"][kind].begin(); t != f["flip"][kind].end(); ++t) {
          sums[t.key()].first += t.value().get<double>();
          sums[t.key()].second += 1;
        }
    if (sums.empty()) continue;
    nlohmann::json t = nlohmann::json::object();
    for (const auto& [gap, sum] : sums) t[gap] = sum.first / sum.second;
    flip[kind] = t;
  }
  if (!flip.empty()) merged["flip"] = flip;
}

// The report's section: error-weighted HDR-FLIP histograms (first frame).
std::string flip_report(const nlohmann::json& r) {
  using html::esc;
  using html::num;
  std::string h;
  // FLIP histograms (first frame, HDR-FLIP, error-weighted), inline SVG.
  {
    std::string plots;
    for (auto it = r["results"].begin(); it != r["results"].end(); ++it) {
      const auto& wh = json_get(it.value()["frames"][0], "flip.hdr.weighted_histogram");
      if (!wh.is_array() || wh.empty()) continue;
      double top = 0;
      for (const auto& v : wh) top = std::max(top, v.get<double>());
      std::string bars;
      for (size_t b = 0; b < wh.size(); ++b) {
        const double hgt = top > 0 ? 60.0 * wh[b].get<double>() / top : 0.0;
        char rect[160];
        std::snprintf(rect, sizeof rect, "<rect x=\"%zu\" y=\"%.2f\" width=\"9\" height=\"%.2f\" fill=\"#7a5cc7\"/>", 10 * b, 64 - hgt,
                      hgt);
        bars += rect;
      }
      plots += "<figure><svg class=\"flip-histogram\" width=\"200\" height=\"80\">" + bars +
               "<text x=\"0\" y=\"78\" font-size=\"10\">0</text><text x=\"190\" y=\"78\" font-size=\"10\">1</text></svg><figcaption>" +
               esc(it.key()) + ": HDR-" + std::string(html::kFlip) + " mean " + num(json_get(it.value()["frames"][0], "flip.hdr.mean")) +
               "</figcaption></figure>";
    }
    if (!plots.empty())
      h += "<h2>" + std::string(html::kFlip) + " (first frame)</h2>\n<p>Error-weighted histograms of HDR-" + html::kFlip + " over [0, 1] (20 bins), as NVIDIA's tool "
           "shows them; the maps are <code>METHOD/flip.png</code>.</p>\n<div>" +
           plots + "</div>\n";
  }
  return h;
}

}  // namespace

// Its part of results.schema.json (report/schemas/): the schema of a
// frame's "flip" and of a method's (nullptr: none there).
constexpr const char* kFrameSchema = R"json({"type": "object", "required": ["ppd", "hdr", "ldr", "exposures"], "additionalProperties": false, "properties": {"ppd": {"type": "number", "exclusiveMinimum": 0}, "hdr": {"$ref": "#/definitions/flip_pool"}, "ldr": {"$ref": "#/definitions/flip_pool"}, "exposures": {"type": "object", "required": ["start", "stop", "count"], "additionalProperties": false, "properties": {"start": {"type": "number"}, "stop": {"type": "number"}, "count": {"type": "integer", "minimum": 1}}}, "temporal": {"description": "temporal FLIP of the pair ending at this frame, per gap (frames n apart), beyond the reference's; the method's flip.temporal is their mean", "type": "object", "additionalProperties": false, "properties": {"n1": {"type": "number"}, "n7": {"type": "number"}}}, "temporal_warped": {"description": "LDR-FLIP between this frame and the one n before warped here by the exact reprojection, per pixel beyond the reference's (0 where below), mean over the unmasked pixels inside the border", "type": "object", "additionalProperties": false, "properties": {"n1": {"type": "number", "minimum": 0}, "n7": {"type": "number", "minimum": 0}}}, "temporal_warped_min": {"description": "StopThePop's FLIP_t: the same warped LDR-FLIP beyond the per-pixel minimum over the run's methods", "type": "object", "additionalProperties": false, "properties": {"n1": {"type": "number", "minimum": 0}, "n7": {"type": "number", "minimum": 0}}}}})json";
constexpr const char* kMethodSchema = R"json({"type": "object", "required": ["temporal"], "additionalProperties": false, "properties": {"temporal": {"type": "object", "additionalProperties": false, "properties": {"n1": {"type": "number"}, "n7": {"type": "number"}}}, "temporal_warped": {"type": "object", "additionalProperties": false, "properties": {"n1": {"type": "number"}, "n7": {"type": "number"}}}, "temporal_warped_min": {"type": "object", "additionalProperties": false, "properties": {"n1": {"type": "number"}, "n7": {"type": "number"}}}}})json";

const MetricGroup& flip_group() {
  static const MetricGroup row = {"flip",
                                  "HDR- and LDR-FLIP of the radiance, and temporal FLIP (frames 1 and 7 apart, unwarped and exactly warped) beyond the reference's",
                                  1,
                                  7,
                                  false,
                                  nullptr,
                                  flip_frame,
                                  flip_sequence,
                                  flip_merge,
                                  {{"HDR-FLIP", "flip.hdr.mean", false}},
                                  {},
                                  {"flip.hdr.mean", "flip.hdr.weighted_median", "flip.hdr.max", "flip.ldr.mean", "flip.ldr.weighted_median",
                                   "flip.ldr.max", "flip.temporal.n1", "flip.temporal.n7", "flip.temporal_warped.n1", "flip.temporal_warped.n7",
                                   "flip.temporal_warped_min.n1", "flip.temporal_warped_min.n7"},
                                  false,
                                  flip_report, kFrameSchema, kMethodSchema, flip_across, {1, 7}};
  return row;
}

}  // namespace sbv
