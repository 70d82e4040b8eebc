# The LCM services: thin adapters over the common/ classes, the transport they
# talk through, and the recorder. Every services/*.cc (not *_test.cc /
# *_bench.cc) is part of cred_services; add a service's executable below.
cred_add_library(cred_services ${CMAKE_CURRENT_SOURCE_DIR}
  DEPS cred_common cred_lcmtypes PkgConfig::LCM spdlog::spdlog nlohmann_json::nlohmann_json
       Threads::Threads
  TEST_DEPS GTest::gmock)
target_link_libraries(cred_services PUBLIC cred_domains CLI11::CLI11)

# One executable per service process (the designer is `cred run --transport udpm`).
set(cred_service_executables
  belief_sampler:cred-belief-sampler
  planner_worker:cred-planner-worker
  preference_collector:cred-preference-collector
  recorder:cred-recorder)
foreach(entry ${cred_service_executables})
  string(REPLACE ":" ";" pair ${entry})
  list(GET pair 0 source)
  list(GET pair 1 executable)
  add_executable(${executable} ${source}_main.cc)
  target_link_libraries(${executable} PRIVATE cred_services)
endforeach()
