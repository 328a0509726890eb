aeroscan_add_module(planner
  SOURCES flight_patterns.cc
  PUBLIC_LIBS aeroscan_scenes)
