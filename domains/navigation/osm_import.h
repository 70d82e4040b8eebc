#pragma once
// Import of an OpenStreetMap extract as the street network a sidewalk delivery
// robot may use. Reads .osm, .osm.bz2, .osm.gz and .osm.pbf (libosmium).

#include <string>
#include <vector>

#include "domains/navigation/street_graph.h"

namespace cred {

// The map shipped by Debian's python-osmnx-doc: the navigation default.
inline constexpr const char* kDefaultMapPath =
    "/usr/share/doc/python-osmnx-doc/examples/tests/input_data/West-Oakland.osm.bz2";

struct StreetImportOptions {
  // highway= classes the robot may use. Default: every street with room for a
  // pedestrian or a sidewalk — primary, secondary, tertiary (and their _link
  // roads), unclassified, residential, living_street, service, road,
  // pedestrian, footway, path, cycleway, track. Left out: motorway and trunk
  // (and links: no sidewalks, robots banned), steps (wheels), bridleway,
  // corridor, platform, construction, proposed, abandoned, raceway, bus_guideway.
  std::vector<std::string> highways = DefaultRobotHighways();

  static std::vector<std::string> DefaultRobotHighways();
};

// Reads `path` and builds the street graph:
// * keeps ways whose highway= is in options.highways, except areas (area=yes),
//   ways the robot may not enter (foot=no|private, or access=no|private
//   without foot=yes|designated|permissive);
// * cuts ways at intersections (nodes shared by two ways or used twice by one)
//   and at nodes missing from the extract, keeping each piece's geometry and
//   haversine length;
// * one-way streets: the robot rides the sidewalk, so a oneway= for cars does
//   not bind it; oneway:foot=yes|-1 does, and so does oneway=yes|-1 on
//   footway, pedestrian and path ways (they are pedestrian ways);
// * keeps the largest strongly connected part.
// Throws InvalidArgument (message names the path) when the file is missing,
// unreadable, not OSM, or has no usable streets.
StreetGraph LoadStreetGraph(const std::string& path, const StreetImportOptions& options = {});

}  // namespace cred
