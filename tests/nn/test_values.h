// Test helper for the kernel tests: deterministic values in [-1, 1) with many mantissa bits, so a
// wrong summation order or a wrong lane shows as a different float.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace p2cws::testing {

inline std::vector<float> Values(size_t n, uint32_t seed) {
  std::vector<float> v(n);
  for (auto& x : v) {  // xorshift32
    seed ^= seed << 13;
    seed ^= seed >> 17;
    seed ^= seed << 5;
    x = static_cast<float>(seed % 2000003) / 1000001.5f - 1.f;
  }
  return v;
}

}  // namespace p2cws::testing
