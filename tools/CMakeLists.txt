# tools

# cred-draw: SVG of a navigation map with up to two planned trajectories.
add_executable(cred-draw cred_draw.cc)
target_link_libraries(cred-draw PRIVATE cred_navigation CLI11::CLI11)
