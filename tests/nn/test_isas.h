// The kernel sets of ours (nn/isa.h) that this CPU can run, for tests that run every one of
// them. A CPU with none (no AVX2: x86 before 2013, or ARM) runs no kernel of ours: there those
// tests skip, and under P2CWS_REQUIRE_DATA=1 they fail, as for missing data.
#pragma once

#include <vector>

#include "common/test_paths.h"
#include "nn/isa.h"

namespace p2cws::testing {

inline std::vector<nn::Isa> KernelIsas() {
  std::vector<nn::Isa> out;
  for (nn::Isa isa : nn::IsasOfThisCpu()) {
    if (isa != nn::Isa::kBaseline) out.push_back(isa);
  }
  return out;
}

}  // namespace p2cws::testing

#define P2CWS_REQUIRE_KERNEL_ISAS()                                               \
  P2CWS_REQUIRE_OR_SKIP_(                                                         \
      p2cws::testing::KernelIsas().empty(),                                       \
      "this CPU has none of our kernel sets (" + p2cws::nn::DescribeIsas() + ")", \
      "every layer runs on XNNPACK's kernels here; run on x86-64 with "           \
      "AVX2 + FMA or AVX-512F")
