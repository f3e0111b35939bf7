// The one parallel loop over the rows of an image: bands of rows run as
// tasks, each with its own accumulator, merged in band order so the result
// does not depend on the schedule or the thread count. Internal (TBB): not
// a public header.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cstddef>
#include <vector>

namespace sbv {

// Calls body(y0, y1, acc) for bands [y0, y1) of `band_rows` rows covering
// [0, rows), in parallel, each band with a fresh Acc; returns the band
// accumulators merged with `acc += band` in band order.
template <class Acc, class Body>
Acc parallel_rows(int rows, int band_rows, Body&& body) {
  const int bands = rows > 0 ? (rows + band_rows - 1) / band_rows : 0;
  std::vector<Acc> per_band(static_cast<size_t>(bands));
  tbb::parallel_for(tbb::blocked_range<int>(0, bands, 1), [&](const tbb::blocked_range<int>& r) {
    for (int b = r.begin(); b != r.end(); ++b) {
      const int y0 = b * band_rows, y1 = y0 + band_rows < rows ? y0 + band_rows : rows;
      body(y0, y1, per_band[size_t(b)]);
    }
  });
  Acc total{};
  for (Acc& a : per_band) total += a;
  return total;
}

// No accumulator: a parallel loop over bands of rows.
struct NoAcc {
  NoAcc& operator+=(const NoAcc&) { return *this; }
};
template <class Body>
void parallel_rows(int rows, int band_rows, Body&& body) {
  parallel_rows<NoAcc>(rows, band_rows, [&](int y0, int y1, NoAcc&) { body(y0, y1); });
}

}  // namespace sbv
