# Stereo benchmark (issue 7): our SGM against OpenCV's StereoSGBM on the
# shared Middlebury pairs and a rendered 1280x720 pair, one process per
# configuration so that each peak memory is its own.
#   build/bench/bench_stereo [--data DIR] [--threads 2] [--big]
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
add_executable(bench_stereo ${CMAKE_CURRENT_SOURCE_DIR}/bench_stereo.cc)
target_include_directories(bench_stereo PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_stereo PRIVATE aeroscan_stereo aeroscan_scenes nlohmann_json::nlohmann_json
                      opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d OpenMP::OpenMP_CXX)
target_compile_options(bench_stereo PRIVATE ${AEROSCAN_WARNINGS})
