set(libs aeroscan_drone_io exiv2lib opencv_core opencv_imgcodecs)
aeroscan_add_test(drone_io geoid SOURCES test_geoid.cc LIBS ${libs})
aeroscan_add_test(drone_io photo_metadata SOURCES test_photo_metadata.cc LIBS ${libs})
aeroscan_add_test(drone_io simulator SOURCES test_simulator.cc LIBS ${libs})
