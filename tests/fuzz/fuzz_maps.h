#pragma once
// A small street map written by hand, for the OSM and domain seeds: a 5×5
// grid of residential streets, 100 m blocks, one of them tagged with a surface.

#include <string>

namespace cred::fuzz {

// The name domain_config_fuzzer resolves to its own copy of TinyCityOsm().
inline constexpr char kTinyMapName[] = "tiny.osm";

inline std::string TinyCityOsm() {
  constexpr int kSide = 5;
  std::string xml = "<?xml version='1.0' encoding='UTF-8'?>\n<osm version='0.6'>\n";
  const auto id = [](int row, int col) { return std::to_string(1 + row * kSide + col); };
  for (int row = 0; row < kSide; ++row) {
    for (int col = 0; col < kSide; ++col) {
      xml += " <node id='" + id(row, col) + "' lat='" + std::to_string(37.80 + 0.0009 * row) +
             "' lon='" + std::to_string(-122.28 + 0.0011 * col) + "'/>\n";
    }
  }
  int way = 100;
  for (int line = 0; line < kSide; ++line) {
    for (const bool is_row : {true, false}) {
      xml += " <way id='" + std::to_string(way++) + "'>\n";
      for (int k = 0; k < kSide; ++k) {
        xml += "  <nd ref='" + (is_row ? id(line, k) : id(k, line)) + "'/>\n";
      }
      xml += "  <tag k='highway' v='residential'/>\n";
      if (line == 2 && is_row) xml += "  <tag k='surface' v='paving_stones'/>\n";
      xml += " </way>\n";
    }
  }
  return xml + "</osm>\n";
}

}  // namespace cred::fuzz
