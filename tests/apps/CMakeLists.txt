# These run the aeroscan binary (AEROSCAN_BIN) as a user would.
aeroscan_add_test(apps cli SOURCES test_cli.cc LIBS aeroscan_scenes aeroscan_drone_io)
add_dependencies(test_apps_cli aeroscan)
