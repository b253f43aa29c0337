// Internal to nn/pointwise.cpp and nn/depthwise.cpp: 64-byte aligned packed weights.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <string>

#include "core/error.h"

namespace p2cws::nn::internal {

// `count` zeroed floats, 64-byte aligned, rounded up to whole cache lines; free with std::free.
// `what` names the weights in the out-of-memory error.
inline float* AlignedZeroFloats(size_t count, const char* what) {
  const size_t bytes = ((count * sizeof(float) + 63) / 64) * 64;
  auto* p = static_cast<float*>(std::aligned_alloc(64, bytes));
  if (!p) throw core::Error(std::string("nn: out of memory packing ") + what);
  std::memset(p, 0, bytes);
  return p;
}

}  // namespace p2cws::nn::internal
