// The clipping metric group: alpha jumps where a surface cuts particles, beyond the reference's. One file and
// one row: its compute, merge, console columns and gate paths are the row
// below; the table (metric_groups(), validation.cpp) lists it.
#include <sbv/app/pipeline.h>

namespace sbv {
namespace {

void clipping_frame(MethodFrame& m, Sequence&, nlohmann::json& fj) {
  const Worst c = clipping_score(m.coverage_render(), m.frame.ref, m.frame.cut_mask());
  fj["clipping"] = {{"score", c.score}, {"pixel", {c.at.x, c.at.y}}};
}

void cut_prepare(FrameRef& f) { f.cut_mask(); }

}  // namespace

// Its part of results.schema.json (report/schemas/): the schema of a
// frame's "clipping" and of a method's (nullptr: none there).
constexpr const char* kFrameSchema = R"json({"type": "object", "required": ["score", "pixel"], "additionalProperties": false, "properties": {"score": {"type": "number", "minimum": 0}, "pixel": {"$ref": "#/definitions/pair"}}})json";
constexpr const char* kMethodSchema = nullptr;

const MetricGroup& clipping_group() {
  static const MetricGroup row = {"clipping",
                                  "A jumps where a surface cuts particles, beyond the reference's",
                                  1,
                                  0,
                                  false,
                                  cut_prepare,
                                  clipping_frame,
                                  nullptr,
                                  nullptr,
                                  {{"clipping", "clipping.score", false}},
                                  {},
                                  {"clipping.score"},
                                  false,
                                  nullptr, kFrameSchema, kMethodSchema};
  return row;
}

}  // namespace sbv
