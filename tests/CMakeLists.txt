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
  # Every source as clang-format writes it (.clang-format), and the check
  # itself seen to fail on a planted misformatted file.
  add_test(NAME architecture/ClangFormat
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_format.py --root ${PROJECT_SOURCE_DIR})
  add_test(NAME architecture/ClangFormatFindsAPlantedMisformat
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_format.py --self-test)
  set_tests_properties(architecture/IncludeRules architecture/IncludeRulesFindPlantedViolations
                       architecture/ClangFormat architecture/ClangFormatFindsAPlantedMisformat
                       PROPERTIES LABELS architecture)
endif()
