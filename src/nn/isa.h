// nn::Isa — which of P2CWS's own convolution kernels run: AVX-512F, AVX2 + FMA (x86-64-v3), or
// none ("baseline": every layer on XNNPACK's kernels, which pick their own ISA — NEON on ARM).
//
// The default is the best this CPU has (and this build compiled: the x86 kernel files are built
// on x86-64 only, nn/CMakeLists.txt). P2CWS_NN_ISA=avx512|avx2|baseline forces a set, for
// comparing or testing a lower path on a bigger CPU; asking for more than the CPU has is an
// error naming both. P2CWS_NN_OWN_KERNELS=0 (older switch) means baseline.
//
// Every set computes the same bits: bias first, one FMA per term in XNNPACK's order, so a
// vector's width never changes a result (nn/pointwise.h, nn/depthwise.h).
#pragma once

#include <string>
#include <vector>

namespace p2cws::nn {

enum class Isa { kBaseline = 0, kAvx2 = 1, kAvx512 = 2 };

// "baseline" | "avx2" | "avx512".
const char* IsaName(Isa isa);
// The inverse of IsaName; false for any other text.
bool ParseIsa(const std::string& text, Isa* isa);

// This CPU can run `isa`'s kernels and this build has them (baseline: always).
bool CpuHas(Isa isa);
// The best set CpuHas, and every one of them, best first (baseline last).
Isa BestIsa();
std::vector<Isa> IsasOfThisCpu();

// P2CWS_NN_ISA (or P2CWS_NN_OWN_KERNELS=0) when set, else BestIsa(). Throws core::Error for an
// unknown name or a set above this CPU's, naming the variable, the request and the best.
Isa SelectedIsa();

// What this CPU is, for `p2cws info`: e.g. "x86-64: avx512 avx2 baseline (avx2 selected)".
std::string DescribeIsas();

}  // namespace p2cws::nn
