// A session's JSON configuration (common/session_config.h) and the domain it
// names (domains/registry.h), as `cred run` and the experiment tool read
// them: parse, SessionConfig::FromJson, MakeDomain of its "domain". Throwing
// is how a bad config is refused; a crash, a sanitizer report or running out
// of memory (-rss_limit_mb) is a bug.
//
// Files a config names are trusted (the operator's), so only the default map
// and layout VAE, and "tiny.osm" (this process's copy of fuzz_maps.h's map),
// are loaded: a path like /dev/zero would hang the fuzzer, not find a bug.
// The map files' contents are osm_import_fuzzer's.

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "common/session_config.h"
#include "domains/navigation/osm_import.h"
#include "domains/registry.h"
#include "domains/tabletop/layout_vae.h"
#include "tests/fuzz/fuzz_maps.h"

namespace {

const std::string& TinyMapPath() {
  static const struct File {
    std::string path = (std::filesystem::temp_directory_path() /
                        ("cred_domain_config_fuzzer_" + std::to_string(::getpid()) + ".osm"))
                           .string();
    File() { std::ofstream(path) << cred::fuzz::TinyCityOsm(); }
    ~File() { std::remove(path.c_str()); }
  } file;
  return file.path;
}

// Resolves "tiny.osm"; false when the config names a file we do not load.
bool ResolveFiles(nlohmann::json* domain) {
  if (!domain->is_object()) return true;
  if (auto map = domain->find("map"); map != domain->end() && map->is_string()) {
    if (*map == cred::fuzz::kTinyMapName) {
      *map = TinyMapPath();
    } else if (*map != cred::kDefaultMapPath) {
      return false;
    }
  }
  if (auto vae = domain->find("vae"); vae != domain->end() && vae->is_string()) {
    return *vae == cred::DefaultLayoutVaePath();
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const nlohmann::json json =
      nlohmann::json::parse(data, data + size, /*cb=*/nullptr, /*allow_exceptions=*/false);
  if (json.is_discarded()) return 0;
  try {
    cred::SessionConfig::FromJson(json);
  } catch (const std::exception&) {
  }
  // The domain part on its own too, so a broken session part does not hide it.
  if (!json.is_object() || !json.contains("domain")) return 0;
  nlohmann::json domain = json["domain"];
  if (!ResolveFiles(&domain)) return 0;
  try {
    const auto made = cred::MakeDomain(domain);
    made->feature_dim();
  } catch (const std::exception&) {
  }
  return 0;
}
