# Integration tests: the real services, domains and SQLite files together.
# In-process tests use memq://; multi-process tests run udpm inside a private
# network namespace (tests/netns_run.sh) and never join a multicast group on
# the machine's own network.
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
  set_tests_properties(cred_${test_name} PROPERTIES TIMEOUT 900)
endforeach()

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

# docs/deploy.md's multi-host recipe on two network namespaces joined by veth.
add_test(NAME cred_two_hosts_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/two_hosts_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(cred_two_hosts_test PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)

# cred-forger: the stranger of the fault suite's "forged" trial (tests/forger.cc).
add_executable(cred-forger forger.cc)
target_link_libraries(cred-forger PRIVATE cred_wire CLI11::CLI11)
