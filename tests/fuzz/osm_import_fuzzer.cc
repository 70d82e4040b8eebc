// The OSM import (domains/navigation/osm_import.h) on arbitrary map files.
// Input: one byte choosing the format (even: OSM XML, odd: PBF), then the
// file's contents. LoadStreetGraph throwing (InvalidArgument, or osmium's
// errors wrapped in it) is how a bad map is refused; anything else is a bug.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "domains/navigation/osm_import.h"

namespace {

// A directory of this process in memory (/dev/shm when there is one): the
// library reads a path, and a disk file per input would be slow.
class TempDir {
 public:
  TempDir() {
    const std::filesystem::path shm = "/dev/shm";
    path_ = (std::filesystem::is_directory(shm) ? shm : std::filesystem::temp_directory_path()) /
            ("cred_osm_import_fuzzer_" + std::to_string(::getpid()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  std::string File(const char* name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const TempDir dir;
  static const std::string xml = dir.File("map.osm");
  static const std::string pbf = dir.File("map.osm.pbf");
  if (size < 1) return 0;
  const std::string& path = data[0] % 2 == 0 ? xml : pbf;
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  try {
    const cred::StreetGraph graph = cred::LoadStreetGraph(path);
    if (graph.segments.empty()) __builtin_trap();  // documented to throw instead
  } catch (const std::exception&) {
  }
  return 0;
}
