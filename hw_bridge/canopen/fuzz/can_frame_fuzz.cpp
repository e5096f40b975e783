// libFuzzer target: built only with -DTORO_BUILD_FUZZERS=ON and clang (see run_fuzz.sh).
#include <cstddef>
#include <cstdint>

#include "fuzz_entry.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return toro::canopen::fuzz::frameFuzzOne(data, size);
}
