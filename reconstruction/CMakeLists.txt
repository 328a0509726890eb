# Reconstruction: COLMAP driver, sparse models, position-prior bundle
# adjustment, view selection, SGM
# multi-view stereo, fusion, meshing, georeferenced outputs (GDAL), evaluation.
# Links aeroscan_scenes and
# aeroscan_stereo only.
find_package(CGAL REQUIRED)
find_package(Ceres REQUIRED)
find_package(GDAL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
aeroscan_add_module(reconstruction
  SOURCES calibrated_cameras.cc colmap_driver.cc dense_maps.cc descriptor_matching.cc distance_queries.cc internal/resume.cc evaluation.cc free_space_mapping.cc fusion.cc georeferenced_outputs.cc ground_control.cc levelled_alignment.cc mesh_error.cc mesh_simplification.cc meshing.cc
          meshing_afsr.cc meshing_poisson.cc mvs.cc pipeline.cc position_prior_ba.cc rectification.cc sparse_model.cc texturing.cc texturing_gltf.cc
          view_selection.cc
  PUBLIC_LIBS aeroscan_scenes aeroscan_stereo opencv_core
  PRIVATE_LIBS OpenMP::OpenMP_CXX GDAL::GDAL CGAL::CGAL Ceres::ceres PkgConfig::SQLITE3 nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)
# The descriptor kernel's sums are exact integers, so fused multiply-adds
# change nothing but the speed.
# -Wno-psabi: the vector helpers are always inlined, so no call passes a
# vector across the ABI the warning is about.
set_source_files_properties(descriptor_matching.cc PROPERTIES COMPILE_OPTIONS "-ffp-contract=fast;-Wno-psabi")
