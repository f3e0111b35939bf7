// The numerical stress suite of the exact reference: scenes at the edges
// of what doubles and Embree's floats can hold (far from the origin, tiny
// and huge radii, grazing rays, the eye inside a particle, extreme near and
// far planes, optical depths from 1e-16 to 1e4). Each case renders with
// the real pipeline and reports its worst relative error against a long
// double or closed-form answer, beside the bound it must stay under.
// One row per case in kStressCases: `sbv stress` and ctest read the table.
#pragma once

#include <string>
#include <vector>

namespace sbv {

struct StressResult {
  double worst = 0.0;   // worst relative error over the case's samples (1 = a miss)
  size_t samples = 0;   // pixels or rays compared
};

struct StressCase {
  const char* name;
  const char* what;     // what is compared against what
  double bound;         // worst must stay at or below this
  StressResult (*run)();
};

extern const StressCase kStressCases[];
extern const size_t kStressCaseCount;

}  // namespace sbv
