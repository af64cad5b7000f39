// The OctoMap (.bt) export through liboctomap's OcTree. OccupancyMap::writeBt writes the same bytes
// straight from the grid and uses this only where voxels do not map one to one onto consecutive
// OctoMap keys; tests compare the two.
#pragma once

#include <iosfwd>
#include <string>

#include "faep/map/occupancy_map.h"

namespace faep::map {

bool writeBtViaOctree(const OccupancyMap& map, std::ostream& out, std::string* why);

}  // namespace faep::map
