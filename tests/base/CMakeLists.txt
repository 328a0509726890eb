aeroscan_add_test(base option_check SOURCES test_option_check.cc LIBS aeroscan_base)
aeroscan_add_test(base atomic_file SOURCES test_atomic_file.cc LIBS aeroscan_base)
aeroscan_add_test(base number_parsing SOURCES test_number_parsing.cc LIBS aeroscan_base)
aeroscan_add_test(base fingerprint SOURCES test_fingerprint.cc LIBS aeroscan_base)
