// The fragment metric group: per-fragment Delta s and alpha against the exact pairs. One file and
// one row: its compute, merge, console columns and gate paths are the row
// below; the table (metric_groups(), validation.cpp) lists it.
#include <sbv/app/pipeline.h>

namespace sbv {
namespace {

void fragment_frame(MethodFrame& m, Sequence&, nlohmann::json& fj) {
  const nlohmann::json all = to_json(m.fragments());
  fj["fragment"] = {{"fragments", all["fragments"]},
                    {"ds_abs", all["ds_abs"]},
                    {"ds_rel", all["ds_rel"]},
                    {"alpha", all["alpha"]},
                    {"negative_alpha", all["negative_alpha"]}};
}

}  // namespace

// Its part of results.schema.json (report/schemas/): the schema of a
// frame's "fragment" and of a method's (nullptr: none there).
constexpr const char* kFrameSchema = R"json({"type": "object", "required": ["fragments", "ds_abs", "ds_rel", "alpha", "negative_alpha"], "additionalProperties": false, "properties": {"fragments": {"$ref": "#/definitions/count"}, "ds_abs": {"$ref": "#/definitions/stats"}, "ds_rel": {"$ref": "#/definitions/stats"}, "alpha": {"$ref": "#/definitions/stats"}, "negative_alpha": {"$ref": "#/definitions/count"}}})json";
constexpr const char* kMethodSchema = nullptr;

const MetricGroup& fragment_group() {
  static const MetricGroup row = {"fragment",
                                  "per-fragment Delta s and alpha against the exact pairs",
                                  1,
                                  0,
                                  true,
                                  target_prepare,
                                  fragment_frame,
                                  nullptr,
                                  nullptr,
                                  {{"neg alpha", "fragment.negative_alpha", false}},
                                  {"fragment.ds_abs", "fragment.ds_rel", "fragment.alpha"},
                                  {"fragment.fragments", "fragment.negative_alpha"},
                                  false,
                                  nullptr, kFrameSchema, kMethodSchema};
  return row;
}

}  // namespace sbv
