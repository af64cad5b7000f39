// Live mode's ingestion side: frames are fused into a map of their own, on the thread that
// receives them, while a PlanningSession plans on its own map on another thread. handOver() brings
// the planning map up to date with every frame fused since the previous hand-over, so no frame is
// ever dropped: one fused while a plan runs reaches the planner at its next hand-over.
//
// Why a second map rather than one map behind a lock: a plan reads the map (collision checks,
// ESDF, frontier viewpoints) for its whole duration, so a shared map would stall ingestion for as
// long as the planner plans. With two maps the lock (mu_) is held only while a frame is fused and
// while handOver copies the voxels that changed -- never during a plan. Ingestion waits at most
// for one copy, a hand-over at most for one frame. The price: a second occupancy grid per session.
//
// Threads: one ingesting thread calls integrate*, map(), timings() and restore(); one planning
// thread (the owner of the PlanningSession) calls handOver(); frames(), pendingFrames() and
// exploredVolumeM3() are safe from any thread.
#pragma once

#include <atomic>
#include <mutex>
#include <string>
#include <vector>

#include "faep/common/timing.h"
#include "faep/map/occupancy_map.h"
#include "faep/service/planning_session.h"

namespace faep::service {

class LiveIngest {
 public:
  // Uses the map, exploration box, sensing and camera of `config` (the PlanningSession's, which
  // must be valid).
  explicit LiveIngest(const PlanningSessionConfig& config);

  // Ingesting thread: fuse one frame (see PlanningSession::integrate*). The update has
  // stage_ms["integrate"] and this map's explored volume; frontier_count is left 0 (frontiers are
  // the planner's, updated at the hand-over).
  FrameUpdate integrateDepth(const sensing::DepthImage& depth, const Pose& T_W_C);
  FrameUpdate integratePoints(const std::vector<Vec3>& points_W, const Vec3& origin_W);

  struct HandOver {
    int frames = 0;             // frames handed over (0: nothing new, nothing done)
    size_t voxels_changed = 0;  // voxels copied into the planning map
    FrameUpdate update;         // PlanningSession::absorbMapUpdate's result (when frames > 0)
  };
  // Planning thread: copies the voxels the frames fused since the previous call changed into
  // session's map (under the lock), then, with the lock released, runs the session's frontier
  // update over that region.
  HandOver handOver(PlanningSession* session);

  // Ingesting thread only.
  const map::OccupancyMap& map() const { return map_; }
  const StageTimingLog& timings() const { return timings_; }
  // Before any hand-over: loads the snapshot the PlanningSession is restored from, as made of
  // `frames` frames (map_snapshot.h; false with a message when it does not fit this map).
  bool restore(const std::string& map_blob, int frames, std::string* why);

  // Any thread.
  int frames() const { return frames_; }  // frames fused so far
  int pendingFrames() const;              // fused but not handed over yet
  double exploredVolumeM3() const { return explored_m3_; }

 private:
  FrameUpdate finish(const map::IntegrationResult& integ, double integrate_ms);  // mu_ held

  const PlanningSessionConfig config_;
  mutable std::mutex mu_;
  map::OccupancyMap map_;                     // written under mu_ by the ingesting thread
  Box3 pending_box_ = Box3::Empty();          // mu_: what changed since the last hand-over
  int pending_frames_ = 0;                    // mu_
  StageTimingLog timings_;                    // ingesting thread
  std::atomic<int> frames_{0};
  std::atomic<double> explored_m3_{0.0};
};

}  // namespace faep::service
