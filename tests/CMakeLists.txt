add_subdirectory(scenes)
add_subdirectory(drone_io)
add_subdirectory(planner)
add_subdirectory(apps)
