# tools

# cred-draw: SVG of a navigation map with up to two planned trajectories, or of
# a recorded round of any domain.
add_executable(cred-draw cred_draw.cc)
target_link_libraries(cred-draw PRIVATE cred_navigation cred_domains cred_common CLI11::CLI11)

# cred: the front end (`cred run`).
add_executable(cred cred.cc)
target_link_libraries(cred PRIVATE cred_services cred_study cred_domains CLI11::CLI11)

# cred-experiment: every method x simulated user x seed, in parallel, into a
# SQLite results file and a CSV (common/session_runner.h).
add_executable(cred-experiment cred_experiment.cc)
target_link_libraries(cred-experiment PRIVATE cred_services cred_domains CLI11::CLI11 Threads::Threads)

# cred-report: figures (gnuplot, PNG + SVG) and a table from cred-experiment's CSV.
add_executable(cred-report cred_report.cc)
target_link_libraries(cred-report PRIVATE cred_common CLI11::CLI11)

# cred-train-vae: trains the tabletop layout VAE and writes its weights file
# (domains/tabletop/data/layout_vae.bin is made by it).
add_executable(cred-train-vae cred_train_vae.cc)
target_link_libraries(cred-train-vae PRIVATE cred_tabletop CLI11::CLI11)

# cred-replay: republishes a recorded session's LCM messages (services/recorder/session_replay.h).
add_executable(cred-replay cred_replay.cc)
target_link_libraries(cred-replay PRIVATE cred_services)

# cred-draw-tabletop: SVG and MuJoCo picture of a tabletop environment with two trajectories.
add_executable(cred-draw-tabletop cred_draw_tabletop.cc)
target_link_libraries(cred-draw-tabletop PRIVATE cred_tabletop CLI11::CLI11)

# cred-log: LCM event logs in and out of session databases (services/recorder/lcm_log.h).
add_executable(cred-log cred_log.cc)
target_link_libraries(cred-log PRIVATE cred_recorder CLI11::CLI11)

# cred-report --study on a study database made with the real stores.
if(CRED_BUILD_TESTS)
  add_executable(cred_report_study_test cred_report_study_test.cc)
  target_link_libraries(cred_report_study_test PRIVATE cred_common GTest::gtest GTest::gtest_main)
  target_compile_definitions(cred_report_study_test PRIVATE
    CRED_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CRED_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_dependencies(cred_report_study_test cred-report)
  add_test(NAME cred_report_study_test COMMAND cred_report_study_test)
endif()
