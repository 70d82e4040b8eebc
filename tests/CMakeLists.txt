# Integration tests: the real services, domains and SQLite files together.
# In-process tests use memq://; multi-process tests run udpm inside a private
# network namespace (tests/netns_run.sh) and never join a multicast group on
# the machine's own network.
# Headless Chromium over WebDriver, for the web collector's test and latency tool.
add_library(cred_test_browser STATIC browser.cc)
target_include_directories(cred_test_browser PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cred_test_browser PUBLIC nlohmann_json::nlohmann_json PRIVATE PkgConfig::HTTPLIB)

file(GLOB cred_integration_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(test_source ${cred_integration_tests})
  get_filename_component(test_name ${test_source} NAME_WE)
  add_executable(cred_${test_name} ${test_source})
  target_link_libraries(cred_${test_name} PRIVATE cred_services cred_domains GTest::gtest GTest::gtest_main)
  target_compile_definitions(cred_${test_name} PRIVATE
    CRED_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CRED_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(test_name STREQUAL "multiprocess_test")
    # udpm only inside a private network namespace; needs the service executables.
    add_dependencies(cred_${test_name} cred cred-recorder cred-belief-sampler
                     cred-preference-collector cred-planner-worker)
    add_test(NAME cred_${test_name}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh $<TARGET_FILE:cred_${test_name}>)
    set_tests_properties(cred_${test_name} PROPERTIES SKIP_RETURN_CODE 77)
  else()
    add_test(NAME cred_${test_name} COMMAND cred_${test_name})
  endif()
  if(test_name STREQUAL "experiment_test")
    add_dependencies(cred_${test_name} cred-experiment cred-report)
  endif()
  if(test_name STREQUAL "web_collector_test" OR test_name STREQUAL "study_test")
    target_link_libraries(cred_${test_name} PRIVATE cred_test_browser)
    add_dependencies(cred_${test_name} cred)
  endif()
  set_tests_properties(cred_${test_name} PROPERTIES TIMEOUT 900)
endforeach()

# Every executable's and script's --help exits 0, and a bad flag exits 2 with
# a message naming it (tests/cli_exit_test.sh).
add_test(NAME cred_cli_exit_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_exit_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(cred_cli_exit_test PROPERTIES TIMEOUT 120)

# The launcher of deploy/ end to end (needs the sqlite3 command, deploy/packages.txt).
add_test(NAME cred_launcher_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh
                 ${CMAKE_CURRENT_SOURCE_DIR}/launcher_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(cred_launcher_test PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)

# The round protocol under datagram loss, SIGKILLed services and a new user's
# mistakes, multi-process over udpm in a private network namespace, at the CI
# size (one trial of each fault; tests/fault_injection.sh --trials N for more).
add_test(NAME cred_fault_injection_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh
                 ${CMAKE_CURRENT_SOURCE_DIR}/fault_injection.sh ${PROJECT_BINARY_DIR})
set_tests_properties(cred_fault_injection_test PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77)

# LCM logs in and out, lossless replays and re-runs (docs/logs.md): lcm-logger
# and lcm-logplayer against cred-log, cred-replay and cred rerun, over udpm in
# a private network namespace, with tests/data/rerun-*.db from an earlier version.
add_test(NAME cred_lcm_log_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh
                 ${CMAKE_CURRENT_SOURCE_DIR}/lcm_log_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(cred_lcm_log_test PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)

# docs/deploy.md's multi-host recipe on two network namespaces joined by veth.
add_test(NAME cred_two_hosts_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/two_hosts_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(cred_two_hosts_test PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)

# A hostile flood against a signed multi-process session (tests/flood_test.sh),
# at the CI size: 1,000 messages per second on each channel for 10 s.
add_test(NAME cred_flood_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh
                 ${CMAKE_CURRENT_SOURCE_DIR}/flood_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(cred_flood_test PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)

# cred-forger: the stranger of the fault suite's "forged" trial (tests/forger.cc).
add_executable(cred-forger forger.cc)
target_link_libraries(cred-forger PRIVATE cred_wire CLI11::CLI11)

# cred-web-latency: the web collector's answer-to-next-query latency in
# Chromium (docs/benchmarks.md); a measurement, not a test.
add_executable(cred-web-latency web_latency.cc)
target_link_libraries(cred-web-latency PRIVATE cred_test_browser CLI11::CLI11)
target_compile_definitions(cred-web-latency PRIVATE CRED_BINARY_DIR="${PROJECT_BINARY_DIR}")
