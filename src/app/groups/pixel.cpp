// The pixel metric group: per-pixel errors of A, tau, transmittance, radiance and distance (metrics/metrics.h). One file and
// one row: its compute, merge, console columns and gate paths are the row
// below; the table (metric_groups(), validation.cpp) lists it.
#include <sbv/app/pipeline.h>
#include <sbv/util/json_path.h>

namespace sbv {
namespace {

// The signed alpha error of a render (channel A_error), as error.exr has it.
ChannelImage alpha_error_of(const ChannelImage& img, const ChannelImage& ref) {
  ChannelImage e;
  e.width = img.width, e.height = img.height, e.names = {"A_error"};
  const int ca = img.channel("A"), cr = ref.channel("A");
  e.data.resize(size_t(img.width) * size_t(img.height));
  for (size_t p = 0; p < e.data.size(); ++p)
    e.data[p] = ca >= 0 && cr >= 0 ? img.data[p * img.names.size() + size_t(ca)] - ref.data[p * ref.names.size() + size_t(cr)] : 0.0f;
  return e;
}

void pixel_frame(MethodFrame& m, Sequence& seq, nlohmann::json& fj) {
  fj["pixel"] = pixel_metrics(m.img, m.frame.ref, true, m.opt.fraction);
  // The worst frame by alpha RMSE (the first of equals), for the report's
  // per-frame curve to link to its picture.
  const nlohmann::json& rmse = fj["pixel"]["alpha"]["rmse"];
  if (m.frame.owned && rmse.is_number() && (seq.worst_alpha.is_null() || rmse.get<double>() > seq.worst_alpha["alpha_rmse"].get<double>())) {
    seq.worst_alpha = {{"time", m.frame.t}, {"alpha_rmse", rmse}};
    seq.worst_alpha_error = alpha_error_of(m.img, m.frame.ref);
  }
}

void pixel_sequence(const Sequence& seq, nlohmann::json& mj) {
  if (!seq.worst_alpha.is_null()) mj["pixel"] = {{"worst_frame", seq.worst_alpha}};
}

// The worst frame of the whole run: the first strictly worse over the
// shards in frame order, as in one run (its picture: `sbv merge` copies it
// from the shard that holds it).
void pixel_merge(const std::vector<const nlohmann::json*>& shards, nlohmann::json& merged) {
  const nlohmann::json* worst = nullptr;  // the shard's "pixel", its pictures' names with it
  for (const nlohmann::json* sr : shards) {
    const nlohmann::json* w = json_at(*sr, "pixel.worst_frame");
    if (w && w->is_object() &&
        (!worst || (*w)["alpha_rmse"].get<double>() > (*worst)["worst_frame"]["alpha_rmse"].get<double>()))
      worst = &(*sr)["pixel"];
  }
  if (worst) merged["pixel"] = *worst;
}

}  // namespace

// Its part of results.schema.json (report/schemas/): the schema of a
// frame's "pixel" and of a method's (nullptr: none there).
constexpr const char* kFrameSchema = R"json({"$ref": "#/definitions/pixel"})json";
constexpr const char* kMethodSchema = R"json({"type": "object", "required": ["worst_frame"], "additionalProperties": false, "properties": {"worst_frame": {"type": "object", "required": ["time", "alpha_rmse"], "additionalProperties": false, "properties": {"time": {"type": "number"}, "alpha_rmse": {"type": "number", "minimum": 0}}}, "pictures": {"type": "object", "required": ["alpha_error"], "properties": {"alpha_error": {"type": "string"}}}}})json";

const MetricGroup& pixel_group() {
  static const MetricGroup row = {"pixel",
                                  "per-pixel errors of A, tau, transmittance, radiance and distance",
                                  1,
                                  0,
                                  false,
                                  nullptr,
                                  pixel_frame,
                                  pixel_sequence,
                                  pixel_merge,
                                  {{"alpha rmse", "pixel.alpha.rmse", false},
                                   {"alpha max", "pixel.alpha.max", false},
                                   {"tau rmse", "pixel.tau.rmse", false},
                                   {"PSNR dB", "pixel.radiance.psnr", false}},
                                  {"pixel.alpha", "pixel.transmittance", "pixel.tau", "pixel.radiance", "pixel.distance_rel"},
                                  {"pixel.radiance.psnr"},
                                  true,
                                  nullptr, kFrameSchema, kMethodSchema};
  return row;
}

}  // namespace sbv
