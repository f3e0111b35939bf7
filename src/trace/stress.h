// The numerical stress suite of the exact reference: scenes at the edges of
// what doubles and floats can hold (nested rotated nodes 1e9 to 1e15 from
// the origin, far tilted triangles, narrow-field edges, grazing rays, tiny
// radii, the far plane, optical depths from 1e-16 to 1e4). Each row writes
// a glTF file, loads it and renders it with the whole pipeline, and scores
// the reference's channels against expected values computed by independent
// code in 113-bit binary128 arithmetic from the file's own numbers (never
// sbv's view functions). Each row names a fault (trace/reference.h) that
// the reference is rerun with: the row must fail under it, which shows that
// the row can fail for the error it guards against.
// One row per case in kStressCases: `sbv stress` and ctest read the table.
#pragma once

#include <sbv/trace/reference.h>

#include <string>
#include <vector>

namespace sbv {

struct StressResult {
  double worst = 0.0;   // worst relative error over the case's samples (1 = a hit or miss decided wrongly)
  size_t samples = 0;   // pixels compared
};

struct StressCase {
  const char* name;
  const char* what;     // what is compared against what
  double bound;         // worst must stay at or below this
  Fault fault;          // the planted fault that must make the row exceed its bound
  StressResult (*run)(Fault fault);
  std::string (*scene)();  // the row's glTF file (the first of a row of several)
};

extern const StressCase kStressCases[];
extern const size_t kStressCaseCount;

}  // namespace sbv
