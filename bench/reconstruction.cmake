# End-to-end reconstruction benchmark: runs the aeroscan binary on a
# simulated block flight and the shared real photo sets (one table per set).
# Run: build/bench/bench_reconstruction [--sets block,temple,turin]
add_executable(bench_reconstruction bench_reconstruction.cc)
target_include_directories(bench_reconstruction PRIVATE ${PROJECT_SOURCE_DIR})
get_filename_component(aeroscan_bench_data_dir "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
target_compile_definitions(bench_reconstruction PRIVATE AEROSCAN_DEFAULT_DATA_DIR="${aeroscan_bench_data_dir}"
                           AEROSCAN_BIN_PATH="$<TARGET_FILE:aeroscan>")
target_link_libraries(bench_reconstruction PRIVATE aeroscan_reconstruction aeroscan_scenes nlohmann_json::nlohmann_json)
add_dependencies(bench_reconstruction aeroscan)
target_compile_options(bench_reconstruction PRIVATE ${AEROSCAN_WARNINGS})

# Stereo success against view geometry (predicted recall's calibration).
# Run: build/bench/bench_stereo_success --out docs/calibration/stereo_success.csv
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_executable(bench_stereo_success bench_stereo_success.cc)
target_include_directories(bench_stereo_success PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_stereo_success PRIVATE aeroscan_reconstruction aeroscan_scenes opencv_core
                      opencv_imgproc opencv_imgcodecs OpenMP::OpenMP_CXX)
target_compile_options(bench_stereo_success PRIVATE ${AEROSCAN_WARNINGS})
