aeroscan_add_module(scenes
  SOURCES
    albedo.cc camera.cc colmap_model.cc flight_plan.cc free_space.cc
    embree_scene.cc geoid.cc georeference.cc las_io.cc mesh.cc mesh_distance.cc mesh_io.cc pose.cc projected_crs.cc ray_caster.cc renderer.cc surface_samples.cc
    synthetic_scene.cc
  PUBLIC_LIBS aeroscan_base Eigen3::Eigen OpenMP::OpenMP_CXX
  PRIVATE_LIBS embree assimp::assimp nlohmann_json::nlohmann_json PROJ::proj fmt::fmt ${GeographicLib_LIBRARIES} ${OCTOMAP_LIBRARIES})
target_include_directories(aeroscan_scenes PRIVATE ${GeographicLib_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})
