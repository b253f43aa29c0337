#include "nn/isa.h"

#include <cstdlib>

#include "core/error.h"

namespace p2cws::nn {

const char* IsaName(Isa isa) {
  switch (isa) {
    case Isa::kAvx512:
      return "avx512";
    case Isa::kAvx2:
      return "avx2";
    case Isa::kBaseline:
      break;
  }
  return "baseline";
}

bool ParseIsa(const std::string& text, Isa* isa) {
  for (Isa i : {Isa::kBaseline, Isa::kAvx2, Isa::kAvx512}) {
    if (text == IsaName(i)) {
      *isa = i;
      return true;
    }
  }
  return false;
}

bool CpuHas(Isa isa) {
  switch (isa) {
    case Isa::kBaseline:
      return true;
#if defined(P2CWS_NN_X86)
    case Isa::kAvx2: {
      static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
      return has;
    }
    case Isa::kAvx512: {
      static const bool has = __builtin_cpu_supports("avx512f");
      return has;
    }
#else
    case Isa::kAvx2:
    case Isa::kAvx512:
      return false;
#endif
  }
  return false;
}

std::vector<Isa> IsasOfThisCpu() {
  std::vector<Isa> out;
  for (Isa i : {Isa::kAvx512, Isa::kAvx2, Isa::kBaseline}) {
    if (CpuHas(i)) out.push_back(i);
  }
  return out;
}

Isa BestIsa() { return IsasOfThisCpu().front(); }

Isa SelectedIsa() {
  const char* own = std::getenv("P2CWS_NN_OWN_KERNELS");
  const char* env = std::getenv("P2CWS_NN_ISA");
  if (!env || !*env) return own && std::string(own) == "0" ? Isa::kBaseline : BestIsa();
  Isa isa = Isa::kBaseline;
  if (!ParseIsa(env, &isa)) {
    throw core::Error(std::string("P2CWS_NN_ISA=") + env +
                      ": not a kernel set (avx512 | avx2 | baseline)");
  }
  if (!CpuHas(isa)) {
    throw core::Error(std::string("P2CWS_NN_ISA=") + env +
                      " asks for more than this CPU has: " + "its best is " + IsaName(BestIsa()));
  }
  return isa;
}

std::string DescribeIsas() {
#if defined(P2CWS_NN_X86)
  std::string s = "x86-64:";
#elif defined(__aarch64__)
  std::string s = "aarch64:";
#else
  std::string s = "this CPU:";
#endif
  for (Isa i : IsasOfThisCpu()) s += std::string(" ") + IsaName(i);
  try {
    s += std::string(" (") + IsaName(SelectedIsa()) + " selected)";
  } catch (const core::Error& e) {
    s += std::string(" (") + e.what() + ")";
  }
  return s;
}

}  // namespace p2cws::nn
