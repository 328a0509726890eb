find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
find_package(tinyxml2 REQUIRED)

aeroscan_add_module(drone_io
  SOURCES photo_metadata.cc simulator.cc
          xml_tree.cc mission_format.cc mission_mavlink.cc mission_litchi.cc
          mission_dji_kmz.cc mission_kml_geojson.cc photo_import.cc
  PUBLIC_LIBS aeroscan_scenes
  PRIVATE_LIBS exiv2lib PROJ::proj nlohmann_json::nlohmann_json PkgConfig::LIBZIP
               tinyxml2::tinyxml2
               opencv_core opencv_imgproc opencv_imgcodecs)
