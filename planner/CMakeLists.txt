find_package(PkgConfig REQUIRED)
pkg_check_modules(CBC REQUIRED IMPORTED_TARGET cbc osi-clp)

aeroscan_add_module(planner
  SOURCES flight_patterns.cc free_space_clearance.cc planner_options.cc coverage.cc orienteering.cc
          plan_verifier.cc planner.cc reconstructability.cc
  PUBLIC_LIBS aeroscan_scenes
  PRIVATE_LIBS PkgConfig::CBC OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json)
