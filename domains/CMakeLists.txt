# domains/domain.h is the header-only interface; one library per domain.
add_subdirectory(navigation)
