#include <sbv/splat/budget.h>

namespace sbv {

const std::vector<BudgetStage>& budget_stages() {
  static const std::vector<BudgetStage> kBudgetStages = {
      {"ray-centre distance", nullptr, [](SplatOptions& so, const std::vector<float>*) { so.exact_d = true; }, nullptr, false, false,
       "intrinsic approximation", [](const SplatOptions& so) { return so.exact_d; }, false},
      {"interval centre", nullptr, [](SplatOptions& so, const std::vector<float>*) { so.exact_centre = true; }, nullptr, false, false,
       "intrinsic approximation", [](const SplatOptions& so) { return so.exact_centre; }, false},
      {"near clip", nullptr, nullptr, "exact already: Fmin = f |Q| / -Q.z with Q on the pixel ray is f / -v.z", false, false, nullptr, nullptr, true},
      {"distance map", nullptr, [](SplatOptions& so, const std::vector<float>* d) { so.distance_map = d; }, nullptr, false, false, nullptr,
       [](const SplatOptions& so) { return so.distance_map != nullptr; }, false},
      {"coverage", nullptr, [](SplatOptions& so, const std::vector<float>*) { so.exact_coverage = true; }, nullptr, true, false, nullptr,
       [](const SplatOptions& so) { return so.exact_coverage; }, false},
      {"particle target", [](const Scene&, const SplatOptions& so) { return so.particle_scale > 1; },
       [](SplatOptions& so, const std::vector<float>*) { so.particle_scale = 1; }, nullptr, false, false, nullptr,
       [](const SplatOptions& so) { return so.particle_scale == 1; }, true},
      {"storage", [](const Scene&, const SplatOptions& so) { return so.distance_half || so.target_8bit || so.target_half; },
       [](SplatOptions& so, const std::vector<float>*) { so.distance_half = so.target_8bit = so.target_half = false; }, nullptr, false, false, nullptr,
       [](const SplatOptions& so) { return !so.distance_half && !so.target_8bit && !so.target_half; }, true},
      {"layers", [](const Scene&, const SplatOptions& so) { return so.separate_layers; },
       [](SplatOptions& so, const std::vector<float>*) { so.separate_layers = false; }, nullptr, false, true, nullptr,
       [](const SplatOptions& so) { return !so.separate_layers; }, true},
      {"tables", nullptr, [](SplatOptions& so, const std::vector<float>*) { so.phase_table = false; }, nullptr, false, true, nullptr,
       [](const SplatOptions& so) { return !so.phase_table; }, false},
      // The article's BBRad texture: only fire with a detail texture reads
      // it per fragment (a fire particle's one colour is exact otherwise).
      {"black-body table",
       [](const Scene& scene, const SplatOptions&) {
         for (const ParticleSystem& ps : scene.particles)
           if (ps.kind == ParticleKind::fire && ps.detail.texture >= 0) return true;
         return false;
       },
       [](SplatOptions& so, const std::vector<float>*) { so.blackbody_table = false; }, nullptr, false, true, nullptr,
       [](const SplatOptions& so) { return !so.blackbody_table; }, false},
      {"intrinsic approximation", nullptr, [](SplatOptions& so, const std::vector<float>*) { so.exact_fragment = true; }, nullptr, false, false, nullptr,
       [](const SplatOptions& so) { return so.exact_fragment; }, false},
  };
  return kBudgetStages;
}

SplatOptions all_exact(SplatOptions so, const std::vector<float>* exact_distance) {
  for (const BudgetStage& s : budget_stages())
    if (s.make_exact) s.make_exact(so, exact_distance);
  return so;
}

}  // namespace sbv
