# The LCM services: one folder per process (its class, main.cc and tests) and
# wire/, what they all share (transport, channels, message conversions and
# checks, the service runner and the common flags). Every *.cc of a folder
# (not *_test.cc / *_bench.cc / main.cc) is part of that folder's library.

cred_add_library(cred_wire ${CMAKE_CURRENT_SOURCE_DIR}/wire
  DEPS cred_common cred_domains cred_lcmtypes PkgConfig::LCM PkgConfig::SODIUM spdlog::spdlog
       nlohmann_json::nlohmann_json CLI11::CLI11 Threads::Threads
  TEST_DEPS GTest::gmock)

cred_add_library(cred_belief_sampler ${CMAKE_CURRENT_SOURCE_DIR}/belief_sampler DEPS cred_wire)
cred_add_library(cred_designer ${CMAKE_CURRENT_SOURCE_DIR}/designer DEPS cred_wire)
cred_add_library(cred_planner_worker ${CMAKE_CURRENT_SOURCE_DIR}/planner_worker DEPS cred_wire)
cred_add_library(cred_preference_collector ${CMAKE_CURRENT_SOURCE_DIR}/preference_collector
  DEPS cred_wire PkgConfig::HTTPLIB TEST_DEPS GTest::gmock)
cred_add_library(cred_recorder ${CMAKE_CURRENT_SOURCE_DIR}/recorder
  DEPS cred_wire TEST_DEPS GTest::gmock)

# The study runner (`cred study`): participants through a study plan, each
# condition's session by the whole pipeline in one process.
cred_add_library(cred_study ${CMAKE_CURRENT_SOURCE_DIR}/study
  DEPS cred_belief_sampler cred_designer cred_planner_worker cred_preference_collector
       cred_recorder)

# Every service, for the tools and tests that run a whole session in one process.
add_library(cred_services INTERFACE)
target_link_libraries(cred_services INTERFACE cred_belief_sampler cred_designer
  cred_planner_worker cred_preference_collector cred_recorder)

# One executable per service process (the designer is `cred run --transport udpm`).
foreach(service belief_sampler planner_worker preference_collector recorder)
  string(REPLACE "_" "-" executable "cred-${service}")
  add_executable(${executable} ${service}/main.cc)
  target_link_libraries(${executable} PRIVATE cred_${service})
endforeach()
