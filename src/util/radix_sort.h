// A stable radix sort of (64-bit key, index) records, and the key that
// orders doubles: for the renderer's back-to-front sort, which otherwise
// compares its way through every particle of every frame, and for the
// metrics' percentile histogram (kth_smallest).
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

namespace sbv {

struct RadixItem {
  uint64_t key;
  uint32_t index;
};

// Unsigned key in the order of the doubles: a < b exactly where key(a) <
// key(b), and -0 and +0 one key (d + 0.0 makes -0 +0); the sign bit set
// for positive values, every bit flipped for negative ones. Not for NaN.
inline uint64_t radix_key(double d) {
  d += 0.0;
  uint64_t u;
  std::memcpy(&u, &d, sizeof u);
  return (u >> 63) ? ~u : u | (uint64_t(1) << 63);
}

// Sorts `a` by key, increasing, keeping the order of equal keys (LSD, six
// 11-bit digits; a digit every key shares costs no pass). `tmp` is scratch.
inline void radix_sort(std::vector<RadixItem>& a, std::vector<RadixItem>& tmp) {
  constexpr int kDigits = 6, kBits = 11, kBuckets = 1 << kBits;
  const size_t n = a.size();
  if (n < 2) return;
  std::vector<std::array<uint32_t, kBuckets>> count(kDigits);
  for (auto& c : count) c.fill(0);
  for (const RadixItem& it : a)
    for (int d = 0; d < kDigits; ++d) ++count[size_t(d)][(it.key >> (d * kBits)) & (kBuckets - 1)];
  tmp.resize(n);
  for (int d = 0; d < kDigits; ++d) {
    std::array<uint32_t, kBuckets>& c = count[size_t(d)];
    if (c[(a[0].key >> (d * kBits)) & (kBuckets - 1)] == n) continue;  // one digit for all
    uint32_t sum = 0;
    for (uint32_t& k : c) {
      const uint32_t x = k;
      k = sum;
      sum += x;
    }
    for (const RadixItem& it : a) tmp[c[(it.key >> (d * kBits)) & (kBuckets - 1)]++] = it;
    a.swap(tmp);
  }
}

}  // namespace sbv
