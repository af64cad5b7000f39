// Receding-horizon next-best-view baselines: NBVP (Bircher et al. 2016) and AEPlanner (Selin et
// al. 2019). Both grow an RRT in known free space from the start pose, score nodes by the unknown
// volume visible from them discounted by path cost, and fly the first edge of the best branch
// with the shared motion pipeline (FUEL's options). AEPlanner adds a gain cache and a global step
// to the best reachable cached point or frontier viewpoint when the local gain is exhausted.
//
// Termination (both): a planning iteration is exhausted when the best node gain of its tree is
// below nbvp.min_gain_m3 and, for AEPlanner, its global step found no reachable cached point or
// frontier viewpoint with at least that gain. After nbvp.exhausted_iterations exhausted
// iterations in a row plan() returns kNoFrontier ("exploration complete: ..."; the report's
// termination `no_frontier`); before that kFailed, and the session retries after its retry
// interval with a new random tree. NBVP thus ends where its tree sees nothing more, even with
// frontiers out of the tree's reach (the limitation AEPlanner's global step addresses).
#pragma once

#include <random>
#include <unordered_map>
#include <vector>

#include "faep/planner/planner.h"

namespace faep::planner {

// NBVP's view gain (Bircher et al. 2016, Sec. III-B: the unmapped volume visible from a
// configuration, by ray casting that stops at occupied voxels): lattice voxels of step_voxels
// (aligned to the map grid) inside the exploration box that are unknown, inside the FOV for the
// yaw, and on whose ray from p_W
//   - no voxel is occupied (unknown and free ones do not block, as in NBVP), and
//   - at most max_unknown_voxels voxels are unknown, the target included (our truncation: the
//     camera sees the first surface in unknown space, so unknown space deeper than this is not
//     counted; without it the voxels inside walls and furniture, under surfaces seen from one
//     side and outside the reachable space keep the gain above the termination threshold for
//     ever).
// The yaw is the best of yaw_samples headings (k 2 pi / yaw_samples); gain_m3 = count x (step
// res)^3. lattice_offset (each in [0, step_voxels)) shifts the lattice; the planners draw a new
// one per tree so that thin unknown layers are not missed for ever by the same lattice.
struct GainOptions {
  int yaw_samples = 12;
  int step_voxels = 3;
  int max_unknown_voxels = 10;
  Vec3i lattice_offset = Vec3i::Zero();
};
struct ViewGain {
  double gain_m3 = 0.0;
  double yaw_rad = 0.0;
  int visible_unknown = 0;  // lattice voxels counted for the best yaw
};
// counted_W (optional) receives the centres of the voxels counted for the best yaw.
ViewGain evaluateViewGain(const map::OccupancyMap& map, const sensing::FovModel& fov, const Vec3& p_W,
                          const GainOptions& options, std::vector<Vec3>* counted_W = nullptr);

// The termination rule of both planners (NBVP's published code stops when the best gain of a
// tree is below its zero-gain threshold; we ask for `iterations` consecutive exhausted planning
// iterations, each with a new random tree, so that one unlucky tree does not end the run).
// For AEPlanner an iteration is exhausted only when its global step found no reachable cached
// point or frontier viewpoint with gain either.
class ExhaustionCounter {
 public:
  explicit ExhaustionCounter(int iterations) : iterations_(iterations) {}
  // Records one planning iteration; true once the last `iterations` ones were all exhausted.
  bool record(bool exhausted) {
    streak_ = exhausted ? streak_ + 1 : 0;
    return streak_ >= iterations_;
  }
  int streak() const { return streak_; }

 private:
  int iterations_;
  int streak_ = 0;
};

// One node of the receding-horizon tree.
struct RrtNode {
  Vec3 p_W = Vec3::Zero();
  double yaw_rad = 0.0;
  double gain_m3 = 0.0;
  double cost_m = 0.0;   // path length from the root
  double score = 0.0;    // NBVP: score(parent) + gain exp(-lambda cost)
  int parent = -1;
};

class NbvPlanner final : public ExplorationPlanner {
 public:
  enum class Method { kNbvp, kAeplanner };
  NbvPlanner(Method method, const PlannerConfig& config, const sensing::FovModel& fov);

  std::string name() const override { return method_ == Method::kNbvp ? "nbvp" : "aeplanner"; }
  StageTimes onMapUpdate(const map::OccupancyMap& map, const Box3& updated_box_W) override;
  bool wantsReplan(const map::OccupancyMap& map, const VehicleState& state, const Trajectory* current) override;
  PlanResult plan(const map::OccupancyMap& map, const VehicleState& state, const Trajectory* current) override;
  bool needsEsdf() const override { return true; }
  void setLastPlanningTime(double seconds) override { last_planning_time_s_ = seconds; }
  // AEPlanner's frontier clusters (its global step's candidates); NBVP keeps none: always 0.
  int frontierCount() const override { return static_cast<int>(finder_.frontiers().size()); }
  const frontier::FrontierFinder& frontiers() const override { return finder_; }

  // Grows the tree from root_W (public for tests): nodes stay in known free space, edges have a
  // line of sight through traversable voxels. Returns the nodes, root first.
  std::vector<RrtNode> growTree(const map::OccupancyMap& map, const Vec3& root_W, double root_yaw_rad);
  size_t cacheSize() const { return cache_.size(); }
  // Gain evaluations so far, and how many of them were recounted on every voxel.
  int gainEvaluations() const { return gain_evaluations_; }
  int exactRecounts() const { return exact_recounts_; }

 private:
  ViewGain gainAt(const map::OccupancyMap& map, const Vec3& p_W);
  GainOptions gainOptions(const map::OccupancyMap& map) const;
  bool addNode(const map::OccupancyMap& map, std::vector<RrtNode>* tree, int parent, const Vec3& p_W);
  // AEPlanner's global step: the best cached point or frontier viewpoint with gain >= min_gain_m3,
  // by gain exp(-lambda path length); unreachable candidates are dropped (dropGlobalCandidate).
  struct GlobalGoal {
    Vec3 p_W = Vec3::Zero();
    double yaw_rad = 0.0;
    int64_t cache_key = -1;      // the cached point it came from, or -1
    uint64_t frontier_uid = 0;   // the frontier cluster it came from, or 0
  };
  bool globalGoal(const map::OccupancyMap& map, const Vec3& start_W, GlobalGoal* goal, std::string* why);
  // Forgets a cached point; parks a frontier cluster until its cells change.
  void dropGlobalCandidate(int64_t cache_key, uint64_t frontier_uid);

  struct CacheEntry {
    Vec3 p_W;
    ViewGain gain;
  };
  int64_t cacheKey(const Vec3& p_W) const;

  Method method_;
  PlannerConfig config_;
  sensing::FovModel fov_;
  frontier::FrontierFinder finder_;
  std::mt19937 rng_;
  Vec3i lattice_offset_ = Vec3i::Zero();
  std::vector<Vec3> kept_branch_;  // the rest of the best branch, re-inserted into the next tree
  std::unordered_map<int64_t, CacheEntry> cache_;
  ExhaustionCounter exhaustion_;
  int gain_evaluations_ = 0;
  int exact_recounts_ = 0;
  double last_planning_time_s_ = 0.0;
};

}  // namespace faep::planner
