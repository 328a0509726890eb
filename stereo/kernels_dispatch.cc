// Run-time choice of kernels: the binary carries all variants and asks the
// CPU which it may run, so it never executes AVX-512 code on a CPU without.
#include "stereo/internal/kernels.h"

namespace aeroscan::stereo::internal {

bool CpuHasAvx2() {
#if defined(__x86_64__) || defined(__i386__)
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("popcnt");
#else
  return false;
#endif
}

bool CpuHasAvx512() {
#if defined(__x86_64__) || defined(__i386__)
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512vl") && CpuHasAvx2();
#else
  return false;
#endif
}

}  // namespace aeroscan::stereo::internal
