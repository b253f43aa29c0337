// libFuzzer target (tools/fuzz.sh builds it with clang-14 -fsanitize=fuzzer,address,undefined).
#include "fuzz_entries.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  p2cws::v2x::fuzz::FuzzMapemSpatemDecoders(data, size);
  return 0;
}
