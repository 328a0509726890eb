aeroscan_add_test(reconstruction evaluation SOURCES test_evaluation.cc LIBS aeroscan_reconstruction)
add_dependencies(test_reconstruction_evaluation aeroscan)
aeroscan_add_test(reconstruction colmap_driver SOURCES test_colmap_driver.cc
  LIBS aeroscan_reconstruction TIMEOUT 1500 LABELS integration)
add_dependencies(test_reconstruction_colmap_driver aeroscan)
aeroscan_add_test(reconstruction view_selection SOURCES test_view_selection.cc LIBS aeroscan_reconstruction)
aeroscan_add_test(reconstruction meshing SOURCES test_meshing.cc LIBS aeroscan_reconstruction)
aeroscan_add_test(reconstruction mesh_error SOURCES test_mesh_error.cc LIBS aeroscan_reconstruction)
aeroscan_add_test(reconstruction fusion SOURCES test_fusion.cc LIBS aeroscan_reconstruction)
aeroscan_add_test(reconstruction dense_pipeline_cli SOURCES test_dense_pipeline_cli.cc
  LIBS aeroscan_scenes nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)
add_dependencies(test_reconstruction_dense_pipeline_cli aeroscan)
aeroscan_add_test(reconstruction rectification SOURCES test_rectification.cc LIBS aeroscan_reconstruction)
aeroscan_add_test(reconstruction calibrated_cameras SOURCES test_calibrated_cameras.cc LIBS aeroscan_reconstruction)
aeroscan_add_test(reconstruction mvs SOURCES test_mvs.cc LIBS aeroscan_reconstruction OpenMP::OpenMP_CXX opencv_core opencv_imgproc opencv_imgcodecs)
aeroscan_add_test(reconstruction reconstruct_cli SOURCES test_reconstruct_cli.cc
  LIBS aeroscan_scenes aeroscan_drone_io aeroscan_reconstruction nlohmann_json::nlohmann_json fmt::fmt opencv_core opencv_imgcodecs
  TIMEOUT 1500 LABELS integration)
add_dependencies(test_reconstruction_reconstruct_cli aeroscan)
aeroscan_add_test(reconstruction position_prior_ba SOURCES test_position_prior_ba.cc LIBS aeroscan_reconstruction)
aeroscan_add_test(reconstruction free_space_mapping SOURCES test_free_space_mapping.cc LIBS aeroscan_reconstruction)
find_package(GDAL REQUIRED)
aeroscan_add_test(reconstruction georeferenced_outputs SOURCES test_georeferenced_outputs.cc
                  LIBS aeroscan_reconstruction GDAL::GDAL nlohmann_json::nlohmann_json)
aeroscan_add_test(reconstruction texturing SOURCES test_texturing.cc LIBS aeroscan_reconstruction
                  opencv_core opencv_imgproc opencv_imgcodecs)
aeroscan_add_test(reconstruction blender_client SOURCES test_blender_client.cc
                  LIBS nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs TIMEOUT 900
                  LABELS client integration)
target_compile_definitions(test_reconstruction_blender_client
                           PRIVATE AEROSCAN_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
add_dependencies(test_reconstruction_blender_client aeroscan)
aeroscan_add_test(reconstruction texture_cli SOURCES test_texture_cli.cc TIMEOUT 900 LABELS integration)
add_dependencies(test_reconstruction_texture_cli aeroscan)
aeroscan_add_test(reconstruction resume_cli SOURCES test_resume_cli.cc
  LIBS aeroscan_scenes nlohmann_json::nlohmann_json TIMEOUT 1500 LABELS integration)
add_dependencies(test_reconstruction_resume_cli aeroscan)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TEST_SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
aeroscan_add_test(reconstruction descriptor_matching SOURCES test_descriptor_matching.cc
  LIBS aeroscan_reconstruction PkgConfig::TEST_SQLITE3)
