# libFuzzer harnesses (docs/testing.md, "Fuzzing"), built only in a fuzz build
# directory (-DCRED_BUILD_FUZZERS=ON, clang). `cmake --build <dir> --target
# cred_fuzzers` builds every harness and the seed tool, and writes the seed
# corpora to <dir>/tests/fuzz/corpus/<harness>/; tests/fuzz/run_fuzzers.sh runs them.

add_custom_target(cred_fuzzers)

# cred_add_fuzzer(NAME DEPS...): NAME_fuzzer.cc, an LLVMFuzzerTestOneInput, as
# the executable NAME_fuzzer linked with libFuzzer's main and DEPS.
function(cred_add_fuzzer name)
  add_executable(${name}_fuzzer ${name}_fuzzer.cc)
  target_link_libraries(${name}_fuzzer PRIVATE ${ARGN})
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
  add_dependencies(cred_fuzzers ${name}_fuzzer)
endfunction()

# One per LCM message type: decode, then what a service does on receipt.
foreach(message ack belief heartbeat history plan_request plan_result preference query round
                session_end session_start)
  cred_add_fuzzer(${message} cred_wire)
endforeach()
cred_add_fuzzer(encoding cred_wire)
cred_add_fuzzer(authenticator cred_wire)
cred_add_fuzzer(osm_import cred_navigation)
cred_add_fuzzer(domain_config cred_domains)
cred_add_fuzzer(web_request cred_preference_collector)

# The seed corpora, made with the project's own encoders and default configs
# (no binary files in the repository).
add_executable(cred_fuzz_seeds fuzz_seeds.cc)
target_link_libraries(cred_fuzz_seeds PRIVATE cred_wire cred_osmium)
set(cred_fuzz_corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus)
add_custom_command(
  OUTPUT ${cred_fuzz_corpus}/stamp
  COMMAND cred_fuzz_seeds ${cred_fuzz_corpus}
  COMMAND ${CMAKE_COMMAND} -E touch ${cred_fuzz_corpus}/stamp
  DEPENDS cred_fuzz_seeds
  COMMENT "cred_fuzz_seeds: seed corpora in ${cred_fuzz_corpus}"
  VERBATIM)
add_custom_target(cred_fuzz_corpus DEPENDS ${cred_fuzz_corpus}/stamp)
add_dependencies(cred_fuzzers cred_fuzz_corpus)

# What includes libosmium's headers (osmium_ignorelist.txt says why).
foreach(target cred_navigation osm_import_fuzzer cred_fuzz_seeds)
  target_compile_options(${target} PRIVATE
    -fsanitize-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/osmium_ignorelist.txt)
endforeach()
