// The coverage metric group: exact (pixel, particle) pairs no fragment covers. One file and
// one row: its compute, merge, console columns and gate paths are the row
// below; the table (metric_groups(), validation.cpp) lists it.
#include <sbv/app/pipeline.h>

namespace sbv {
namespace {

void coverage_frame(MethodFrame& m, Sequence&, nlohmann::json& fj) {
  const nlohmann::json all = to_json(m.fragments());
  fj["coverage"] = {{"missed_pairs", all["coverage_missed_pairs"]},
                    {"missed_pixels", all["coverage_missed_pixels"]},
                    {"missed_fraction", all["coverage_missed_fraction"]},
                    {"exact_pairs", all["exact_pairs"]},
                    {"extra_fragments", all["extra_fragments"]}};
}

}  // namespace

// Its part of results.schema.json (report/schemas/): the schema of a
// frame's "coverage" and of a method's (nullptr: none there).
constexpr const char* kFrameSchema = R"json({"type": "object", "additionalProperties": false, "required": ["missed_pairs", "missed_pixels", "missed_fraction", "exact_pairs", "extra_fragments"], "properties": {"missed_pairs": {"$ref": "#/definitions/count"}, "missed_pixels": {"$ref": "#/definitions/count"}, "missed_fraction": {"type": "number", "minimum": 0, "maximum": 1}, "exact_pairs": {"$ref": "#/definitions/count"}, "extra_fragments": {"$ref": "#/definitions/count"}}})json";
constexpr const char* kMethodSchema = nullptr;

const MetricGroup& coverage_group() {
  static const MetricGroup row = {
      "coverage",
      "exact (pixel, particle) pairs no fragment covers",
      1,
      0,
      true,
      target_prepare,
      coverage_frame,
      nullptr,
      nullptr,
      {},
      {},
      {"coverage.missed_pairs", "coverage.missed_pixels", "coverage.missed_fraction", "coverage.exact_pairs", "coverage.extra_fragments"},
      false,
      nullptr, kFrameSchema, kMethodSchema};
  return row;
}

}  // namespace sbv
