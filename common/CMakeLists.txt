# The algorithm core: no LCM inside. Every common/*.cc (not *_test.cc) is part
# of cred_common; every common/*_test.cc is a test binary.
cred_add_library(cred_common ${CMAKE_CURRENT_SOURCE_DIR}
  DEPS Eigen3::Eigen Ceres::ceres SQLite::SQLite3 nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads
  TEST_DEPS GTest::gmock)
