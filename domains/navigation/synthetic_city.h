#pragma once
// A seeded grid city for scale tests and benchmarks: the same StreetGraph the
// OSM importer makes, with lat/lon coordinates so haversine lengths apply.

#include <cstdint>

#include "domains/navigation/street_graph.h"

namespace cred {

struct SyntheticCityOptions {
  int blocks = 10;                        // N: N×N blocks, (N+1)² intersections
  double block_length_m = 100.0;          // nominal block side
  double jitter = 0.2;                    // intersections move up to ±jitter·block_length in x and y,
                                          // so street lengths differ and routes rarely tie
  double missing_street_fraction = 0.1;   // block sides left out (dead ends, detours);
                                          // the largest strongly connected part is kept
  double tagged_fraction = 0.4;           // block sides with a surface= tag, drawn uniformly from
                                          // asphalt, paved, concrete, grass, paving_stones;
                                          // the others get the seeded base terrain
  uint64_t seed = 1;
  LatLon origin{37.80, -122.30};          // south-west corner
};

// Node ids are 1 + row·(N+1) + column; every block side is its own way (id =
// its number + 1), highway=residential, two-way. Throws InvalidArgument on
// blocks < 1 or > 2000, non-positive or non-finite lengths, jitter outside
// [0, 0.45], fractions outside [0, 1] or an origin that is not a lat/lon.
StreetGraph MakeSyntheticCity(const SyntheticCityOptions& options);

}  // namespace cred
