# Pictures of meshes and clouds (the demo report, `aeroscan snapshot`).
add_library(aeroscan_model_pictures STATIC model_pictures.cc)
target_include_directories(aeroscan_model_pictures PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aeroscan_model_pictures PUBLIC aeroscan_scenes opencv_core
                      PRIVATE opencv_imgproc opencv_imgcodecs)
target_compile_options(aeroscan_model_pictures PRIVATE ${AEROSCAN_WARNINGS})

# The planner's report folder (`plan --report`, each demo plan), a library so
# tests can call it directly.
add_library(aeroscan_plan_report STATIC plan_report.cc)
target_include_directories(aeroscan_plan_report PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aeroscan_plan_report PUBLIC aeroscan_planner aeroscan_scenes
                      PRIVATE aeroscan_model_pictures opencv_core)
target_compile_options(aeroscan_plan_report PRIVATE ${AEROSCAN_WARNINGS})

# The demo's report, a library of its own so tests can call it directly. Its
# page (web/src/report.html and report_page.js) is compiled in as text.
set(AEROSCAN_REPORT_WEB_SOURCES ${PROJECT_SOURCE_DIR}/web/src/report.html
                                ${PROJECT_SOURCE_DIR}/web/src/report_page.js)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${AEROSCAN_REPORT_WEB_SOURCES})
file(READ ${PROJECT_SOURCE_DIR}/web/src/report.html AEROSCAN_REPORT_HTML)
file(READ ${PROJECT_SOURCE_DIR}/web/src/report_page.js AEROSCAN_REPORT_PAGE_JS)
foreach(text AEROSCAN_REPORT_HTML AEROSCAN_REPORT_PAGE_JS)
  string(FIND "${${text}}" ")aeroscan_web" at)
  if(NOT at EQUAL -1)
    message(FATAL_ERROR "web/src: the report page may not contain ')aeroscan_web' (the C++ raw string's end)")
  endif()
endforeach()
configure_file(report_page_sources.cc.in ${CMAKE_CURRENT_BINARY_DIR}/report_page_sources.cc @ONLY)
add_library(aeroscan_demo_report STATIC demo_report.cc ${CMAKE_CURRENT_BINARY_DIR}/report_page_sources.cc)
target_include_directories(aeroscan_demo_report PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aeroscan_demo_report PUBLIC aeroscan_scenes aeroscan_model_pictures
                      PRIVATE nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)
target_compile_options(aeroscan_demo_report PRIVATE ${AEROSCAN_WARNINGS})

# The report's 3D viewer: web/src/viewer.js and three.js bundled by esbuild
# into one classic script (pages opened from file:// may not load ES
# modules). Both come from web/node_modules, which scripts/install_deps.sh
# fills with `npm ci`; nothing is downloaded here.
set(AEROSCAN_WEB_DIR ${PROJECT_SOURCE_DIR}/web)
set(AEROSCAN_VIEWER_BUNDLE ${CMAKE_BINARY_DIR}/web/report_viewer.js)
find_program(AEROSCAN_ESBUILD esbuild PATHS ${AEROSCAN_WEB_DIR}/node_modules/.bin NO_DEFAULT_PATH)
if(AEROSCAN_ESBUILD AND EXISTS ${AEROSCAN_WEB_DIR}/node_modules/three/package.json)
  add_custom_command(
    OUTPUT ${AEROSCAN_VIEWER_BUNDLE}
    COMMAND ${AEROSCAN_ESBUILD} src/viewer.js --bundle --format=iife --minify --target=es2019
            --log-level=warning --outfile=${AEROSCAN_VIEWER_BUNDLE}
    WORKING_DIRECTORY ${AEROSCAN_WEB_DIR}
    DEPENDS ${AEROSCAN_WEB_DIR}/src/viewer.js ${AEROSCAN_WEB_DIR}/package-lock.json
    COMMENT "Bundling the report viewer (web/src/viewer.js + three.js)")
  add_custom_target(aeroscan_report_viewer ALL DEPENDS ${AEROSCAN_VIEWER_BUNDLE})
  add_dependencies(aeroscan_demo_report aeroscan_report_viewer)
else()
  message(WARNING "web/node_modules has no esbuild or three: run scripts/install_deps.sh and "
                  "configure again; until then the demo report says its 3D viewer is unavailable")
endif()
# The path is compiled in either way, so a later build of the bundle is found.
target_compile_definitions(aeroscan_demo_report PRIVATE AEROSCAN_VIEWER_BUNDLE="${AEROSCAN_VIEWER_BUNDLE}")

add_executable(aeroscan
  main.cc cli_common.cc scene_commands.cc flight_commands.cc demo_command.cc
  planner_commands.cc mission_commands.cc stereo_commands.cc reconstruction_commands.cc)
target_include_directories(aeroscan PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(aeroscan PRIVATE aeroscan_scenes aeroscan_drone_io aeroscan_planner
                      aeroscan_reconstruction aeroscan_demo_report aeroscan_plan_report aeroscan_model_pictures
                      CLI11::CLI11 nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)
# Modules that exist once their issue lands link here too.
if(TARGET aeroscan_stereo)
  target_link_libraries(aeroscan PRIVATE aeroscan_stereo)
endif()
target_compile_options(aeroscan PRIVATE ${AEROSCAN_WARNINGS})
