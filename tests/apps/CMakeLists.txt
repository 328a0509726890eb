# These run the aeroscan binary (AEROSCAN_BIN) as a user would.
aeroscan_add_test(apps cli SOURCES test_cli.cc LIBS aeroscan_scenes aeroscan_drone_io)
add_dependencies(test_apps_cli aeroscan)

# The demo report from synthetic results (label: report), and the same report
# opened in headless Chromium (labels: report, browser; skips without chromium).
aeroscan_add_test(apps demo_report SOURCES test_demo_report.cc
                  LIBS aeroscan_demo_report aeroscan_scenes nlohmann_json::nlohmann_json
                       opencv_core opencv_imgcodecs
                  LABELS report)
aeroscan_add_test(apps report_browser SOURCES test_report_browser.cc
                  LIBS aeroscan_demo_report aeroscan_reconstruction aeroscan_scenes opencv_core
                       opencv_imgcodecs
                  LABELS report browser TIMEOUT 400)
add_dependencies(test_apps_report_browser aeroscan)

# The whole loop at --quick size (COLMAP, planner, MVS): several minutes.
aeroscan_add_test(apps demo SOURCES test_demo.cc LIBS aeroscan_scenes nlohmann_json::nlohmann_json TIMEOUT 1200 LABELS demo)
add_dependencies(test_apps_demo aeroscan)

# The planner's report folder: coverage mesh, pictures of the tour, summary.
aeroscan_add_test(apps plan_report SOURCES test_plan_report.cc
                  LIBS aeroscan_plan_report aeroscan_planner aeroscan_scenes opencv_core opencv_imgcodecs
                       opencv_imgproc)
