// Exact snapshots of an OccupancyMap's voxel state (log-odds; inflation counts and the explored
// counter are rebuilt on restore) as a compact binary blob, for crash-safe server sessions, and
// exact copies of a region from one map into another (live server sessions map into one copy and
// plan on another). The ESDF is not stored or copied: after a restore, bring it up to date with
// updateEsdfAll() (or lazily); after a region copy, with updateEsdf over that region.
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

// Makes target's log-odds equal to source's for every voxel of box_W (grown by one voxel to
// absorb rounding at its faces, clamped to the map); inflation counts and the explored counter
// follow. Both maps must have the same configuration and exploration box. Returns the number of
// voxels that changed. When target last equalled source everywhere and box_W holds every voxel
// source changed since (the union of the IntegrationResult::updated_box of its integrations),
// the two maps are equal again afterwards.
size_t copyMapRegion(const OccupancyMap& source, const Box3& box_W, OccupancyMap* target);

}  // namespace faep::map
