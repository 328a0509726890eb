aeroscan_add_module(drone_io
  SOURCES geoid.cc photo_metadata.cc simulator.cc
  PUBLIC_LIBS aeroscan_scenes
  PRIVATE_LIBS exiv2lib PROJ::proj nlohmann_json::nlohmann_json
               opencv_core opencv_imgproc opencv_imgcodecs)
