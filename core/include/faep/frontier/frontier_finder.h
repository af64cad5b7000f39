// FUEL's frontier information structure (FIS): incremental frontier detection and clustering
// from the map's updated box, cluster splitting, per-cluster viewpoints and coverage.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "faep/common/types.h"
#include "faep/map/occupancy_map.h"
#include "faep/map/voxel_bits.h"
#include "faep/sensing/camera.h"

namespace faep::frontier {

struct FrontierConfig {
  // Clusters with at most this many cells are dropped (FUEL: strictly greater is kept).
  int cluster_min_voxels = 100;
  // A cluster with a down-sampled cell farther than this (xy) from its mean is split in two
  // along its principal axis, recursively (m).
  double cluster_size_xy_m = 2.0;
  // Frontier cells lower than this above the exploration box floor are ignored: a forward-looking
  // camera with no pitch cannot see the floor under itself (FUEL: 0.4 m) (m).
  double ignore_below_m = 0.4;
  // The search for new frontier cells covers the updated box grown by these margins (m).
  double search_margin_xy_m = 1.0;
  double search_margin_z_m = 0.5;
  // Voxel-grid leaf for the down-sampled cells used by coverage and splitting (m).
  double downsample_leaf_m = 0.3;
  // Viewpoint candidates: radii rmin..rmax in candidate_rnum steps (rnum+1 radii) around the
  // cluster mean, one every candidate_dphi_deg, at the mean's height.
  double candidate_rmin_m = 1.5;
  double candidate_rmax_m = 2.5;
  int candidate_rnum = 3;
  double candidate_dphi_deg = 15.0;
  // A candidate needs no unknown voxel within this distance horizontally and one voxel vertically (m).
  double min_candidate_clearance_m = 0.21;
  // A viewpoint is kept when it sees strictly more down-sampled cells than this.
  int min_visib_num = 15;
  // A cluster seen through a doorway from the far side of a wall: from its ring only a few cells
  // are in sight, none of its candidates passes min_visib_num and it would never be visited, while
  // flying there and looking through the doorway is how the room behind gets mapped. Such a
  // cluster keeps the candidates that see strictly more than fallback_min_visib_num cells when the
  // unknown space it borders is at least weak_min_unknown_m3 (a room, not the inside of a cabinet).
  int fallback_min_visib_num = 5;
  double weak_min_unknown_m3 = 2.0;
  // A cluster counts as covered once this fraction of its cells stopped being frontier.
  double min_view_finish_fraction = 0.2;

  bool IsValid(std::string* why) const;
};

struct Viewpoint {
  Vec3 p_W = Vec3::Zero();
  double yaw_rad = 0.0;
  int visible_cells = 0;
};

struct Frontier {
  // Unique for the life of the finder (never reused), so caches can key on it.
  uint64_t uid = 0;
  std::vector<Vec3i> cells;      // voxel indices
  std::vector<Vec3> filtered_W;  // down-sampled cell positions
  Vec3 mean_W = Vec3::Zero();
  Box3 box_W = Box3::Empty();     // AABB of the cells (voxel centres)
  std::vector<Viewpoint> viewpoints;  // sorted by visible_cells, best first
  // The map's classChanges() when its viewpoints were last sampled.
  uint64_t sampled_at = 0;
};

struct FrontierUpdate {
  std::vector<uint64_t> removed_uids;  // removed and renewed clusters (old uids)
  std::vector<uint64_t> added_uids;    // active (with viewpoints) clusters added
  int cells_scanned = 0;
  int dormant_sampled = 0;  // viewpoint-less dormant clusters whose viewpoints were sampled again
  double detect_ms = 0.0;      // removal, search and clustering
  double viewpoints_ms = 0.0;  // viewpoint sampling and coverage of the new and renewed clusters
};

class FrontierFinder {
 public:
  FrontierFinder(const FrontierConfig& config, const sensing::FovModel& fov);

  // Incremental update after the map changed inside updated_box_W: clusters whose cells changed are
  // removed and the cells found again; a cluster one of whose viewpoints the change made occupied
  // or inflated-occupied is renewed (new uid, viewpoints sampled again), so every active cluster's
  // viewpoints stay places the vehicle may fly to.
  FrontierUpdate update(const map::OccupancyMap& map, const Box3& updated_box_W);

  // Clusters with at least one viewpoint (these drive exploration) and dormant ones: set aside by
  // deactivate() (they keep their viewpoints), or without a viewpoint (sampled again when an update
  // reaches their surroundings).
  const std::vector<Frontier>& frontiers() const { return frontiers_; }
  const std::vector<Frontier>& dormant() const { return dormant_; }
  const Frontier* find(uint64_t uid) const;
  // Moves an active cluster to the dormant list (its viewpoints were reached and it did not
  // change: it cannot be observed from them). It comes back as a new cluster once its cells change.
  bool deactivate(uint64_t uid);
  // Deactivates the clusters that the vehicle has reached without clearing them: every viewpoint
  // lies within min_dist_m of p_W and the vehicle looks within yaw_tol_rad of the best one's yaw.
  // Without this a planner would pick such a cluster again and again from where it stands.
  int deactivateReached(const Vec3& p_W, double yaw_rad, double min_dist_m, double yaw_tol_rad);
  // Records that no path to the cluster's viewpoint was found; after max_failures such plans in a
  // row the cluster is deactivated (returns true then): it is walled off by unknown or occupied
  // space as far as the map knows. Like a reached cluster it comes back once its cells change.
  bool noteUnreachable(uint64_t uid, int max_failures);
  // A path to the cluster was found: its failure count starts again.
  void noteReachable(uint64_t uid) { unreachable_.erase(uid); }

  // Whether a cell is a frontier cell: free, inside the box, above the ignored floor band, with an
  // unknown 6-neighbour inside the box.
  bool isFrontierCell(const map::OccupancyMap& map, const Vec3i& idx) const;
  // Whether the cluster has lost at least min_view_finish_fraction of its cells (FUEL's trigger).
  bool isCovered(const map::OccupancyMap& map, uint64_t uid) const;
  // FUEL's isFrontierCovered: whether any cluster, active or dormant, whose box (grown by one voxel)
  // meets updated_box_W has lost at least min_view_finish_fraction of its cells.
  bool isAnyCovered(const map::OccupancyMap& map, const Box3& updated_box_W) const;
  // Number of down-sampled cells of `cells_W` visible from (p_W, yaw): inside the FOV and with a
  // line of sight through known, non-inflated voxels.
  int countVisible(const map::OccupancyMap& map, const Vec3& p_W, double yaw_rad, const std::vector<Vec3>& cells_W) const;
  // Samples, scores and sorts viewpoints of a cluster (FUEL's cylinder sampling).
  // Candidates that see more than fallback_min_visib_num cells but not more than min_visib_num go
  // to *weak (best first) when weak is given.
  std::vector<Viewpoint> sampleViewpoints(const map::OccupancyMap& map, const Frontier& f,
                                          std::vector<Viewpoint>* weak = nullptr) const;

  // The viewpoints update() gives a cluster on this map: the sampled ones, or its weak ones when it
  // has none and borders enough unknown space (bordersUnknownVolume); empty when neither.
  std::vector<Viewpoint> chooseViewpoints(const map::OccupancyMap& map, const Frontier& f) const;

  const FrontierConfig& config() const { return config_; }

 private:
  void ensureFlags(const map::OccupancyMap& map);
  bool changed(const map::OccupancyMap& map, const Frontier& f) const;
  void clearFlags(const map::OccupancyMap& map, const Frontier& f);
  void computeInfo(const map::OccupancyMap& map, Frontier* f) const;
  void splitRecursive(const map::OccupancyMap& map, Frontier f, std::vector<Frontier>* out) const;

  FrontierConfig config_;
  sensing::FovModel fov_;
  // Per map voxel, one bit: part of a kept cluster, or grown in this pass (cleared after it when the
  // cluster was too small). Pages of 2^10 voxels in the sparse map layout, one buffer in the dense one.
  static constexpr int kSparseFlagPageBits = 10;
  map::VoxelBits flag_;
  std::vector<Frontier> frontiers_;
  std::vector<Frontier> dormant_;
  uint64_t next_uid_ = 1;
  std::map<uint64_t, int> unreachable_;  // uid -> failed plans in a row
  // Whether the unknown voxels next to the cluster's cells (above the ignored floor band, inside the
  // box, 6-connected) make up at least weak_min_unknown_m3.
  bool bordersUnknownVolume(const map::OccupancyMap& map, const Frontier& f) const;
};

}  // namespace faep::frontier
