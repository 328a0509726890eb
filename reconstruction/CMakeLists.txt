# Reconstruction (issue: reconstruction): the COLMAP driver and sparse model
# reader, evaluation against ground truth. Links aeroscan_scenes (and
# aeroscan_stereo once the dense stage uses it) only.
find_package(CGAL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
aeroscan_add_module(reconstruction
  SOURCES colmap_driver.cc dense_maps.cc distance_queries.cc evaluation.cc fusion.cc mesh_simplification.cc meshing.cc
          meshing_afsr.cc meshing_poisson.cc rectification.cc sparse_model.cc view_selection.cc
  PUBLIC_LIBS aeroscan_scenes
  PRIVATE_LIBS CGAL::CGAL PkgConfig::SQLITE3 opencv_core opencv_imgproc opencv_imgcodecs)
