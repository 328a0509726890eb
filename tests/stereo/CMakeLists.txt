# stereo tests (issue 7). The whole suite runs in well under a minute on two
# cores; heavy runs belong in bench/bench_stereo.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
aeroscan_add_test(stereo kernels SOURCES test_kernels.cc LIBS aeroscan_stereo)
aeroscan_add_test(stereo sgm SOURCES test_sgm.cc LIBS aeroscan_stereo)
aeroscan_add_test(stereo proposals SOURCES test_proposals.cc LIBS aeroscan_stereo)
aeroscan_add_test(stereo forest SOURCES test_forest.cc LIBS aeroscan_stereo)
aeroscan_add_test(stereo metrics SOURCES test_metrics.cc LIBS aeroscan_stereo)
aeroscan_add_test(stereo middlebury SOURCES test_middlebury.cc
  LIBS aeroscan_stereo opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json)
aeroscan_add_test(stereo cli SOURCES test_stereo_cli.cc
  LIBS aeroscan_stereo aeroscan_scenes opencv_core opencv_imgcodecs)
add_dependencies(test_stereo_cli aeroscan)

# One binary on CPUs without AVX-512, or without AVX2: the kernel and matcher
# tests again under QEMU's user-mode emulation of a Haswell (AVX2) and a
# Nehalem (SSE4.2). The run-time dispatch must pick the AVX2 or the scalar
# kernels there, and no wider instruction may have leaked into them (the
# emulator stops on one it does not offer).
find_program(QEMU_X86_64 qemu-x86_64)
if(QEMU_X86_64)
  foreach(cpu_isa "Haswell;avx2" "Nehalem;scalar")
    list(GET cpu_isa 0 cpu)
    list(GET cpu_isa 1 isa)
    foreach(suite kernels sgm)
      set(name stereo/${suite}_on_${cpu})
      add_test(NAME ${name} COMMAND ${QEMU_X86_64} -cpu ${cpu} $<TARGET_FILE:test_stereo_${suite}>)
      set_tests_properties(${name} PROPERTIES LABELS stereo TIMEOUT 600
        ENVIRONMENT "AEROSCAN_EXPECT_ISA=${isa}")
    endforeach()
  endforeach()
endif()
