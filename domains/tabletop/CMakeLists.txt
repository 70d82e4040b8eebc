# The tabletop domain: a robot arm carrying a cup over a cluttered table in
# MuJoCo 2.2, CHOMP with the reward, and the layout VAE. Every *.cc here (not
# *_test.cc / *_bench.cc) is part of cred_tabletop.
cred_add_library(cred_tabletop ${CMAKE_CURRENT_SOURCE_DIR}
  DEPS cred_common mujoco::mujoco OpenGL::EGL PNG::PNG
  TEST_DEPS GTest::gmock EXPAT::EXPAT)
# Where the committed data files (the trained layout VAE) are read from.
target_compile_definitions(cred_tabletop PRIVATE
  CRED_TABLETOP_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
