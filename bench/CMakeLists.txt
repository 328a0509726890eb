# Benchmarks (Google Benchmark). Run: build/bench/bench_ray_caster, build/bench/bench_renderer.
function(aeroscan_add_benchmark name)
  add_executable(${name} ${name}.cc)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARGN} benchmark::benchmark_main OpenMP::OpenMP_CXX)
  target_compile_options(${name} PRIVATE ${AEROSCAN_WARNINGS})
endfunction()

aeroscan_add_benchmark(bench_ray_caster aeroscan_scenes)
aeroscan_add_benchmark(bench_renderer aeroscan_scenes)

# Each module's benchmarks live in bench/<module>.cmake.
foreach(module stereo planner drone_io reconstruction)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${module}.cmake)
  endif()
endforeach()

# Point and segment distance to a mesh: ours (Embree) against CGAL's AABB tree.
# Run: build/bench/bench_mesh_distance [--scene block|tower|FILE] [--points N]
find_package(CGAL REQUIRED)
add_executable(bench_mesh_distance bench_mesh_distance.cc)
target_include_directories(bench_mesh_distance PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_mesh_distance PRIVATE aeroscan_scenes CGAL::CGAL OpenMP::OpenMP_CXX)
target_compile_options(bench_mesh_distance PRIVATE ${AEROSCAN_WARNINGS})

# Every benchmark program reads its command line with CLI11 (bench/bench_args.h).
foreach(bench bench_mesh_distance bench_planner bench_closed_loop bench_free_space_safety
              bench_reconstruction bench_stereo_success bench_stereo bench_mesh_error)
  if(TARGET ${bench})
    target_include_directories(${bench} PRIVATE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${bench} PRIVATE CLI11::CLI11)
  endif()
endforeach()
