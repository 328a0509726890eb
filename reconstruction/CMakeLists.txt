# COLMAP driver, multi-view stereo, fusion, meshing, evaluation (issue:
# reconstruction). Links aeroscan_stereo and aeroscan_scenes only.
