set(libs aeroscan_drone_io exiv2lib opencv_core opencv_imgcodecs)
aeroscan_add_test(drone_io photo_metadata SOURCES test_photo_metadata.cc LIBS ${libs})
aeroscan_add_test(drone_io simulator SOURCES test_simulator.cc LIBS ${libs})

set(drone_io_libs aeroscan_drone_io)
aeroscan_add_test(drone_io mission_format SOURCES test_mission_format.cc LIBS ${drone_io_libs})
target_compile_definitions(test_drone_io_mission_format PRIVATE
  AEROSCAN_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
aeroscan_add_test(drone_io xml_tree SOURCES test_xml_tree.cc LIBS ${drone_io_libs})
aeroscan_add_test(drone_io photo_import SOURCES test_photo_import.cc LIBS ${libs})
aeroscan_add_test(drone_io mission_cli SOURCES test_mission_cli.cc LIBS ${drone_io_libs})
add_dependencies(test_drone_io_mission_cli aeroscan)
