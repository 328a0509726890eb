# Reconstruction (issue: reconstruction). So far: evaluation against ground
# truth. Links aeroscan_scenes (and aeroscan_stereo once it is used) only.
find_package(CGAL REQUIRED)
aeroscan_add_module(reconstruction
  SOURCES distance_queries.cc evaluation.cc
  PUBLIC_LIBS aeroscan_scenes
  PRIVATE_LIBS CGAL::CGAL)
