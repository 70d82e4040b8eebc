# One library per domain (each implements common/domain.h), and
# cred_domains (registry.h) to build any of them from a JSON config.
add_subdirectory(navigation)
add_subdirectory(lunar_lander)
add_subdirectory(tabletop)
add_library(cred_domains registry.cc)
target_include_directories(cred_domains PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cred_domains PUBLIC cred_navigation cred_lunar_lander cred_tabletop nlohmann_json::nlohmann_json)
