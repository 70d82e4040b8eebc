#pragma once
// Map files for the navigation tests: the Debian-shipped default map, the
// larger extracts in ../shared/data/osm/ (tests skip when they are absent),
// and small OSM XML files written on the fly.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace cred::testing {

inline std::string SharedMap(const std::string& name) {
  return std::string(CRED_SOURCE_DIR) + "/../shared/data/osm/" + name;
}

// Skips the current test when a shared map is missing.
#define CRED_REQUIRE_MAP(path)                                       \
  do {                                                               \
    if (!std::filesystem::exists(path)) {                            \
      GTEST_SKIP() << "map " << (path) << " is absent";              \
    }                                                                \
  } while (false)

// A per-process temporary directory, removed when the test binary exits.
inline const std::filesystem::path& TempDir() {
  struct Dir {
    std::filesystem::path path = std::filesystem::temp_directory_path() /
                                 ("cred_navigation_test_" + std::to_string(::getpid()));
    Dir() { std::filesystem::create_directories(path); }
    ~Dir() {
      std::error_code ignored;
      std::filesystem::remove_all(path, ignored);
    }
  };
  static const Dir dir;
  return dir.path;
}

// A fresh file in TempDir() with `contents`.
inline std::string WriteTempFile(const std::string& name, const std::string& contents) {
  const std::string path = (TempDir() / name).string();
  std::ofstream(path, std::ios::binary) << contents;
  return path;
}

}  // namespace cred::testing
