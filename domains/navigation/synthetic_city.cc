#include "domains/navigation/synthetic_city.h"

#include <cmath>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "common/check.h"
#include "common/splitmix.h"

namespace cred {

StreetGraph MakeSyntheticCity(const SyntheticCityOptions& options) {
  const int n = options.blocks;
  CRED_CHECK_ARG(n >= 1 && n <= 2000, "blocks = " << n << " is outside [1, 2000]");
  CRED_CHECK_ARG(std::isfinite(options.block_length_m) && options.block_length_m > 0.0,
                 "block_length_m = " << options.block_length_m << " must be positive");
  CRED_CHECK_ARG(options.jitter >= 0.0 && options.jitter <= 0.45,
                 "jitter = " << options.jitter << " is outside [0, 0.45]");
  CRED_CHECK_ARG(options.missing_street_fraction >= 0.0 && options.missing_street_fraction <= 1.0,
                 "missing_street_fraction = " << options.missing_street_fraction << " is outside [0, 1]");
  CRED_CHECK_ARG(options.tagged_fraction >= 0.0 && options.tagged_fraction <= 1.0,
                 "tagged_fraction = " << options.tagged_fraction << " is outside [0, 1]");
  CRED_CHECK_ARG(std::isfinite(options.origin.lat) && std::isfinite(options.origin.lon) &&
                     std::abs(options.origin.lat) <= 80.0 && std::abs(options.origin.lon) <= 180.0,
                 "origin (" << options.origin.lat << ", " << options.origin.lon
                            << ") is not a latitude in [-80, 80] and a longitude in [-180, 180]");

  SplitMix64 rng(options.seed);
  // Metres to degrees near the origin (equirectangular; fine at city scale).
  const double meters_per_degree = 6371008.8 * 3.14159265358979323846 / 180.0;
  const double lat_scale = 1.0 / meters_per_degree;
  const double lon_scale = lat_scale / std::cos(options.origin.lat * 3.14159265358979323846 / 180.0);
  const int side = n + 1;
  std::vector<StreetNode> nodes;
  nodes.reserve(static_cast<size_t>(side) * side);
  for (int r = 0; r < side; ++r) {
    for (int c = 0; c < side; ++c) {
      const double x = (c + options.jitter * (2.0 * rng.Uniform() - 1.0)) * options.block_length_m;
      const double y = (r + options.jitter * (2.0 * rng.Uniform() - 1.0)) * options.block_length_m;
      nodes.push_back({1 + static_cast<int64_t>(r) * side + c,
                       {options.origin.lat + y * lat_scale, options.origin.lon + x * lon_scale}});
    }
  }
  static const char* const kSurfaces[] = {"asphalt", "paved", "concrete", "grass", "paving_stones"};
  std::vector<StreetSegment> segments;
  auto add = [&](int a, int b) {
    const bool missing = rng.Uniform() < options.missing_street_fraction;
    const bool tagged = rng.Uniform() < options.tagged_fraction;
    const int surface = rng.Below(5);
    if (missing) return;
    StreetSegment s;
    s.from = a;
    s.to = b;
    s.geometry = {nodes[a].position, nodes[b].position};
    s.length_m = HaversineMeters(nodes[a].position, nodes[b].position);
    s.way_id = static_cast<int64_t>(segments.size()) + 1;
    s.highway = "residential";
    if (tagged) s.surface = kSurfaces[surface];
    segments.push_back(std::move(s));
  };
  for (int r = 0; r < side; ++r) {
    for (int c = 0; c < side; ++c) {
      const int v = r * side + c;
      if (c + 1 < side) add(v, v + 1);
      if (r + 1 < side) add(v, v + side);
    }
  }
  std::ostringstream source;
  source << "synthetic city " << n << "x" << n << " blocks (seed " << options.seed << ")";
  return MakeStreetGraph(std::move(nodes), std::move(segments), source.str(), "");
}

}  // namespace cred
