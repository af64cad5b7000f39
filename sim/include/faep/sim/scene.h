// Scenes: ground-truth occupancy (procedural or loaded from files), exploration box, start pose,
// and the observable set used by coverage_ratio.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "faep/common/types.h"

namespace faep::sim {

// Occupied voxels of the true world on a regular grid. Index (0,0,0) has its min corner at
// bounds().min_m; bounds are snapped so that voxel faces lie on multiples of the resolution
// measured from the exploration box minimum (the same lattice the occupancy map uses).
class GroundTruth {
 public:
  GroundTruth() = default;
  GroundTruth(const Box3& bounds, double resolution_m);

  const Box3& bounds() const { return bounds_; }
  double resolution() const { return resolution_m_; }
  const Vec3i& sizeVoxels() const { return size_; }
  Vec3i worldToIndex(const Vec3& p_W) const;
  Vec3 indexToWorld(const Vec3i& idx) const;  // voxel centre
  bool isInside(const Vec3i& idx) const;

  bool occupied(const Vec3i& idx) const;  // false outside the bounds
  bool occupied(const Vec3& p_W) const { return occupied(worldToIndex(p_W)); }
  void setOccupied(const Vec3i& idx, bool occ = true);
  void setOccupied(const Vec3& p_W) { setOccupied(worldToIndex(p_W), true); }
  // Marks all voxels whose centres lie in the box.
  void fillBox(const Box3& box_W);
  // Marks the voxels a triangle passes through (surface voxelisation).
  void fillTriangle(const Vec3& a_W, const Vec3& b_W, const Vec3& c_W);
  // Whether any occupied voxel centre is closer than radius_m to p_W (collision test).
  bool collides(const Vec3& p_W, double radius_m) const;
  size_t occupiedCount() const;

  // First occupied voxel along a ray: distance (m) from origin to the voxel's entry face, or
  // a negative value when nothing is hit within max_range_m.
  double raycast(const Vec3& origin_W, const Vec3& dir_W, double max_range_m) const;

 private:
  Box3 bounds_;
  double resolution_m_ = 0.1;
  Vec3i size_ = Vec3i::Zero();
  std::vector<uint8_t> occ_;
};

struct Scene {
  std::string name;
  std::string source;  // built-in:<name>:<seed> or the manifest/file path
  GroundTruth truth;
  Box3 exploration_box;
  Vec3 start_position_W = Vec3::Zero();
  double start_yaw_rad = 0.0;
};

struct SceneOptions {
  double resolution_m = 0.1;
  // Ground truth covers the exploration box grown by this margin (m).
  double margin_m = 1.5;
  uint64_t seed = 1;
};

// Built-in procedural scenes: "office", "outdoor", "maze".
std::vector<std::string> builtinSceneNames();
// Loads a built-in scene by name or a scene manifest (.json, the format of shared/scenes/*.json)
// or a bare scene file (.pcd ascii/binary, .ply, .stl ascii/binary, .obj, .bt) with a default box
// around its content. On failure returns false and says which file/field/value was wrong.
bool loadScene(const std::string& name_or_path, const SceneOptions& options, Scene* scene, std::string* why);

// The voxels that exploration can be expected to observe: free voxels inside the exploration box
// reachable (6-connected) from the start position through free space, plus occupied voxels
// 6-adjacent to them. Returned as ground-truth voxel centres.
std::vector<Vec3> observableVoxels(const Scene& scene);

}  // namespace faep::sim
