# The navigation domain: a delivery robot on OpenStreetMap streets. Every
# *.cc here (not *_test.cc / *_bench.cc) is part of cred_navigation.
cred_add_library(cred_navigation ${CMAKE_CURRENT_SOURCE_DIR}
  DEPS cred_common cred_osmium
  TEST_DEPS GTest::gmock EXPAT::EXPAT ZLIB::ZLIB)
