// The popping metric group: alpha changes between frames, beyond the reference's. One file and
// one row: its compute, merge, console columns and gate paths are the row
// below; the table (metric_groups(), validation.cpp) lists it.
#include <sbv/app/pipeline.h>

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
  seq.prev_cov = m.take_coverage_render();
  seq.prev_ref = m.frame.ref;
  seq.prev_t = m.frame.t;
  seq.has_prev = true;
}

void popping_sequence(const Sequence& seq, nlohmann::json& mj) { mj["popping"] = {{"score", seq.pop}, {"where", seq.pop_where}}; }
// The first strictly worse pair wins, as in one run over the frames (its
// pictures: `sbv merge` copies them from the shard that holds it).
void popping_merge(const std::vector<const nlohmann::json*>& shards, nlohmann::json& merged) {
  nlohmann::json pop = nullptr;
  for (const nlohmann::json* sr : shards)
    if (sr->contains("popping") && !(*sr)["popping"]["where"].is_null() &&
        (pop.is_null() || (*sr)["popping"]["score"].get<double>() > pop["score"].get<double>()))
      pop = (*sr)["popping"];
  merged["popping"] = pop.is_null() ? nlohmann::json{{"score", 0.0}, {"where", nullptr}} : pop;
}

}  // namespace

// Its part of results.schema.json (report/schemas/): the schema of a
// frame's "popping" and of a method's (nullptr: none there).
constexpr const char* kFrameSchema = R"json({"type": "object", "required": ["pair", "pixel"], "additionalProperties": false, "properties": {"pair": {"type": "number", "minimum": 0}, "pixel": {"type": "array", "items": {"type": "integer"}, "minItems": 2, "maxItems": 2}}})json";
constexpr const char* kMethodSchema = R"json({"type": "object", "required": ["score", "where"], "additionalProperties": false, "properties": {"score": {"type": "number", "minimum": 0}, "where": {"oneOf": [{"type": "null"}, {"type": "object", "required": ["time", "pixel"], "properties": {"time": {"type": "number"}, "previous_time": {"type": "number"}, "pixel": {"type": "array"}}}]}, "pictures": {"type": "object", "required": ["before", "after"], "properties": {"before": {"type": "string"}, "after": {"type": "string"}}}}})json";

const MetricGroup& popping_group() {
  static const MetricGroup row = {"popping",
                                  "A changes between frames, beyond the reference's",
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
                                  nullptr, kFrameSchema, kMethodSchema};
  return row;
}

}  // namespace sbv
