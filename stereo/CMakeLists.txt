# The SGM core (issue: stereo). It includes nothing else of aeroscan's.
# Sources arrive with that issue; aeroscan_add_module(stereo ...) goes here.
