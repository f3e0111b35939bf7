// The pixel metric group: per-pixel errors of A, tau, transmittance, radiance and distance (metrics/metrics.h). One file and
// one row: its compute, merge, console columns and gate paths are the row
// below; the table (metric_groups(), validation.cpp) lists it.
#include <sbv/app/pipeline.h>

namespace sbv {
namespace {

void pixel_frame(MethodFrame& m, Sequence&, nlohmann::json& fj) { fj["pixel"] = pixel_metrics(m.img, m.frame.ref, true, m.opt.fraction); }

}  // namespace

// Its part of results.schema.json (report/schemas/): the schema of a
// frame's "pixel" and of a method's (nullptr: none there).
constexpr const char* kFrameSchema = R"json({"$ref": "#/definitions/pixel"})json";
constexpr const char* kMethodSchema = nullptr;

const MetricGroup& pixel_group() {
  static const MetricGroup row = {"pixel",
                                  "per-pixel errors of A, tau, transmittance, radiance and distance",
                                  1,
                                  0,
                                  false,
                                  nullptr,
                                  pixel_frame,
                                  nullptr,
                                  nullptr,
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
