// Dense log-odds occupancy grid over the exploration box plus a margin, raycast fusion of depth
// frames and point clouds (Amanatides-Woo), obstacle inflation and an exact ESDF.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "faep/common/types.h"
#include "faep/sensing/camera.h"

namespace faep::map {

struct MapConfig {
  // Voxel edge length (m).
  double resolution_m = 0.1;
  // The grid covers the exploration box grown by this margin on every side (m).
  double margin_m = 1.0;
  // Log-odds sensor model (probabilities), FUEL's values. Values are clamped to [p_min, p_max];
  // a voxel is occupied when its probability is >= p_occ; it is unknown until first observed.
  double p_hit = 0.65;
  double p_miss = 0.35;
  double p_min = 0.12;
  double p_max = 0.90;
  double p_occ = 0.80;
  // Obstacles are grown by this radius for planning queries (m).
  double inflation_m = 0.2;
  // ESDF: unknown voxels count as obstacles (FUEL's optimistic = false) unless this is true.
  bool esdf_unknown_as_free = false;
  // The ESDF saturates at this distance (m).
  double esdf_max_distance_m = 2.0;

  bool IsValid(std::string* why) const;
};

struct IntegrationConfig {
  double min_range_m = 0.5;
  double max_range_m = 4.5;
  // Use every n-th pixel in u and v.
  int pixel_skip = 2;
  // A pixel with no return (0 / NaN) or beyond max range clears free space along its ray up to
  // max range. On by default, as in FUEL: a depth camera returns nothing through open doors and
  // across large rooms, and without this those spaces would stay unknown and keep frontiers
  // alive forever. Turn it off for sensors whose dropouts happen in front of real surfaces.
  bool no_return_as_free = true;

  bool IsValid(std::string* why) const;
};

enum class Occupancy : uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

struct IntegrationResult {
  // AABB of everything this integration touched (sensor origin and ray ends), clamped to the map.
  Box3 updated_box = Box3::Empty();
  int rays_cast = 0;
  int pixels_no_return = 0;
  int pixels_out_of_range = 0;
};

class OccupancyMap {
 public:
  OccupancyMap(const MapConfig& config, const Box3& exploration_box);

  const MapConfig& config() const { return config_; }
  const Box3& explorationBox() const { return exploration_box_; }
  // Box covered by the grid (exploration box + margin, snapped to voxels).
  const Box3& mapBox() const { return map_box_; }
  const Vec3i& sizeVoxels() const { return size_; }
  double resolution() const { return config_.resolution_m; }

  // Index <-> world. Index (0,0,0) is the voxel whose min corner is mapBox().min_m.
  Vec3i worldToIndex(const Vec3& p_W) const;
  Vec3 indexToWorld(const Vec3i& idx) const;  // voxel centre
  bool isInMap(const Vec3i& idx) const;
  bool isInMap(const Vec3& p_W) const;
  bool isInBox(const Vec3& p_W) const;  // inside the exploration box
  bool isInBox(const Vec3i& idx) const;
  size_t linearIndex(const Vec3i& idx) const {
    return (static_cast<size_t>(idx.x()) * size_.y() + idx.y()) * size_.z() + idx.z();
  }

  // Fuses one depth frame taken from camera pose T_W_C.
  IntegrationResult integrateDepth(const sensing::DepthImage& depth, const sensing::PinholeCamera& camera,
                                   const Pose& T_W_C, const IntegrationConfig& config);
  // Fuses a point cloud (points in world, measured from sensor origin). Points beyond max range are
  // truncated to free rays of max range; points closer than min range are ignored.
  IntegrationResult integratePoints(const std::vector<Vec3>& points_W, const Vec3& origin_W,
                                    const IntegrationConfig& config);

  // Queries. Outside the map everything is unknown.
  Occupancy occupancy(const Vec3i& idx) const;
  Occupancy occupancy(const Vec3& p_W) const { return occupancy(worldToIndex(p_W)); }
  bool isKnown(const Vec3i& idx) const { return occupancy(idx) != Occupancy::kUnknown; }
  // Occupied after growing obstacles by inflation_m.
  bool isInflatedOccupied(const Vec3i& idx) const;
  bool isInflatedOccupied(const Vec3& p_W) const { return isInflatedOccupied(worldToIndex(p_W)); }
  // Log-odds value of a voxel (for tests and export).
  float logOdds(const Vec3i& idx) const;
  // Directly sets a voxel (tests, .bt import, snapshots).
  void setOccupancy(const Vec3i& idx, Occupancy occ);

  // ESDF: distance (m) from p_W to the nearest obstacle, saturated at esdf_max_distance_m,
  // trilinear interpolation; the gradient is the derivative of that interpolation.
  // updateEsdf recomputes the exact transform inside box (grown by esdf_max_distance_m).
  void updateEsdf(const Box3& box);
  void updateEsdfAll();
  double distance(const Vec3& p_W) const;
  double distance(const Vec3& p_W, Vec3* gradient) const;
  double voxelDistance(const Vec3i& idx) const;

  // Known voxels (free or occupied) inside the exploration box x resolution^3.
  double exploredVolumeM3() const;
  // Bytes of the per-voxel buffers divided by the voxel count.
  double bytesPerVoxel() const;

  // OctoMap export (.bt, binary: free and occupied leaves at the map resolution).
  bool writeBt(const std::string& path, std::string* why) const;

 private:
  // Implementation state (see occupancy_map.cpp). Budget: at most 8 bytes per voxel in all.
  MapConfig config_;
  Box3 exploration_box_;
  Box3 map_box_;
  Vec3i size_ = Vec3i::Zero();
};

// Reads an OctoMap .bt into a dense map (voxels at the map resolution; occupied and free).
bool readBtIntoMap(const std::string& path, OccupancyMap* map, std::string* why);

}  // namespace faep::map
