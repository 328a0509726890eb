add_executable(aeroscan
  main.cc cli_common.cc scene_commands.cc flight_commands.cc
  planner_commands.cc mission_commands.cc stereo_commands.cc reconstruction_commands.cc)
target_include_directories(aeroscan PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(aeroscan PRIVATE aeroscan_scenes aeroscan_drone_io aeroscan_planner
                      aeroscan_reconstruction
                      CLI11::CLI11 nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)
# Modules that exist once their issue lands link here too.
if(TARGET aeroscan_stereo)
  target_link_libraries(aeroscan PRIVATE aeroscan_stereo)
endif()
target_compile_options(aeroscan PRIVATE -Wall -Wextra)
