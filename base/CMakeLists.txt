# The bottom of the house: errors, progress, atomic writes, option checks and
# number parsing, which every other module uses. It includes nothing else of
# aeroscan's.
aeroscan_add_module(base
  SOURCES atomic_file.cc fingerprint.cc number_parsing.cc option_check.cc
  PUBLIC_LIBS fmt::fmt)
