# The SGM core (issue 7). It includes nothing else of aeroscan's.
# SIMD kernels live in their own files with per-file flags; the library picks
# them at run time (kernels_dispatch.cc), so one binary runs on any x86-64.
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d)
aeroscan_add_module(stereo
  SOURCES
    image.cc sgm.cc postprocess.cc metrics.cc pfm.cc rectify.cc kernels_scalar.cc kernels_dispatch.cc
    kernels_avx2.cc kernels_avx512.cc
  PUBLIC_LIBS OpenMP::OpenMP_CXX
  PRIVATE_LIBS opencv_core opencv_imgproc opencv_calib3d)
set_source_files_properties(kernels_avx2.cc PROPERTIES COMPILE_OPTIONS "-mavx2;-mpopcnt;-mbmi2")
set_source_files_properties(kernels_avx512.cc PROPERTIES
  COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512vl;-mavx2;-mpopcnt;-mbmi2;-Wno-maybe-uninitialized")
# (GCC 12 warns spuriously inside its own AVX-512 set1 intrinsics.)
target_compile_options(aeroscan_stereo PRIVATE -O3)
