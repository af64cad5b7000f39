// What the viewer page shows of one planning session, computed on the thread that owns the map and
// planner: occupied voxels as deltas, frontier clusters, the planner's tour and trajectory, the
// vehicle and the live numbers. Each update() is an immutable ViewerUpdate for the hub to fan out.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "faep/common/timing.h"
#include "faep/map/occupancy_map.h"
#include "faep/planner/planner.h"

namespace faep::viewer {

// Fixed facts of a session, sent once in the "hello" message.
struct SessionInfo {
  std::string session_id = "explore";
  std::string scene;
  std::string planner;
  planner::Limits limits;
  sensing::FovModel fov;
};

// The live numbers of one update.
struct LiveNumbers {
  double t_s = 0.0;
  planner::VehicleState state;
  double explored_m3 = 0.0;
  double coverage = -1.0;          // < 0: not known (no ground truth)
  const StageTimes* stage_ms = nullptr;  // the timings of a plan made in this step, if any
  int replans = 0;
  int frames = 0;
  std::string termination;         // empty while the session runs
};

struct FlownPoint {
  float t_s, x, y, z;
};

struct ViewerUpdate {
  std::vector<uint32_t> added, removed;          // occupied voxels (linear indices) since the last update
  std::shared_ptr<const std::string> frontiers;  // binary frontier message; null when unchanged
  std::shared_ptr<const std::string> plan;       // JSON "plan" message; null when unchanged
  std::string live;                              // JSON object of the live numbers (no "flown")
  std::vector<FlownPoint> flown;                 // points appended to the flown path
};

class ViewerModel {
 public:
  ViewerModel(const map::OccupancyMap& map, const SessionInfo& info);
  // The "hello" message: map grid, box, limits, camera.
  const std::string& helloJson() const { return hello_; }
  // Reads the map inside dirty_box_W (the whole map when it is empty), the planner's frontiers and
  // plan and the trajectory being flown (may be null); returns what changed since the last call.
  ViewerUpdate update(const map::OccupancyMap& map, const Box3& dirty_box_W, const planner::ExplorationPlanner& planner,
                      const planner::Trajectory* trajectory, const LiveNumbers& live);
  size_t occupiedCount() const { return occupied_count_; }

 private:
  void diffVoxels(const map::OccupancyMap& map, const Box3& box_W, ViewerUpdate* out);
  std::string planJson(const map::OccupancyMap& map, const planner::ExplorationPlanner& planner,
                       const planner::Trajectory* trajectory) const;

  std::string hello_;
  std::vector<bool> occupied_;  // per map voxel, a bit: what the pages were told
  size_t occupied_count_ = 0;
  uint64_t frontier_signature_ = 0;
  uint64_t plan_id_ = 0;
  const planner::Trajectory* trajectory_ = nullptr;
  int trajectory_count_ = 0;
  bool first_ = true;
  FlownPoint last_flown_{-1, 0, 0, 0};
  StageTimes last_stage_ms_;  // of the last plan
  double last_plan_t_s_ = -1.0;
};

}  // namespace faep::viewer
