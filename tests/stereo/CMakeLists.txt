# stereo tests (issue 7). The whole suite runs in well under a minute on two
# cores; heavy runs belong in bench/bench_stereo.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
aeroscan_add_test(stereo kernels SOURCES test_kernels.cc LIBS aeroscan_stereo)
aeroscan_add_test(stereo sgm SOURCES test_sgm.cc LIBS aeroscan_stereo)
aeroscan_add_test(stereo metrics SOURCES test_metrics.cc LIBS aeroscan_stereo)
aeroscan_add_test(stereo rectify SOURCES test_rectify.cc LIBS aeroscan_stereo aeroscan_scenes)
aeroscan_add_test(stereo middlebury SOURCES test_middlebury.cc
  LIBS aeroscan_stereo opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json)
aeroscan_add_test(stereo cli SOURCES test_stereo_cli.cc
  LIBS aeroscan_stereo aeroscan_scenes opencv_core opencv_imgcodecs)
add_dependencies(test_stereo_cli aeroscan)
