# tools

# cred-draw: SVG of a navigation map with up to two planned trajectories.
add_executable(cred-draw cred_draw.cc)
target_link_libraries(cred-draw PRIVATE cred_navigation CLI11::CLI11)

# cred: the front end (`cred run`).
add_executable(cred cred.cc)
target_link_libraries(cred PRIVATE cred_services cred_domains CLI11::CLI11)
