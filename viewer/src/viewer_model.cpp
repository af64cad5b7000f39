// Viewer model: voxel diffs against the pages' copy, frontier and plan messages, live numbers.
#include "faep/viewer/viewer_model.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "faep/viewer/wire.h"

namespace faep::viewer {
namespace {

using nlohmann::json;

// Rounds to millimetres (or 1e-3 of the unit) so the JSON stays short.
double r3(double v) { return std::round(v * 1000.0) / 1000.0; }
json vec(const Vec3& v) { return json::array({r3(v.x()), r3(v.y()), r3(v.z())}); }
json pose(const Vec3& p, double yaw) { return json::array({r3(p.x()), r3(p.y()), r3(p.z()), r3(yaw)}); }

uint64_t mix(uint64_t h, uint64_t v) { return (h ^ v) * 0x100000001b3ULL; }

}  // namespace

ViewerModel::ViewerModel(const map::OccupancyMap& map, const SessionInfo& info)
    : occupied_(map.voxelCount(), false) {
  const Box3& box = map.explorationBox();
  const json hello = {
      {"type", "hello"},
      {"version", 1},
      {"session", info.session_id},
      {"scene", info.scene},
      {"planner", info.planner},
      {"resolution_m", map.resolution()},
      {"origin_m", vec(map.mapBox().min_m)},
      {"size", {map.sizeVoxels().x(), map.sizeVoxels().y(), map.sizeVoxels().z()}},
      {"box", {{"min_m", vec(box.min_m)}, {"max_m", vec(box.max_m)}}},
      {"limits",
       {{"max_vel_mps", info.limits.max_vel_mps},
        {"max_acc_mps2", info.limits.max_acc_mps2},
        {"yaw_rate_max_radps", info.limits.yaw_rate_max_radps}}},
      {"camera",
       {{"left_half_angle_rad", info.fov.left_half_angle_rad},
        {"top_half_angle_rad", info.fov.top_half_angle_rad},
        {"max_range_m", info.fov.max_range_m}}},
  };
  hello_ = hello.dump();
}

void ViewerModel::diffVoxels(const map::OccupancyMap& map, const Box3& box_W, ViewerUpdate* out) {
  const Vec3i& size = map.sizeVoxels();
  Vec3i lo(0, 0, 0), hi = size - Vec3i::Ones();
  if (!box_W.empty()) {
    lo = map.worldToIndex(box_W.min_m).cwiseMax(Vec3i::Zero());
    hi = map.worldToIndex(box_W.max_m).cwiseMin(size - Vec3i::Ones());
  }
  for (int x = lo.x(); x <= hi.x(); ++x)
    for (int y = lo.y(); y <= hi.y(); ++y) {
      const size_t base = map.linearIndex(Vec3i(x, y, 0));
      for (int z = lo.z(); z <= hi.z(); ++z) {
        const size_t lin = base + z;
        const bool occ = map.isOccupiedLinear(lin);
        if (occ == occupied_[lin]) continue;
        occupied_[lin] = occ;
        (occ ? out->added : out->removed).push_back(static_cast<uint32_t>(lin));
        occupied_count_ += occ ? 1 : -1;
      }
    }
}

std::string ViewerModel::planJson(const map::OccupancyMap& map, const planner::ExplorationPlanner& planner,
                                  const planner::Trajectory* trajectory) const {
  json viewpoints = json::array();
  for (const frontier::Frontier& f : planner.frontiers().frontiers())
    for (size_t k = 0; k < f.viewpoints.size() && k < 1; ++k)
      viewpoints.push_back({f.uid, r3(f.viewpoints[k].p_W.x()), r3(f.viewpoints[k].p_W.y()),
                            r3(f.viewpoints[k].p_W.z()), r3(f.viewpoints[k].yaw_rad)});
  json msg = {{"type", "plan"}, {"viewpoints", viewpoints}, {"trajectory_id", trajectory_count_}};
  if (const planner::PlanView* pv = planner.lastPlanView()) {
    json tour = json::array(), refined = json::array();
    for (const Vec3& p : pv->tour_W) tour.push_back(vec(p));
    for (const frontier::Viewpoint& v : pv->refined) refined.push_back(pose(v.p_W, v.yaw_rad));
    msg["plan_id"] = pv->plan_id;
    msg["tour"] = tour;
    msg["refined"] = refined;
    msg["next"] = pose(pv->next.p_W, pv->next.yaw_rad);
    msg["target_uid"] = pv->target_uid;
  }
  json traj = json::array();
  if (trajectory != nullptr) {
    // Samples every 0.1 s (at least 2, at most 600).
    const double d = trajectory->durationS();
    const int n = std::clamp(static_cast<int>(std::ceil(d / 0.1)), 1, 599);
    for (int k = 0; k <= n; ++k) {
      const planner::TrajectoryPoint s = trajectory->sample(trajectory->startTimeS() + d * k / n);
      traj.push_back(pose(s.p_W, s.yaw_rad));
    }
    msg["trajectory_start_s"] = r3(trajectory->startTimeS());
  }
  msg["trajectory"] = traj;
  return msg.dump();
}

ViewerUpdate ViewerModel::update(const map::OccupancyMap& map, const Box3& dirty_box_W,
                                 const planner::ExplorationPlanner& planner, const planner::Trajectory* trajectory,
                                 const LiveNumbers& live) {
  ViewerUpdate out;
  diffVoxels(map, first_ ? Box3::Empty() : dirty_box_W, &out);

  // Frontier clusters change uid whenever their cells change, so the uids sign the set.
  const frontier::FrontierFinder& finder = planner.frontiers();
  uint64_t sig = 0xcbf29ce484222325ULL;
  for (const frontier::Frontier& f : finder.frontiers()) sig = mix(sig, f.uid * 2 + 1);
  for (const frontier::Frontier& f : finder.dormant()) sig = mix(sig, f.uid * 2);
  const bool frontiers_changed = first_ || sig != frontier_signature_;
  if (frontiers_changed) {
    frontier_signature_ = sig;
    std::vector<ClusterCells> clusters;
    for (const auto* list : {&finder.frontiers(), &finder.dormant()})
      for (const frontier::Frontier& f : *list) {
        ClusterCells c;
        c.uid = f.uid;
        c.active = list == &finder.frontiers();
        for (const Vec3i& idx : f.cells)
          if (map.isInMap(idx)) c.cells.push_back(static_cast<uint32_t>(map.linearIndex(idx)));
        clusters.push_back(std::move(c));
      }
    out.frontiers = std::make_shared<const std::string>(encodeFrontiers(clusters));
  }
  const planner::PlanView* pv = planner.lastPlanView();
  const uint64_t plan_id = pv ? pv->plan_id : 0;
  if (trajectory != trajectory_ && trajectory != nullptr) ++trajectory_count_;
  if (first_ || frontiers_changed || plan_id != plan_id_ || trajectory != trajectory_) {
    plan_id_ = plan_id;
    trajectory_ = trajectory;
    out.plan = std::make_shared<const std::string>(planJson(map, planner, trajectory));
  }

  const planner::VehicleState& s = live.state;
  json l = {{"type", "live"},
            {"t_s", r3(live.t_s)},
            {"pose", pose(s.p_W, s.yaw_rad)},
            {"v_mps", vec(s.v_W)},
            {"speed_mps", r3(s.v_W.norm())},
            {"acc_mps2", r3(s.a_W.norm())},
            {"yaw_rate_radps", r3(s.yaw_rate_radps)},
            {"explored_m3", r3(live.explored_m3)},
            {"occupied_voxels", occupied_count_},
            {"frontiers", static_cast<int>(finder.frontiers().size())},
            {"replans", live.replans},
            {"frames", live.frames}};
  if (live.coverage >= 0) l["coverage"] = r3(live.coverage);
  if (live.stage_ms != nullptr) {
    last_stage_ms_ = *live.stage_ms;
    last_plan_t_s_ = live.t_s;
  }
  if (last_plan_t_s_ >= 0) {
    json st = json::object();
    for (const auto& [k, v] : last_stage_ms_) st[k] = r3(v);
    l["stage_ms"] = st;
    l["plan_t_s"] = r3(last_plan_t_s_);
  }
  if (!live.termination.empty()) l["termination"] = live.termination;
  out.live = l.dump();

  // The flown path: a point every 5 cm of flight (or 1 s of hovering).
  const FlownPoint p{static_cast<float>(live.t_s), static_cast<float>(s.p_W.x()), static_cast<float>(s.p_W.y()),
                     static_cast<float>(s.p_W.z())};
  const float dx = p.x - last_flown_.x, dy = p.y - last_flown_.y, dz = p.z - last_flown_.z;
  if (last_flown_.t_s < 0 || dx * dx + dy * dy + dz * dz > 0.0025f || p.t_s - last_flown_.t_s >= 1.0f) {
    out.flown.push_back(p);
    last_flown_ = p;
  }
  first_ = false;
  return out;
}

}  // namespace faep::viewer
