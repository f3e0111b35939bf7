// The error budget's stages as a table (docs/budget.md): each
// replaces one approximation of the renderer by its exact counterpart, so
// the validator can tell how much of the error it causes. A method names
// the stages it has no approximation for in its own row (splat/method.h).
#pragma once

#include <sbv/splat/splat.h>

#include <vector>

namespace sbv {

struct BudgetStage {
  const char* label;
  // Whether the run has this approximation at all (the particle target only
  // below full resolution, the black-body table only with detailed fire);
  // nullptr: always.
  bool (*present)(const Scene& scene, const SplatOptions& so);
  // Makes it exact. nullptr: nothing to render (the stage is exact in every
  // method; `note` says why).
  void (*make_exact)(SplatOptions& so, const std::vector<float>* exact_distance);
  const char* note;
  // The coverage-exact render the artifact scores use is this stage's render.
  bool is_coverage_render;
  // It changes radiance only, never alpha (a phase or colour table, the
  // order of layers: transmittance is a product in any order). Left out of
  // the Shapley split of the alpha MSE, where its share is 0 by
  // construction and each stage doubles the renders.
  bool radiance_only;
  // The label of a stage that, made exact, makes this one moot: the
  // render no longer reads this stage's switch (the exact fragment has
  // no ray-centre distance or interval centre of its own). nullptr: none.
  // The Shapley split renders a set of stages with a moot one once, as
  // the set without it (the same bits: test Budget.MootStagesChangeNoBit).
  const char* moot_with;
  // Whether `so` has this stage made exact (nullptr: no switch, as
  // make_exact), and whether the OpenGL backend draws that exact version:
  // it refuses options with a stage made exact that it does not draw
  // (check_gl_support, gl/gl_renderer.h), reading these two fields.
  bool (*made_exact)(const SplatOptions& so);
  bool gl_draws_exact;
};

// In report order; the budget ends with "all of the above" (every stage exact).
const std::vector<BudgetStage>& budget_stages();

// `so` with every stage made exact.
SplatOptions all_exact(SplatOptions so, const std::vector<float>* exact_distance);

}  // namespace sbv
