// Scenes: ground-truth occupancy (procedural or loaded from files), exploration box, start pose,
// and the observable set used by coverage_ratio (observable.cpp).
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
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
  // Grid covering `bounds`, on the lattice whose origin is bounds.min_m.
  GroundTruth(const Box3& bounds, double resolution_m);
  // Grid covering at least `bounds`, grown outward so that voxel faces lie on
  // lattice_origin_W + k * resolution_m (pass the exploration box minimum).
  GroundTruth(const Box3& bounds, double resolution_m, const Vec3& lattice_origin_W);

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
  // Raw occupancy, one byte per voxel (0 free, 1 occupied), x fastest, then y, then z (a copy:
  // the grid keeps one bit per voxel).
  std::vector<uint8_t> occupancyBytes() const;
  size_t voxelCount() const { return static_cast<size_t>(size_.x()) * size_.y() * size_.z(); }
  // Bounds of the occupied voxels (their outer faces); Box3::Empty() when none is occupied.
  Box3 occupiedBounds() const;

  // First occupied voxel along a ray (Amanatides-Woo traversal): distance (m) from origin to the
  // voxel's entry face, or a negative value when nothing is hit within max_range_m. dir_W need not
  // be unit length. A ray starting inside an occupied voxel returns 0; a ray starting outside the
  // grid is clipped to it first.
  double raycast(const Vec3& origin_W, const Vec3& dir_W, double max_range_m) const;
  // The Chebyshev distance to the nearest occupied voxel lets raycast skip empty space (same
  // results, several times faster). It is built on the first raycast after a change of the grid
  // (one byte per voxel, thread-safe; a run that never raycasts never holds it); this builds it now.
  void buildSkipField() const;

 private:
  Box3 bounds_;
  double resolution_m_ = 0.1;
  Vec3i size_ = Vec3i::Zero();
  bool bit(size_t i) const { return (occ_[i >> 6] >> (i & 63)) & 1u; }
  void setBit(size_t i) { occ_[i >> 6] |= uint64_t{1} << (i & 63); }
  void clearBit(size_t i) { occ_[i >> 6] &= ~(uint64_t{1} << (i & 63)); }
  // A new grid state: the skip field is built again on the next raycast.
  void gridChanged() { skip_ = std::make_shared<SkipField>(); }

  std::vector<uint64_t> occ_;  // one bit per voxel (bit i & 63 of word i >> 6), x fastest
  // Chebyshev distance to the nearest occupied voxel (voxels, <= 255), built once per grid state;
  // copies share it until one of them changes its grid.
  struct SkipField {
    std::once_flag once;
    std::vector<uint8_t> distance;
  };
  const std::vector<uint8_t>& skipField() const;
  void computeSkipField(std::vector<uint8_t>* out) const;
  std::shared_ptr<SkipField> skip_ = std::make_shared<SkipField>();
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

// Built-in procedural scenes, deterministic by SceneOptions::seed (std::mt19937_64):
//  office:  box [-15,15]x[-8,8]x[0,2]; outer walls, a 2.6 m corridor along x (|y| < 1.3), 4-6 rooms
//           per side each with a door onto the corridor, some doorways between neighbouring rooms,
//           desks (0.75 m), cabinets (1.8 m) and pillars; start (-13, 0, 1), yaw 0.
//  outdoor: box [-10,10]x[-15,15]x[0,3]; ground only (no walls, no ceiling), rows of 0.4 m
//           columns, parked cars, 1.2 m fences with gaps, trees (trunk + canopy above 1.9 m),
//           footprints at least 1.2 m apart; start (0, -13, 1), yaw pi/2.
//  maze:    box [-4,4]x[-4,4]x[0,2]; three corridors joined by 1.4 m openings, one with a divider
//           wall; start (-2.8, -2.7, 1), yaw 0.
//  city:    box [-60,60]x[-60,60]x[0,10]; ground only, a perimeter wall; 5 x 5 blocks of 18 m between
//           5 m streets, each a solid building (one block or two with a 3 m alley, 4-12 m high), a
//           hollow one-storey building (3.5-5 m, 0.3 m walls and roof, 1-3 doors 2-2.6 m wide and
//           2.4 m high, a partition with a 2 m doorway) or a park (trees, benches); start on the
//           south-west street crossing (-57.5, -57.5, 1.5), yaw pi/4.
// Indoor scenes have a floor slab below z = 0 and a ceiling slab above the box top; walls are
// 0.2 m thick, every opening is >= 1.3 m wide and full height; nothing is within 1 m of the start.
std::vector<std::string> builtinSceneNames();
// Loads a built-in scene by name or a scene manifest (.json, the format of shared/scenes/*.json)
// or a bare scene file (.pcd ascii/binary, .ply, .stl ascii/binary, .obj, .bt) with a default box
// around its content. On failure returns false and says which file/field/value was wrong.
// Meshes are voxelised as surfaces (every voxel a triangle touches); point clouds mark the voxel
// of each point; .bt marks every voxel whose centre lies in an occupied leaf (or the voxel holding
// the centre of a leaf smaller than a voxel). The ground truth covers the exploration box grown by
// options.margin_m, content outside is dropped.
// A bare file (no manifest) gets box = content bounds with z clamped to [0, max z], start = the
// box centre, or when that is within 0.5 m of an obstacle the nearest voxel centre that is not.
bool loadScene(const std::string& name_or_path, const SceneOptions& options, Scene* scene, std::string* why);

// The voxels that exploration can be expected to observe, for a vehicle whose centre must stay
// clearance_m from every occupied voxel centre (the simulator uses sim.vehicle_radius_m +
// map.inflation_m; at most 7.9 voxels count):
// 1. reached centres: voxels inside the exploration box (centre in the box) reachable 6-connected
//    from the start position's voxel through voxels with no occupied centre closer than
//    clearance_m (the start voxel itself always counts, when it is free and in the box);
// 2. swept voxels: free voxels in the box within ceil(clearance_m / res) voxels (Chebyshev) of a
//    reached centre, the space the vehicle's body can occupy;
// 3. the swept free voxels plus the occupied voxels inside the box 6-adjacent to one of them.
// With clearance 0 this is the voxel-level flood: every free voxel connected to the start. A hole
// narrower than the vehicle does not let the set through. Empty when the start voxel is occupied
// or outside the box.
struct ObservableSet {
  Vec3i size = Vec3i::Zero();  // the ground-truth grid
  // One bit per ground-truth voxel, index x + size.x * (y + size.y * z).
  std::vector<uint64_t> bits;
  size_t count = 0;
  // Free voxels inside the box left out (behind holes too small, enclosed, too narrow) x res^3.
  double unreachable_volume_m3 = 0.0;
  bool contains(const Vec3i& idx) const;
};
ObservableSet observableSet(const Scene& scene, double clearance_m);
// The same set as ground-truth voxel centres (in index order).
std::vector<Vec3> observableVoxels(const Scene& scene, double clearance_m = 0.0);
std::vector<Vec3> observableCentres(const GroundTruth& truth, const ObservableSet& set);

}  // namespace faep::sim
