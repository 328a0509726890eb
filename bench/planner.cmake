# End-to-end planner benchmark (not Google Benchmark: one table per run).
# Run: build/bench/bench_planner [--quick] [--no-sweep] [--sweep-only]
add_executable(bench_planner bench_planner.cc)
target_include_directories(bench_planner PRIVATE ${PROJECT_SOURCE_DIR})
get_filename_component(aeroscan_bench_data_dir "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
target_compile_definitions(bench_planner PRIVATE AEROSCAN_DEFAULT_DATA_DIR="${aeroscan_bench_data_dir}")
target_link_libraries(bench_planner PRIVATE aeroscan_planner aeroscan_scenes OpenMP::OpenMP_CXX)

# The closed loop end to end: runs `aeroscan demo` per scene x seed x budget
# and tabulates its report (not Google Benchmark; one table per run).
# Run: build/bench/bench_closed_loop [--size quick|full] [--scene S --seed N --budget B]
add_executable(bench_closed_loop bench_closed_loop.cc)
target_compile_definitions(bench_closed_loop PRIVATE AEROSCAN_DEFAULT_DATA_DIR="${aeroscan_bench_data_dir}"
                                                     AEROSCAN_CLI_PATH="$<TARGET_FILE:aeroscan>")
target_link_libraries(bench_closed_loop PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(bench_closed_loop aeroscan)

# Safety with the first flight's free space: the exact verifier against dense
# sampling, then `aeroscan demo --plans-only` with and without the map.
# Run: build/bench/bench_free_space_safety [--verifier-only] [--seeds 1-10] [--budgets 300,600]
add_executable(bench_free_space_safety bench_free_space_safety.cc)
target_include_directories(bench_free_space_safety PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(bench_free_space_safety PRIVATE AEROSCAN_CLI_PATH="$<TARGET_FILE:aeroscan>")
target_link_libraries(bench_free_space_safety PRIVATE aeroscan_planner aeroscan_scenes nlohmann_json::nlohmann_json)
add_dependencies(bench_free_space_safety aeroscan)
target_compile_options(bench_planner PRIVATE ${AEROSCAN_WARNINGS})
target_compile_options(bench_closed_loop PRIVATE ${AEROSCAN_WARNINGS})
target_compile_options(bench_free_space_safety PRIVATE ${AEROSCAN_WARNINGS})

# The coarse mesh's own error estimate against the true surface, on demo
# run folders (what the planner's per-triangle margin padding leaves uncovered).
# Run: build/bench/bench_mesh_error RUN_DIR...
add_executable(bench_mesh_error bench_mesh_error.cc)
target_include_directories(bench_mesh_error PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_mesh_error PRIVATE aeroscan_planner aeroscan_reconstruction aeroscan_scenes nlohmann_json::nlohmann_json)
target_compile_options(bench_mesh_error PRIVATE ${AEROSCAN_WARNINGS})
