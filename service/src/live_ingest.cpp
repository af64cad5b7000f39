// Live mode's ingestion map and its hand-over to the planning session; see live_ingest.h.
#include "faep/service/live_ingest.h"

#include "faep/map/map_snapshot.h"

namespace faep::service {

LiveIngest::LiveIngest(const PlanningSessionConfig& config)
    : config_(config), map_(config.map, config.exploration_box) {}

FrameUpdate LiveIngest::integrateDepth(const sensing::DepthImage& depth, const Pose& T_W_C) {
  std::lock_guard<std::mutex> lock(mu_);
  Stopwatch sw;
  const map::IntegrationResult integ = map_.integrateDepth(depth, config_.camera, T_W_C, config_.sensing);
  return finish(integ, sw.elapsedMs());
}

FrameUpdate LiveIngest::integratePoints(const std::vector<Vec3>& points_W, const Vec3& origin_W) {
  std::lock_guard<std::mutex> lock(mu_);
  Stopwatch sw;
  const map::IntegrationResult integ = map_.integratePoints(points_W, origin_W, config_.sensing);
  return finish(integ, sw.elapsedMs());
}

FrameUpdate LiveIngest::finish(const map::IntegrationResult& integ, double integrate_ms) {
  FrameUpdate out;
  if (!integ.ok) {
    out.ok = false;
    out.message = integ.message;
    return out;
  }
  pending_box_.expand(integ.updated_box);
  ++pending_frames_;
  ++frames_;
  explored_m3_ = map_.exploredVolumeM3();
  out.rays_cast = integ.rays_cast;
  out.stage_ms["integrate"] = integrate_ms;
  timings_.add(out.stage_ms);
  out.explored_volume_m3 = explored_m3_;
  return out;
}

LiveIngest::HandOver LiveIngest::handOver(PlanningSession* session) {
  HandOver out;
  Box3 box;
  Stopwatch sw;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (pending_frames_ == 0) return out;
    box = pending_box_;
    out.frames = pending_frames_;
    pending_box_ = Box3::Empty();
    pending_frames_ = 0;
    out.voxels_changed = session->copyMapRegion(map_, box);
  }
  out.update = session->absorbMapUpdate(box, out.frames, sw.elapsedMs());
  return out;
}

bool LiveIngest::restore(const std::string& map_blob, int frames, std::string* why) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!map::deserializeMapSnapshot(map_blob, &map_, why)) return false;
  frames_ = frames;
  explored_m3_ = map_.exploredVolumeM3();
  return true;
}

int LiveIngest::pendingFrames() const {
  std::lock_guard<std::mutex> lock(mu_);
  return pending_frames_;
}

}  // namespace faep::service
