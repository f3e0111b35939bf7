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
// [0, 1]); and the temporal ꟻLIP: the method's own frame-to-frame LDR-ꟻLIP
// n frames apart minus the reference's, per frame pair.
void flip_frame(MethodFrame& m, Sequence& seq, nlohmann::json& fj) {
  const double ppd = m.frame.flip->ppd;
  Plane<vec3f> img = rgb_plane(m.img);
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
    seq.prev_side = std::move(now);
  } else {
    seq.prev_side.reset();
  }
  seq.past_radiance.push_back(std::move(img));
  if (seq.past_radiance.size() > 7) seq.past_radiance.pop_front();
}

void flip_sequence(const Sequence& seq, nlohmann::json& mj) {
  nlohmann::json t = nlohmann::json::object();
  for (const auto& [n, sum] : seq.temporal) t["n" + std::to_string(n)] = sum.second ? sum.first / sum.second : 0.0;
  if (!t.empty()) mj["flip"] = {{"temporal", t}};
}
// Temporal FLIP of the whole run: the mean over every frame that has it.
void flip_merge(const std::vector<const nlohmann::json*>&, nlohmann::json& merged) {
  std::map<std::string, std::pair<double, int>> temporal;
  for (const auto& f : merged["frames"])
    if (f.contains("flip") && f["flip"].contains("temporal"))
      for (auto t = f["flip"]["temporal"].begin(); t != f["flip"]["temporal"].end(); ++t) {
        temporal[t.key()].first += t.value().get<double>();
        temporal[t.key()].second += 1;
      }
  if (temporal.empty()) return;
  nlohmann::json t = nlohmann::json::object();
  for (const auto& [gap, sum] : temporal) t[gap] = sum.first / sum.second;
  merged["flip"] = {{"temporal", t}};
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
constexpr const char* kFrameSchema = R"json({"type": "object", "required": ["ppd", "hdr", "ldr", "exposures"], "additionalProperties": false, "properties": {"ppd": {"type": "number", "exclusiveMinimum": 0}, "hdr": {"$ref": "#/definitions/flip_pool"}, "ldr": {"$ref": "#/definitions/flip_pool"}, "exposures": {"type": "object", "required": ["start", "stop", "count"], "additionalProperties": false, "properties": {"start": {"type": "number"}, "stop": {"type": "number"}, "count": {"type": "integer", "minimum": 1}}}, "temporal": {"description": "temporal FLIP of the pair ending at this frame, per gap (frames n apart), beyond the reference's; the method's flip.temporal is their mean", "type": "object", "additionalProperties": false, "properties": {"n1": {"type": "number"}, "n7": {"type": "number"}}}}})json";
constexpr const char* kMethodSchema = R"json({"type": "object", "required": ["temporal"], "additionalProperties": false, "properties": {"temporal": {"type": "object", "additionalProperties": false, "properties": {"n1": {"type": "number"}, "n7": {"type": "number"}}}}})json";

const MetricGroup& flip_group() {
  static const MetricGroup row = {"flip",
                                  "HDR- and LDR-FLIP of the radiance, and temporal FLIP (frames 1 and 7 apart) beyond the reference's",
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
                                   "flip.ldr.max", "flip.temporal.n1", "flip.temporal.n7"},
                                  false,
                                  flip_report, kFrameSchema, kMethodSchema};
  return row;
}

}  // namespace sbv
