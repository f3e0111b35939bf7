// The popping metric group: alpha changes between frames, beyond the reference's. One file and
// one row: its compute, merge, console columns and gate paths are the row
// below; the table (metric_groups(), validation.cpp) lists it.
#include <sbv/app/pipeline.h>
#include <sbv/metrics/pop_events.h>
#include <sbv/util/html.h>
#include <sbv/util/json_path.h>

#include <algorithm>
#include <cmath>

namespace sbv {
namespace {

// The alpha channel alone: what the worst pair's pictures show, without
// copying every channel of a render each time a worse pair turns up.
ChannelImage alpha_of(const ChannelImage& img) {
  ChannelImage a;
  a.width = img.width, a.height = img.height, a.names = {"A"};
  const int ca = img.channel("A");
  a.data.resize(size_t(img.width) * size_t(img.height));
  for (size_t p = 0; p < a.data.size(); ++p) a.data[p] = ca >= 0 ? img.data[p * img.names.size() + size_t(ca)] : 0.0f;
  return a;
}

// The events listed per method, in frame order; more are counted.
constexpr size_t kEventsListed = 100;

nlohmann::json event_json(const PopEvent& e, double then, double now) {
  nlohmann::json j = {{"previous_time", then}, {"time", now},     {"box", {e.x0, e.y0, e.x1, e.y1}}, {"pixels", e.pixels},
                      {"mean", e.mean},        {"peak", e.peak}, {"particles", e.particles},         {"cause", e.cause}};
  if (!e.pair.empty()) j["pair"] = e.pair;
  return j;
}

// The events of the pair ending at this frame: where the method's warped
// LDR-FLIP with the frame before exceeds the reference's (flip group,
// docs/design.md "Popping, measured exactly"), inside the border.
void popping_events_frame(MethodFrame& m, Sequence& seq, nlohmann::json& fj) {
  const Reprojection& r = m.frame.reprojection.at(1);
  Plane<float> excess = m.warped_flip(1, seq.past_radiance.back());
  const Plane<float>& ref = m.frame.ref_warped_flip.at(1);
  const int b = warp_border(r.width, r.height);
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x) {
      const size_t i = excess.index(x, y);
      const bool inside = x >= b && y >= b && x < r.width - b && y < r.height - b;
      excess.data[i] = inside && r.valid[i] ? std::max(0.0f, excess.data[i] - ref.data[i]) : 0.0f;
    }
  // Where the method's quads cover otherwise than the silhouettes.
  const ChannelImage& cov = m.coverage_render();
  Plane<char> differs(r.width, r.height, 0);
  const int ca = m.img.channel("A"), cc = cov.channel("A");
  if (ca >= 0 && cc >= 0)
    for (size_t i = 0; i < differs.data.size(); ++i)
      differs.data[i] = std::abs(m.img.data[i * m.img.names.size() + size_t(ca)] - cov.data[i * cov.names.size() + size_t(cc)]) > 1e-3f;
  PopEventOptions o;
  o.particle_scale = m.so.particle_scale;
  o.coverage_differs = &differs;
  const double then = m.frame.past_time.at(1);
  const std::vector<PopEvent> events = popping_events(m.scene, m.opt.camera, then, m.frame.t, excess, m.frame.exact(), m.frame.distance, o);
  fj["popping"]["events"] = events.size();
  seq.events_total += events.size();
  for (const PopEvent& e : events)
    if (seq.events.size() < kEventsListed) seq.events.push_back(event_json(e, then, m.frame.t));
}

void popping_frame(MethodFrame& m, Sequence& seq, nlohmann::json& fj) {
  const ChannelImage& cov = m.coverage_render();
  if (seq.has_prev && m.frame.owned) {
    const Worst p = popping_score(seq.prev_cov, cov, seq.prev_ref, m.frame.ref);
    // Per frame: the score of the pair that ends here (the report's curve;
    // not "score", which gates read as the method's worst pair).
    fj["popping"] = {{"pair", p.score}, {"pixel", {p.at.x, p.at.y}}};
    if (seq.pop_where.is_null() || p.score > seq.pop) {
      seq.pop = p.score;
      seq.pop_where = {{"time", m.frame.t}, {"previous_time", seq.prev_t}, {"pixel", {p.at.x, p.at.y}}};
      // The pair's pictures (validate writes them beside the method's).
      seq.pop_before = alpha_of(seq.prev_cov);
      seq.pop_after = alpha_of(cov);
    }
  }
  if (m.frame.owned && m.frame.reprojection.count(1)) popping_events_frame(m, seq, fj);
  seq.prev_cov = m.take_coverage_render();
  seq.prev_ref = m.frame.ref;
  seq.prev_t = m.frame.t;
  seq.has_prev = true;
}

void popping_sequence(const Sequence& seq, nlohmann::json& mj) {
  mj["popping"] = {{"score", seq.pop}, {"where", seq.pop_where}};
  mj["popping"]["events"] = seq.events;
  mj["popping"]["events_total"] = seq.events_total;
}
// The first strictly worse pair wins, as in one run over the frames (its
// pictures: `sbv merge` copies them from the shard that holds it).
void popping_merge(const std::vector<const nlohmann::json*>& shards, nlohmann::json& merged) {
  nlohmann::json pop = nullptr;
  for (const nlohmann::json* sr : shards)
    if (sr->contains("popping") && !(*sr)["popping"]["where"].is_null() &&
        (pop.is_null() || (*sr)["popping"]["score"].get<double>() > pop["score"].get<double>()))
      pop = (*sr)["popping"];
  merged["popping"] = pop.is_null() ? nlohmann::json{{"score", 0.0}, {"where", nullptr}} : pop;
  // The events in frame order, as many listed as one run lists.
  merged["popping"].erase("events");
  merged["popping"].erase("events_total");
  nlohmann::json events = nlohmann::json::array();
  uint64_t total = 0;
  for (const nlohmann::json* sr : shards) {
    if (!sr->contains("popping") || !(*sr)["popping"].contains("events")) continue;
    total += (*sr)["popping"]["events_total"].get<uint64_t>();
    for (const auto& e : (*sr)["popping"]["events"])
      if (events.size() < kEventsListed) events.push_back(e);
  }
  merged["popping"]["events"] = events;
  merged["popping"]["events_total"] = total;
}

// The report's section: each method's events, largest first, with their
// causes (the causes' table says what each means).
std::string popping_report(const nlohmann::json& r) {
  using html::esc;
  using html::num;
  std::string rows;
  size_t listed = 0;
  for (auto it = r["results"].begin(); it != r["results"].end(); ++it) {
    const nlohmann::json* ev = json_at(it.value(), "popping.events");
    if (!ev || !ev->is_array()) continue;
    std::vector<const nlohmann::json*> es;
    for (const auto& e : *ev) es.push_back(&e);
    std::stable_sort(es.begin(), es.end(), [](const nlohmann::json* a, const nlohmann::json* b) { return (*a)["mean"].get<double>() * (*a)["pixels"].get<double>() > (*b)["mean"].get<double>() * (*b)["pixels"].get<double>(); });
    for (size_t k = 0; k < es.size() && k < 10; ++k, ++listed) {
      const nlohmann::json& e = *es[k];
      std::string parts;
      for (const auto& p : e.contains("pair") ? e["pair"] : e["particles"]) parts += (parts.empty() ? "" : ", ") + std::to_string(p.get<int>());
      const auto& b = e["box"];
      rows += "<tr><td>" + esc(it.key()) + "</td><td>" + num(e["previous_time"]) + " &rarr; " + num(e["time"]) + "</td><td>[" +
              std::to_string(b[0].get<int>()) + ", " + std::to_string(b[2].get<int>()) + ") &times; [" + std::to_string(b[1].get<int>()) + ", " +
              std::to_string(b[3].get<int>()) + ")</td><td>" + std::to_string(e["pixels"].get<int>()) + "</td><td>" + num(e["mean"]) +
              "</td><td>" + esc(parts) + "</td><td>" + esc(e["cause"].get<std::string>()) + "</td></tr>\n";
    }
  }
  if (rows.empty()) return "";
  std::string causes;
  for (const PopCause& c : pop_causes()) causes += "<li><b>" + esc(c.name) + "</b>: " + esc(c.help) + "</li>";
  const PopEventOptions o;
  return "<h2>Popping events</h2>\n<p>Regions where a method's LDR-" + std::string(html::kFlip) +
         " between a frame and the one before, warped by the exact reprojection, exceeds the reference's own by more than " + num(o.threshold) +
         " over at least " + std::to_string(o.min_pixels) + " pixels: the ten largest of each method (<code>popping.events</code> lists up to 100). The cause is the first of these that the "
         "region's particles meet:</p>\n<ul>" + causes + "</ul>\n<table><tr><th>method</th><th>frames</th><th>pixels x &times; y</th><th>size</th><th>mean excess</th><th>particles</th><th>cause</th></tr>\n" +
         rows + "</table>\n";
}

}  // namespace

// Its part of results.schema.json (report/schemas/): the schema of a
// frame's "popping" and of a method's (nullptr: none there).
constexpr const char* kFrameSchema = R"json({"type": "object", "required": ["pair", "pixel"], "additionalProperties": false, "properties": {"pair": {"type": "number", "minimum": 0}, "pixel": {"type": "array", "items": {"type": "integer"}, "minItems": 2, "maxItems": 2}, "events": {"type": "integer", "minimum": 0}}})json";
constexpr const char* kMethodSchema = R"json({"type": "object", "required": ["score", "where"], "additionalProperties": false, "properties": {"score": {"type": "number", "minimum": 0}, "where": {"oneOf": [{"type": "null"}, {"type": "object", "required": ["time", "pixel"], "properties": {"time": {"type": "number"}, "previous_time": {"type": "number"}, "pixel": {"type": "array"}}}]}, "pictures": {"type": "object", "required": ["before", "after"], "properties": {"before": {"type": "string"}, "after": {"type": "string"}}}, "events": {"type": "array", "description": "regions where the warped LDR-FLIP with the frame before exceeds the reference's (frame order, at most 100)", "items": {"type": "object", "required": ["previous_time", "time", "box", "pixels", "mean", "peak", "particles", "cause"], "additionalProperties": false, "properties": {"previous_time": {"type": "number"}, "time": {"type": "number"}, "box": {"type": "array", "items": {"type": "integer"}, "minItems": 4, "maxItems": 4}, "pixels": {"type": "integer", "minimum": 1}, "mean": {"type": "number"}, "peak": {"type": "number"}, "particles": {"type": "array", "items": {"type": "integer"}}, "pair": {"type": "array", "items": {"type": "integer"}, "minItems": 2, "maxItems": 2}, "cause": {"enum": ["near-plane crossing", "sort swap", "quad coverage", "depth-map intersection", "target upsampling", "unexplained"]}}}}, "events_total": {"type": "integer", "minimum": 0}}})json";

const MetricGroup& popping_group() {
  static const MetricGroup row = {"popping",
                                  "A changes between frames beyond the reference's, and the events where warped FLIP exceeds the reference's",
                                  2,
                                  1,
                                  false,
                                  nullptr,
                                  popping_frame,
                                  popping_sequence,
                                  popping_merge,
                                  {{"popping", "popping.score", true}},
                                  {},
                                  {"popping.score"},
                                  false,
                                  popping_report, kFrameSchema, kMethodSchema, nullptr, {1}};
  return row;
}

}  // namespace sbv
