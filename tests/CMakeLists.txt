add_subdirectory(base)
add_subdirectory(scenes)
add_subdirectory(drone_io)
add_subdirectory(planner)
add_subdirectory(stereo)
add_subdirectory(reconstruction)
add_subdirectory(apps)

# The module order of docs/ARCHITECTURE.md, checked over every include; the
# self-test plants violations so the check is known to fail when it should.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME architecture/IncludeRules
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_includes.py --root ${PROJECT_SOURCE_DIR})
  add_test(NAME architecture/IncludeRulesFindPlantedViolations
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_includes.py --self-test)
  set_tests_properties(architecture/IncludeRules architecture/IncludeRulesFindPlantedViolations
                       PROPERTIES LABELS architecture)
endif()
