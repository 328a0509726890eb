# The SGM core and SGM-Forest. It includes only base/ of aeroscan's.
# SIMD kernels live in their own files with per-file flags; the library picks
# them at run time (kernels_dispatch.cc), so one binary runs on any x86-64.
aeroscan_add_module(stereo
  SOURCES
    image.cc sgm.cc forest.cc forest_training.cc postprocess.cc metrics.cc pfm.cc kernels_scalar.cc kernels_dispatch.cc
    kernels_avx2.cc kernels_avx512.cc
  PUBLIC_LIBS aeroscan_base OpenMP::OpenMP_CXX)
# OpenCV's random forest trains SGM-Forest (forest_training.cc); inference is our own.
find_package(OpenCV REQUIRED COMPONENTS core ml)
target_link_libraries(aeroscan_stereo PRIVATE opencv_core opencv_ml)
target_include_directories(aeroscan_stereo SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
set_source_files_properties(kernels_avx2.cc PROPERTIES COMPILE_OPTIONS "-mavx2;-mpopcnt;-mbmi2")
set_source_files_properties(kernels_avx512.cc PROPERTIES
  COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512vl;-mavx2;-mpopcnt;-mbmi2;-Wno-maybe-uninitialized")
# (GCC 12 warns spuriously inside its own AVX-512 set1 intrinsics.)
target_compile_options(aeroscan_stereo PRIVATE -O3)
set_source_files_properties(forest.cc PROPERTIES COMPILE_DEFINITIONS
  "AEROSCAN_DEFAULT_FOREST=\"${PROJECT_SOURCE_DIR}/stereo/models/sgm_forest_8paths.forest\"")
