// Exact snapshots of an OccupancyMap's voxel state (log-odds; inflation counts and the explored
// counter are rebuilt on restore) as a compact binary blob, for crash-safe server sessions.
// The ESDF is not stored: after a restore, bring it up to date with updateEsdfAll() (or lazily).
#pragma once

#include <string>

#include "faep/map/occupancy_map.h"

namespace faep::map {

// Serialises the log-odds buffer (run-length encoded) with the grid geometry.
std::string serializeMapSnapshot(const OccupancyMap& map);

// Restores a blob made by serializeMapSnapshot into `map`, which must have the same grid geometry
// (resolution, map box, size) and be freshly constructed (all unknown). False with a message when
// the blob is malformed or does not match.
bool deserializeMapSnapshot(const std::string& blob, OccupancyMap* map, std::string* why);

}  // namespace faep::map
