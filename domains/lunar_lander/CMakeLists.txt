# The Lunar Lander domain: Gymnasium's LunarLander on Box2D 2.4.1 and a
# trajectory-optimisation planner. Every *.cc here (not *_test.cc / *_bench.cc)
# is part of cred_lunar_lander.
cred_add_library(cred_lunar_lander ${CMAKE_CURRENT_SOURCE_DIR}
  DEPS cred_common box2d::box2d)
