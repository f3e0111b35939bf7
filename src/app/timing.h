// Wall-clock timing shared by the validator, the sweep and the scaling study.
#pragma once

#include <algorithm>
#include <chrono>
#include <vector>

namespace sbv {

// Wall seconds since t0.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The median, min and max wall seconds of `repeats` (>= 1) calls of `run`.
struct RepeatTimes {
  double median = 0, min = 0, max = 0;
};
template <class F>
RepeatTimes time_repeats(int repeats, F&& run) {
  std::vector<double> s;
  for (int k = 0; k < repeats; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    run();
    s.push_back(seconds_since(t0));
  }
  std::sort(s.begin(), s.end());
  const size_t n = s.size();
  return {n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]), s.front(), s.back()};
}

}  // namespace sbv
