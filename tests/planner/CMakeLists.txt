aeroscan_add_test(planner flight_patterns SOURCES test_flight_patterns.cc LIBS aeroscan_planner)
aeroscan_add_test(planner coverage SOURCES test_coverage.cc LIBS aeroscan_planner)
aeroscan_add_test(planner orienteering SOURCES test_orienteering.cc LIBS aeroscan_planner)
aeroscan_add_test(planner plan_verifier SOURCES test_plan_verifier.cc LIBS aeroscan_planner)
aeroscan_add_test(planner planner SOURCES test_planner.cc LIBS aeroscan_planner)
aeroscan_add_test(planner planner_cli SOURCES test_planner_cli.cc LIBS aeroscan_scenes nlohmann_json::nlohmann_json)
add_dependencies(test_planner_planner_cli aeroscan)
aeroscan_add_test(planner reconstructability SOURCES test_reconstructability.cc LIBS aeroscan_planner)
target_link_libraries(test_planner_reconstructability PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(test_planner_reconstructability PRIVATE AEROSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The committed fit is what scripts/fit_reconstructability.py makes of the
# committed stereo measurements.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME planner/FitReconstructability.ReproducesTheCommittedFit
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/fit_reconstructability.py
                   ${PROJECT_SOURCE_DIR}/docs/calibration/stereo_success.csv
                   --check ${PROJECT_SOURCE_DIR}/docs/calibration/reconstructability_fit.json)
  set_tests_properties(planner/FitReconstructability.ReproducesTheCommittedFit PROPERTIES LABELS planner)
endif()
aeroscan_add_test(planner free_space_clearance SOURCES test_free_space_clearance.cc LIBS aeroscan_planner)
