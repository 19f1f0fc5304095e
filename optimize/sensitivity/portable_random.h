// Draws that are the same on every platform and standard library (unlike
// std::uniform_real_distribution and std::uniform_int_distribution, whose
// algorithms are the library's), so that a design drawn from a seed, and
// the report computed from it, can be re-run anywhere bit for bit.
#pragma once

#include <cstdint>
#include <random>

namespace rowflow::sensitivity {

// A double in [0, 1) from the top 53 bits of one draw (every value a
// multiple of 2^-53).
inline double UnitDraw(std::mt19937_64& gen) { return static_cast<double>(gen() >> 11) * 0x1.0p-53; }

// An integer uniform in [0, n), n >= 1, without modulo bias: draws below
// 2^64 mod n are rejected.
inline uint64_t IndexDraw(std::mt19937_64& gen, uint64_t n) {
  const uint64_t reject_below = (0 - n) % n;  // 2^64 mod n
  uint64_t x = gen();
  while (x < reject_below) x = gen();
  return x % n;
}

}  // namespace rowflow::sensitivity
