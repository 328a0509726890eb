# aeroscan_add_module(NAME SOURCES ... [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
# Makes the library aeroscan_NAME. Includes are rooted at the source tree
# ("scenes/mesh.h"), so every module sees the others through one include path;
# the direction rules of docs/ARCHITECTURE.md are kept by what each module
# links and checked over every include by architecture/IncludeRules.
function(aeroscan_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  add_library(aeroscan_${name} STATIC ${ARG_SOURCES})
  target_include_directories(aeroscan_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(aeroscan_${name} PUBLIC ${ARG_PUBLIC_LIBS} PRIVATE ${ARG_PRIVATE_LIBS})
  target_compile_options(aeroscan_${name} PRIVATE ${AEROSCAN_WARNINGS})
  set_target_properties(aeroscan_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# aeroscan_add_test(MODULE NAME SOURCES ... [LIBS ...] [LABELS ...])
# Builds one GoogleTest executable and registers each of its tests with CTest
# as MODULE/Suite.Test, with AEROSCAN_DATA_DIR pointing at the shared data
# (from the environment at configure time, else ../shared/data).
function(aeroscan_add_test module name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  set(target test_${module}_${name})
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_LIBS} GTest::gtest_main)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${target} PRIVATE ${AEROSCAN_WARNINGS})
  # The binary under test is compiled in (an environment list would be split
  # by gtest_discover_tests); AEROSCAN_BIN in the environment overrides it.
  target_compile_definitions(${target} PRIVATE AEROSCAN_BIN_PATH="$<TARGET_FILE:aeroscan>")
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  set(data_dir "$ENV{AEROSCAN_DATA_DIR}")
  if(NOT data_dir)
    get_filename_component(data_dir "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
  endif()
  gtest_discover_tests(${target}
    TEST_PREFIX "${module}/"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    PROPERTIES
      TIMEOUT ${ARG_TIMEOUT}
      ENVIRONMENT "AEROSCAN_DATA_DIR=${data_dir}"
    DISCOVERY_TIMEOUT 60)
  # Labels are set once the tests are discovered: gtest_discover_tests
  # flattens list-valued PROPERTIES, so LABELS "apps;report" would keep only
  # "apps" (and take "report" for a property name).
  set(labels_file ${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake)
  file(WRITE ${labels_file}
    "if(DEFINED ${target}_TESTS)\n"
    "  set_tests_properties(\${${target}_TESTS} PROPERTIES LABELS \"${module};${ARG_LABELS}\")\n"
    "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels_file})
endfunction()
