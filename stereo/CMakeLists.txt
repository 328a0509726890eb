# The SGM core. It includes only base/ of aeroscan's.
# SIMD kernels live in their own files with per-file flags; the library picks
# them at run time (kernels_dispatch.cc), so one binary runs on any x86-64.
aeroscan_add_module(stereo
  SOURCES
    image.cc sgm.cc postprocess.cc metrics.cc pfm.cc kernels_scalar.cc kernels_dispatch.cc
    kernels_avx2.cc kernels_avx512.cc
  PUBLIC_LIBS aeroscan_base OpenMP::OpenMP_CXX)
set_source_files_properties(kernels_avx2.cc PROPERTIES COMPILE_OPTIONS "-mavx2;-mpopcnt;-mbmi2")
set_source_files_properties(kernels_avx512.cc PROPERTIES
  COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512vl;-mavx2;-mpopcnt;-mbmi2;-Wno-maybe-uninitialized")
# (GCC 12 warns spuriously inside its own AVX-512 set1 intrinsics.)
target_compile_options(aeroscan_stereo PRIVATE -O3)
