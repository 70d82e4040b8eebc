# The LCM services: thin adapters over the common/ classes, the transport they
# talk through, and the recorder. Every services/*.cc (not *_test.cc /
# *_bench.cc) is part of cred_services; add a service's executable below.
cred_add_library(cred_services ${CMAKE_CURRENT_SOURCE_DIR}
  DEPS cred_common cred_lcmtypes PkgConfig::LCM spdlog::spdlog nlohmann_json::nlohmann_json
       Threads::Threads
  TEST_DEPS GTest::gmock)
